"""What MATLAB's fitnlm reports for a least-squares fit, from the residuals and the Jacobian.

The coefficient covariance is ``MSE (J^T J)^-1`` with ``MSE = SSE / (n - p)``; t statistics,
two-sided p values and 95 % confidence intervals use Student's t with ``n - p`` degrees of
freedom; R-squared is ``1 - SSE / SST`` with SST about the mean; AIC is that of a Gaussian
likelihood at the maximum-likelihood variance ``SSE / n``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import stats

CONDITION_WARNING = 1e6
"""Condition number of J^T J (columns scaled to unit norm) above which a fit is ill-conditioned."""
CORRELATION_WARNING = 0.99


@dataclass(frozen=True, slots=True)
class Coefficient:
    name: str
    estimate: float
    std_error: float
    t: float
    p_value: float
    ci_low: float
    ci_high: float

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "estimate": self.estimate,
            "std_error": self.std_error,
            "t": self.t,
            "p_value": self.p_value,
            "ci_low": self.ci_low,
            "ci_high": self.ci_high,
        }


@dataclass(frozen=True, slots=True)
class FitStatistics:
    coefficients: tuple[Coefficient, ...]
    n: int
    dof: int
    sse: float
    rmse: float
    r_squared: float
    adj_r_squared: float
    aic: float
    correlation: tuple[tuple[float, ...], ...]
    condition_number: float
    warnings: tuple[str, ...]

    @property
    def estimates(self) -> np.ndarray:
        return np.array([c.estimate for c in self.coefficients])

    def to_dict(self) -> dict[str, Any]:
        return {
            "coefficients": [c.to_dict() for c in self.coefficients],
            "n": self.n,
            "dof": self.dof,
            "sse": self.sse,
            "rmse": self.rmse,
            "r_squared": self.r_squared,
            "adj_r_squared": self.adj_r_squared,
            "aic": self.aic,
            "correlation": [list(r) for r in self.correlation],
            "condition_number": self.condition_number,
            "warnings": list(self.warnings),
        }


def _finite(x: float) -> float:
    return float(x) if np.isfinite(x) else float("nan")


def fit_statistics(
    names: tuple[str, ...],
    estimates: np.ndarray,
    residuals: np.ndarray,
    jacobian: np.ndarray,
    observed: np.ndarray,
) -> FitStatistics:
    n, p = jacobian.shape
    dof = n - p
    sse = float(residuals @ residuals)
    mse = sse / dof
    # Columns scaled to unit norm before the SVD: a dr^6 column next to a dr column
    # would otherwise lose the small singular values to rounding.
    scale = np.linalg.norm(jacobian, axis=0)
    scale[scale == 0] = 1.0
    _, singular, vt = np.linalg.svd(jacobian / scale, full_matrices=False)
    condition = float((singular[0] / singular[-1]) ** 2) if singular[-1] > 0 else float("inf")
    with np.errstate(divide="ignore"):
        inverse = (vt.T / singular**2) @ vt
    cov = mse * inverse / np.outer(scale, scale)
    se = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    with np.errstate(divide="ignore", invalid="ignore"):
        t = estimates / se
        corr = cov / np.outer(se, se)
    t_crit = float(stats.t.ppf(0.975, dof))
    coefficients = tuple(
        Coefficient(
            name,
            float(est),
            float(s),
            _finite(tv),
            _finite(2 * stats.t.sf(abs(tv), dof)),
            float(est - t_crit * s),
            float(est + t_crit * s),
        )
        for name, est, s, tv in zip(names, estimates, se, t, strict=True)
    )
    sst = float(((observed - observed.mean()) ** 2).sum())
    r2 = 1 - sse / sst if sst > 0 else float("nan")
    adj = 1 - (sse / dof) / (sst / (n - 1)) if sst > 0 else float("nan")
    aic = n * (np.log(2 * np.pi * sse / n) + 1) + 2 * p if sse > 0 else float("-inf")
    warnings: list[str] = []
    if condition > CONDITION_WARNING:
        warnings.append(
            f"the fit is ill-conditioned (condition number {condition:.3g} of the scaled"
            " J^T J): the coefficients are poorly determined one by one"
        )
    pairs = [
        f"{names[i]}-{names[j]} ({corr[i, j]:+.3f})"
        for i in range(p)
        for j in range(i + 1, p)
        if np.isfinite(corr[i, j]) and abs(corr[i, j]) > CORRELATION_WARNING
    ]
    if pairs:
        warnings.append(
            "strongly correlated coefficients: " + ", ".join(pairs) + " (their individual"
            " standard errors overstate how uncertain the fitted curve is)"
        )
    return FitStatistics(
        coefficients,
        n,
        dof,
        sse,
        float(np.sqrt(mse)),
        float(r2),
        float(adj),
        float(aic),
        tuple(tuple(_finite(v) for v in row) for row in corr),
        condition,
        tuple(warnings),
    )
