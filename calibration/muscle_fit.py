"""The closure-muscle fit: Eq. 9's polynomial by OLS on per-step means, and a monotone inverse.

Per pressure step the diameter readings are averaged; the radial contraction is
``dr = (mean diameter at the lowest pressure - mean diameter at P) / 2`` (mm). The paper's
form ``P = c6 dr^6 + ... + c1 dr`` (no constant) is fitted by ordinary least squares; its
valid range ends where the polynomial stops increasing (or at the largest measured dr).
The monotone alternative maps pressure to contraction directly: an isotonic regression of
dr on P, interpolated by a PCHIP spline (monotone between its knots).

A sweep that goes on past the muscle's travel (the paper swept to 12 psig; its muscle
travels 19 mm, reached at about 9.5 psig) ends in steps that contract no further: a
pressure rising at one contraction, which no P(dr) can follow. Those steps (the trailing
steps whose contractions lie within ``TRAVEL_TOLERANCE_MM`` of each other, but the first,
when they span at least ``TRAVEL_SPAN_PSIG``) are left out of the polynomial, with a
warning; they stay in the data, the monotone fit and the plots.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.interpolate import PchipInterpolator
from scipy.optimize import isotonic_regression

from calibration.errors import FitError, TooFewPoints
from calibration.readings import MuscleReadings
from calibration.statistics import FitStatistics, fit_statistics
from devices.calibration import MuscleCalibration

DEGREE = 6
NAMES = tuple(f"c{k}" for k in range(1, DEGREE + 1))
FORM = "P = c6 dr^6 + c5 dr^5 + c4 dr^4 + c3 dr^3 + c2 dr^2 + c1 dr"
RANGE_MARGIN = 1e-6
CURVE_POINTS = 60
TRAVEL_TOLERANCE_MM = 0.4
TRAVEL_SPAN_PSIG = 1.0


@dataclass(frozen=True, slots=True)
class MuscleFit:
    pressure_psig: np.ndarray
    contraction_mm: np.ndarray
    readings_per_step: np.ndarray
    statistics: FitStatistics
    valid_max_mm: float
    warnings: tuple[str, ...]
    monotone_rmse_mm: float
    monotone_r_squared: float
    in_fit: np.ndarray
    """Per step: used by the polynomial (False: beyond the muscle's travel)."""

    @property
    def coefficients(self) -> tuple[float, ...]:
        """c6 .. c1, the order of ``MuscleCalibration.coefficients``."""
        return tuple(float(v) for v in self.statistics.estimates[::-1])

    def pressure(self, dr: np.ndarray) -> np.ndarray:
        return np.asarray(np.polyval([*self.coefficients, 0.0], dr))

    @property
    def top_pressure_psig(self) -> float:
        return float(self.pressure(np.array(self.valid_max_mm)))

    def monotone(self) -> PchipInterpolator:
        """Pressure (psig) to contraction (mm), monotone non-decreasing."""
        iso = isotonic_regression(self.contraction_mm).x
        return PchipInterpolator(self.pressure_psig, iso, extrapolate=False)

    def calibration(self, profile_id: str) -> MuscleCalibration:
        return MuscleCalibration(self.coefficients, self.valid_max_mm, profile_id=profile_id)

    def to_dict(self) -> dict[str, Any]:
        stats = self.statistics.to_dict()
        return {
            "model": "eq9",
            "form": FORM,
            **stats,
            "warnings": [*stats["warnings"], *self.warnings],
            "valid_range_mm": [0.0, self.valid_max_mm],
            "top_pressure_psig": self.top_pressure_psig,
            "monotone": {
                "model": "isotonic regression of dr on P, PCHIP between steps",
                "rmse_mm": self.monotone_rmse_mm,
                "r_squared": self.monotone_r_squared,
            },
        }

    def curves(self) -> dict[str, Any]:
        grid = np.linspace(0.0, self.valid_max_mm, CURVE_POINTS)
        p_grid = np.linspace(self.pressure_psig[0], self.pressure_psig[-1], CURVE_POINTS)
        return {
            "steps": {
                "pressure_psig": self.pressure_psig.tolist(),
                "contraction_mm": self.contraction_mm.tolist(),
                "readings": self.readings_per_step.tolist(),
                "in_fit": self.in_fit.tolist(),
                "residuals_psig": (
                    self.pressure_psig - self.pressure(self.contraction_mm)
                ).tolist(),
            },
            "polynomial": {
                "contraction_mm": grid.tolist(),
                "pressure_psig": self.pressure(grid).tolist(),
            },
            "monotone": {
                "pressure_psig": p_grid.tolist(),
                "contraction_mm": self.monotone()(p_grid).tolist(),
            },
        }


def _valid_max(estimates: np.ndarray, dr_max: float) -> float:
    """The largest dr up to which the polynomial rises: its first turning point, or dr_max."""
    derivative = np.polyder(np.array([*estimates[::-1], 0.0]))
    if np.polyval(derivative, 0.0) <= 0:
        raise FitError(
            "the fitted polynomial does not rise from dr = 0 (its c1 is"
            f" {estimates[0]:.4g}): the lowest steps do not contract the muscle"
        )
    roots = np.roots(derivative)
    real = roots[np.abs(roots.imag) < 1e-9].real
    turning = real[(real > 0) & (real < dr_max)]
    top = float(turning.min()) if turning.size else dr_max
    return top - RANGE_MARGIN * max(1.0, top)


def _within_travel(levels: np.ndarray, dr: np.ndarray) -> np.ndarray:
    """Steps the polynomial can follow: all but those past the muscle's travel end."""
    keep = np.ones(dr.size, dtype=bool)
    first = dr.size - 1  # the plateau: the trailing steps within one band of contraction
    while first > 0 and np.ptp(dr[first - 1 :]) <= TRAVEL_TOLERANCE_MM:
        first -= 1
    if levels[-1] - levels[first] >= TRAVEL_SPAN_PSIG - 1e-9:
        keep[first + 1 :] = False
    return keep


def fit_muscle(readings: MuscleReadings) -> MuscleFit:
    levels, means, counts = readings.steps()
    dr = (means[0] - means) / 2
    keep = _within_travel(levels, dr)
    if np.count_nonzero(keep) <= DEGREE:
        raise TooFewPoints(
            f"{np.count_nonzero(keep)} pressure steps for the {DEGREE} coefficients of Eq. 9:"
            f" the sweep needs at least {DEGREE + 1} steps (the paper's has 25)"
        )
    design = np.column_stack([dr[keep] ** k for k in range(1, DEGREE + 1)])
    estimates, *_ = np.linalg.lstsq(design, levels[keep], rcond=None)
    residuals = design @ estimates - levels[keep]
    stats = fit_statistics(NAMES, estimates, residuals, design, levels[keep])
    valid = _valid_max(estimates, float(dr[keep].max()))
    warnings = []
    if not keep.all():
        past = levels[~keep]
        warnings.append(
            f"the steps at {past[0]:g}..{past[-1]:g} psig contract no further than"
            f" {dr[keep][-1]:.2f} mm (the muscle's travel): left out of the polynomial"
        )
    if valid < dr[keep].max() - 1e-3:
        warnings.append(
            f"the polynomial turns down at dr = {valid:.2f} mm, below the largest measured"
            f" contraction ({dr.max():.2f} mm): contractions beyond are clamped"
        )
    iso = isotonic_regression(dr).x
    mono_res = dr - iso
    sst = float(((dr - dr.mean()) ** 2).sum())
    return MuscleFit(
        levels,
        dr,
        counts,
        stats,
        valid,
        tuple(warnings),
        float(np.sqrt(np.mean(mono_res**2))),
        float(1 - (mono_res @ mono_res) / sst),
        keep,
    )
