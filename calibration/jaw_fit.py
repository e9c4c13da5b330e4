"""The jaw force fit: Eq. 7 by nonlinear least squares, alternatives, and their comparison.

``fit_jaw`` fits one model form with ``scipy.optimize.least_squares`` (the paper's
coefficients as the start of Eq. 7) and reports fitnlm's statistics; ``compare_jaw`` fits
every form of ``jaw_models.MODELS`` and tabulates RMSE, adjusted R-squared and AIC.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import least_squares

from calibration.errors import NotConverged, TooFewPoints
from calibration.jaw_models import MODELS, JawModel
from calibration.readings import JawReadings
from calibration.statistics import FitStatistics, fit_statistics
from devices.calibration import JawCalibration

MAX_EVALUATIONS = 2000
CURVE_POINTS = 26


@dataclass(frozen=True, slots=True)
class JawFit:
    model: JawModel
    statistics: FitStatistics
    evaluations: int

    @property
    def estimates(self) -> np.ndarray:
        return self.statistics.estimates

    def predict(self, p: np.ndarray, l_: np.ndarray) -> np.ndarray:
        return self.model.predict(self.estimates, p, l_)

    def stiffness(self, p: np.ndarray, l_: np.ndarray) -> np.ndarray:
        return self.model.stiffness(self.estimates, p, l_)

    def calibration(self, profile_id: str) -> JawCalibration:
        """The Eq. 7 model the simulation uses; only an Eq. 7 fit can become one."""
        if self.model.name != "eq7":
            raise ValueError(f"a {self.model.name} fit is not an Eq. 7 jaw calibration")
        a, b, c, d, e, f = (float(v) for v in self.estimates)
        return JawCalibration(a, b, c, d, e, f, profile_id=profile_id)

    def to_dict(self) -> dict[str, Any]:
        return {
            "model": self.model.name,
            "form": self.model.form,
            "evaluations": self.evaluations,
            **self.statistics.to_dict(),
        }


def fit_jaw(
    readings: JawReadings, model: str = "eq7", *, max_evaluations: int = MAX_EVALUATIONS
) -> JawFit:
    form = MODELS[model]
    p, l_, f = readings.pressure_psig, readings.indentation_mm, readings.force_n
    n, k = p.size, len(form.names)
    if n <= k:
        raise TooFewPoints(
            f"{n} readings for the {k} coefficients of {form.name}: it needs at least {k + 1}"
        )
    x0 = np.clip(form.start(p, l_, f), *form.bounds)
    with np.errstate(all="ignore"):
        result = least_squares(
            lambda c: form.predict(c, p, l_) - f,
            x0,
            jac=lambda c: form.jacobian(c, p, l_),
            bounds=form.bounds,
            x_scale="jac",
            max_nfev=max_evaluations,
        )
    if result.status <= 0 or not np.all(np.isfinite(result.x)) or not np.isfinite(result.cost):
        raise NotConverged(
            f"the {form.name} fit did not converge after {result.nfev} evaluations"
            f" ({result.message}); check that force rises with indentation and pressure"
        )
    jac = form.jacobian(result.x, p, l_)
    stats = fit_statistics(form.names, result.x, result.fun, jac, f)
    return JawFit(form, stats, int(result.nfev))


def compare_jaw(readings: JawReadings) -> list[dict[str, Any]]:
    """One row per model form that could be fitted, best AIC first, with delta AIC."""
    rows: list[dict[str, Any]] = []
    for name, form in MODELS.items():
        try:
            s = fit_jaw(readings, name).statistics
        except (TooFewPoints, NotConverged) as exc:
            rows.append({"model": name, "form": form.form, "error": exc.message})
            continue
        rows.append(
            {
                "model": name,
                "form": form.form,
                "parameters": len(form.names),
                "rmse": s.rmse,
                "r_squared": s.r_squared,
                "adj_r_squared": s.adj_r_squared,
                "aic": s.aic,
            }
        )
    best = min((r["aic"] for r in rows if "aic" in r), default=None)
    for r in rows:
        if "aic" in r and best is not None:
            r["delta_aic"] = r["aic"] - best
    return sorted(rows, key=lambda r: r.get("aic", np.inf))


def jaw_curves(fit: JawFit, readings: JawReadings) -> dict[str, Any]:
    """Plot data: fitted F and k per measured pressure, and the residuals."""
    p, l_, f = readings.pressure_psig, readings.indentation_mm, readings.force_n
    grid = np.linspace(0.0, float(l_.max()), CURVE_POINTS)
    curves = [
        {
            "pressure_psig": float(level),
            "force_n": fit.predict(np.full_like(grid, level), grid).tolist(),
            "stiffness_n_per_mm": fit.stiffness(np.full_like(grid, level), grid).tolist(),
        }
        for level in np.unique(p)
    ]
    return {
        "indentation_mm": grid.tolist(),
        "curves": curves,
        "residuals_n": (f - fit.predict(p, l_)).tolist(),
    }
