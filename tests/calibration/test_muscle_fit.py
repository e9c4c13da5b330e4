"""The Eq. 9 fit: OLS on per-step means, its valid range and the monotone inverse."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from scipy.optimize import curve_fit

from calibration.errors import TooFewPoints
from calibration.muscle_fit import fit_muscle
from calibration.readings import read_muscle
from devices.calibration import MuscleCalibration
from tests.calibration.synthetic import DEFLATED_DIAMETER_MM, muscle_rows

PAPER = MuscleCalibration()


def test_noise_free_sweep_recovers_the_paper_polynomial() -> None:
    fit = fit_muscle(read_muscle(muscle_rows(top_psig=9.5)))
    grid = np.linspace(0.0, 18.0, 50)
    np.testing.assert_allclose(fit.pressure(grid), [PAPER.pressure_for(g) for g in grid], atol=0.02)
    assert fit.statistics.r_squared > 0.9999
    assert fit.readings_per_step.tolist() == [3] * 20
    assert fit.valid_max_mm == pytest.approx(PAPER.contraction_for(9.5), abs=0.05)
    assert fit.top_pressure_psig == pytest.approx(9.5, abs=0.05)
    assert fit.warnings == ()


def test_contraction_is_half_the_drop_of_the_mean_diameter() -> None:
    rows = [
        {"pressure_psig": p, "diameter_mm": d}
        for p, ds in [(0.0, (93, 93, 94)), (1.0, (90, 91, 91)), (2.0, (86, 87, 88))]
        + [(3.0 + k, (84 - 2 * k, 84 - 2 * k, 84 - 2 * k)) for k in range(5)]
        for d in ds
    ]
    fit = fit_muscle(read_muscle(rows))
    d0 = 280 / 3
    np.testing.assert_allclose(fit.contraction_mm[:3], [0.0, (d0 - 272 / 3) / 2, (d0 - 87) / 2])


def test_statistics_match_curve_fit_on_the_step_means() -> None:
    readings = read_muscle(muscle_rows(noise_mm=0.5))
    fit = fit_muscle(readings)
    levels, means, _ = readings.steps()
    dr = (means[0] - means) / 2

    def eq9(x: np.ndarray, *c: float) -> np.ndarray:
        return np.asarray(np.polyval([*c[::-1], 0.0], x))

    design = np.column_stack([dr**k for k in range(1, 7)])
    exact, *_ = scipy.linalg.lstsq(design, levels, lapack_driver="gelsy")
    popt, pcov = curve_fit(eq9, dr, levels, p0=exact)
    s = fit.statistics
    np.testing.assert_allclose(s.estimates, exact, rtol=1e-6)
    np.testing.assert_allclose(
        [c.std_error for c in s.coefficients], np.sqrt(np.diag(pcov)), rtol=1e-3
    )
    residuals = levels - eq9(dr, *popt)
    assert s.rmse == pytest.approx(np.sqrt(residuals @ residuals / (len(levels) - 6)), rel=1e-6)
    np.testing.assert_allclose(fit.curves()["steps"]["residuals_psig"], residuals, atol=1e-6)


def test_valid_range_ends_where_the_polynomial_turns_down() -> None:
    # A muscle that gives back some contraction above 8 psig (16 mm there, 15 at 10 psig).
    def contraction(p: float) -> float:
        return 2 * p if p <= 8 else 16 - 0.5 * (p - 8)

    rows = [
        {"pressure_psig": p, "diameter_mm": DEFLATED_DIAMETER_MM - 2 * contraction(p)}
        for p in np.arange(0.0, 10.01, 0.5)
    ]
    fit = fit_muscle(read_muscle(rows))
    derivative = np.polyder(np.array([*fit.coefficients, 0.0]))
    assert np.polyval(derivative, fit.valid_max_mm) == pytest.approx(0.0, abs=1e-3)
    assert np.all(np.polyval(derivative, np.linspace(0, fit.valid_max_mm, 500)) > -1e-6)
    assert fit.valid_max_mm < 16.0
    assert any("turns down" in w for w in fit.warnings)
    fit.calibration("muscle-1")  # monotone on its valid range, so the device model accepts it


def test_the_monotone_inverse_never_decreases() -> None:
    fit = fit_muscle(read_muscle(muscle_rows(noise_mm=1.0, seed=5)))
    inverse = fit.monotone()
    values = inverse(np.linspace(0.0, 9.5, 400))
    assert np.all(np.diff(values) >= -1e-12)
    assert fit.monotone_r_squared > 0.95
    assert fit.monotone_rmse_mm >= 0


def test_too_few_steps_are_refused() -> None:
    rows = [r for r in muscle_rows() if r["pressure_psig"] <= 2.5]
    with pytest.raises(TooFewPoints, match="6 pressure steps for the 6 coefficients"):
        fit_muscle(read_muscle(rows))
