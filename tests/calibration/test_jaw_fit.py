"""The Eq. 7 fit against known coefficients and against scipy's own curve_fit."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats
from scipy.optimize import curve_fit

from calibration.errors import NotConverged, TooFewPoints
from calibration.jaw_fit import compare_jaw, fit_jaw
from calibration.jaw_models import EQ7_START, Eq7
from calibration.readings import JawReadings, read_jaw
from devices.calibration import JawCalibration
from tests.calibration.synthetic import jaw_rows

TRUE = np.array(EQ7_START)


@pytest.fixture(scope="module")
def readings() -> JawReadings:
    return read_jaw(jaw_rows())


def test_fit_recovers_the_generating_coefficients_within_the_reported_cis(
    readings: JawReadings,
) -> None:
    fit = fit_jaw(readings)
    for coef, true in zip(fit.statistics.coefficients, TRUE, strict=True):
        assert coef.ci_low < true < coef.ci_high, coef
        assert coef.std_error > 0
    s = fit.statistics
    assert s.dof == s.n - 6 == len(readings.force_n) - 6
    assert s.rmse == pytest.approx(0.05, rel=0.2)  # the noise the data were made with
    assert s.r_squared > 0.999


def test_estimates_errors_and_r_squared_match_curve_fit(readings: JawReadings) -> None:
    fit = fit_jaw(readings)
    p, l_, f = readings.pressure_psig, readings.indentation_mm, readings.force_n

    def eq7(x: tuple[np.ndarray, np.ndarray], *c: float) -> np.ndarray:
        c1, c2, c3, c4, c5, c6 = c
        pp, ll = x
        return (c1 + c2 * pp**c3) * (c4 ** (2 * pp) * ll**2 + c5**pp * ll + c6)

    popt, pcov = curve_fit(eq7, (p, l_), f, p0=TRUE)
    s = fit.statistics
    np.testing.assert_allclose(s.estimates, popt, rtol=1e-5)
    np.testing.assert_allclose(
        [c.std_error for c in s.coefficients], np.sqrt(np.diag(pcov)), rtol=1e-3
    )
    residuals = f - eq7((p, l_), *popt)
    r2 = 1 - residuals @ residuals / ((f - f.mean()) @ (f - f.mean()))
    assert s.r_squared == pytest.approx(r2, rel=1e-9)
    dof = len(f) - 6
    assert s.adj_r_squared == pytest.approx(1 - (1 - r2) * (len(f) - 1) / dof, rel=1e-9)
    for c in s.coefficients:
        assert c.t == pytest.approx(c.estimate / c.std_error)
        assert c.p_value == pytest.approx(2 * stats.t.sf(abs(c.t), dof), abs=1e-300)
        half = stats.t.ppf(0.975, dof) * c.std_error
        assert (c.ci_low, c.ci_high) == pytest.approx((c.estimate - half, c.estimate + half))
    corr = np.array(s.correlation)
    expected = pcov / np.outer(np.sqrt(np.diag(pcov)), np.sqrt(np.diag(pcov)))
    np.testing.assert_allclose(corr, expected, atol=2e-3)


def test_strongly_correlated_coefficients_are_reported(readings: JawReadings) -> None:
    s = fit_jaw(readings).statistics
    assert any("correlated" in w for w in s.warnings)
    corr = np.array(s.correlation)
    np.testing.assert_allclose(np.diag(corr), 1.0)
    np.testing.assert_allclose(corr, corr.T)


def test_stiffness_is_the_derivative_of_the_fitted_force(readings: JawReadings) -> None:
    fit = fit_jaw(readings)
    p = np.array([0.0, 0.5, 1.0, 2.5])
    l_ = np.array([1.0, 3.0, 3.0, 4.0])
    h = 1e-6
    numeric = (fit.predict(p, l_ + h) - fit.predict(p, l_ - h)) / (2 * h)
    np.testing.assert_allclose(fit.stiffness(p, l_), numeric, rtol=1e-6)
    paper = Eq7().stiffness(TRUE, np.array([1.0, 0.0]), np.array([3.0, 3.0]))
    np.testing.assert_allclose(paper, [0.592, 0.291], atol=1e-3)  # corrected Eq. 8


def test_the_fit_becomes_the_simulations_jaw_model(readings: JawReadings) -> None:
    fit = fit_jaw(readings)
    cal = fit.calibration("jaw-1")
    assert isinstance(cal, JawCalibration) and cal.profile_id == "jaw-1"
    assert cal.force(1.0, 3.0) == pytest.approx(float(fit.predict(np.array(1.0), np.array(3.0))))


def test_comparison_ranks_eq7_first_on_eq7_data(readings: JawReadings) -> None:
    table = compare_jaw(readings)
    assert table[0]["model"] == "eq7"
    assert {r["model"] for r in table} == {"eq7", "poly22", "poly33"}
    for row in table:
        assert {"rmse", "adj_r_squared", "aic", "delta_aic", "parameters"} <= row.keys()
    assert table[0]["delta_aic"] == 0 and all(r["delta_aic"] > 0 for r in table[1:])


def test_polynomial_surface_equals_ordinary_least_squares(readings: JawReadings) -> None:
    fit = fit_jaw(readings, "poly22")
    p, l_, f = readings.pressure_psig, readings.indentation_mm, readings.force_n
    design = np.column_stack([np.ones_like(p), p, l_, p**2, p * l_, l_**2])
    expected, *_ = np.linalg.lstsq(design, f, rcond=None)
    np.testing.assert_allclose(fit.estimates, expected, rtol=1e-8, atol=1e-10)


def test_a_fit_that_runs_out_of_evaluations_is_refused(readings: JawReadings) -> None:
    with pytest.raises(NotConverged, match="did not converge after"):
        fit_jaw(readings, max_evaluations=2)


def test_too_few_points_for_the_model_are_refused() -> None:
    points = [(0.0, 0.0), (0.0, 2.5), (0.0, 5.0), (1.0, 2.5), (1.0, 5.0), (2.5, 5.0)]
    jaw = JawCalibration()
    few = read_jaw(
        [{"pressure_psig": p, "indentation_mm": d, "force_n": jaw.force(p, d)} for p, d in points]
    )
    with pytest.raises(TooFewPoints, match="6 readings for the 6 coefficients of eq7"):
        fit_jaw(few)
    with pytest.raises(TooFewPoints, match="needs at least 11"):
        fit_jaw(few, "poly33")
