"""The calibration models against the paper's literal numbers and against finite differences.

Every expected value here is a number read off the paper (Eq. 7 at l = 0, the Eq. 9
table) or the corrected Eq. 8 evaluated by hand, never a call of the code under test; the
finite-difference checks tie the stiffness to the force, so a change of either fails.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

from devices.calibration import ForceProxy, JawCalibration, MuscleCalibration
from devices.errors import ConfigurationError

JAW = JawCalibration()
MUSCLE = MuscleCalibration()


@pytest.mark.parametrize(("pressure", "force"), [(0.0, 0.23), (1.0, 2.99), (2.5, 7.55)])
def test_eq7_at_zero_indentation_is_the_papers_bulge_force(pressure: float, force: float) -> None:
    assert JAW.force(pressure, 0.0) == pytest.approx(force, abs=0.005)


@pytest.mark.parametrize(
    ("pressure", "indentation", "force"),
    [
        # (0.0416 + 0.505 P^1.0647) (0.179^(2P) l^2 + 0.891^P l + 5.4641), by hand:
        (1.0, 3.0, 0.5466 * (0.032041 * 9 + 0.891 * 3 + 5.4641)),
        (0.0, 5.0, 0.0416 * (25 + 5 + 5.4641)),
        (2.0, 2.0, (0.0416 + 0.505 * 2**1.0647) * (0.179**4 * 4 + 0.891**2 * 2 + 5.4641)),
    ],
)
def test_eq7_inside_the_characterised_range(
    pressure: float, indentation: float, force: float
) -> None:
    assert JAW.force(pressure, indentation) == pytest.approx(force, rel=1e-4)


@pytest.mark.parametrize(
    ("pressure", "indentation", "stiffness"),
    [
        (1.0, 3.0, 0.592),
        (0.0, 3.0, 0.291),
        (0.5, 0.0, 0.5**1.0647 * 0.505 * 0.891**0.5 + 0.0416 * 0.891**0.5),
    ],
)
def test_corrected_eq8_matches_the_spec_values(
    pressure: float, indentation: float, stiffness: float
) -> None:
    assert JAW.stiffness(pressure, indentation) == pytest.approx(stiffness, abs=0.0006)


def test_printed_eq8_differs_from_the_derivative_except_at_half_a_psi() -> None:
    def printed(p: float, lval: float) -> float:
        return (0.0416 + 0.505 * p**1.0647) * (0.891**p + 0.3581 ** (2 * p) * lval)

    assert printed(1.0, 3.0) == pytest.approx(0.697, abs=0.001)
    assert JAW.stiffness(1.0, 3.0) / printed(1.0, 3.0) == pytest.approx(0.592 / 0.697, abs=0.002)
    assert JAW.stiffness(0.5, 3.0) == pytest.approx(printed(0.5, 3.0), rel=1e-3)


def test_stiffness_spans_the_spec_range_over_the_characterised_box() -> None:
    grid = [JAW.stiffness(p, lv) for p in np.linspace(0, 2.5, 26) for lv in np.linspace(0, 5, 26)]
    assert min(grid) == pytest.approx(0.042, abs=0.001)
    assert max(grid) == pytest.approx(1.04, abs=0.01)


@pytest.mark.parametrize("pressure", [0.0, 0.3, 1.0, 1.8, 2.5, 4.0])
@pytest.mark.parametrize("indentation", [0.5, 2.0, 4.5])
def test_stiffness_is_the_finite_difference_of_the_force(
    pressure: float, indentation: float
) -> None:
    h = 1e-5
    numeric = (JAW.force(pressure, indentation + h) - JAW.force(pressure, indentation - h)) / (
        2 * h
    )
    assert JAW.stiffness(pressure, indentation) == pytest.approx(numeric, rel=1e-6)


def test_force_grows_with_pressure_at_rate_of_the_fit() -> None:
    h, p, lval = 1e-6, 1.2, 2.0
    numeric = (JAW.force(p + h, lval) - JAW.force(p - h, lval)) / (2 * h)
    gain = 0.0416 + 0.505 * p**1.0647
    shape = 0.179 ** (2 * p) * lval**2 + 0.891**p * lval + 5.4641
    by_hand = 0.505 * 1.0647 * p**0.0647 * shape + gain * (
        2 * np.log(0.179) * 0.179 ** (2 * p) * lval**2 + np.log(0.891) * 0.891**p * lval
    )
    assert numeric == pytest.approx(by_hand, rel=1e-5)


def test_negative_inputs_are_clamped_to_zero() -> None:
    assert JAW.force(-1.0, 2.0) == JAW.force(0.0, 2.0)
    assert JAW.force(1.0, -2.0) == JAW.force(1.0, 0.0)
    assert JAW.stiffness(-1.0, 2.0) == JAW.stiffness(0.0, 2.0)
    assert JAW.stiffness(1.0, -2.0) == JAW.stiffness(1.0, 0.0)


EQ9_TABLE = [
    (0, 0.0), (2, 2.88), (4, 3.99), (6, 4.41), (8, 4.92), (10, 5.85),
    (12, 7.11), (14, 8.30), (16, 9.02), (18, 9.30), (19, 9.53),
]  # fmt: skip


@pytest.mark.parametrize(("contraction", "pressure"), EQ9_TABLE)
def test_eq9_matches_the_table_and_inverts(contraction: float, pressure: float) -> None:
    assert MUSCLE.pressure_for(contraction) == pytest.approx(pressure, abs=0.006)
    assert MUSCLE.contraction_for(pressure) == pytest.approx(contraction, abs=0.02)


def test_eq9_range_is_clamped_to_its_validity() -> None:
    assert MUSCLE.max_pressure_psig == pytest.approx(9.53, abs=0.005)
    assert MUSCLE.pressure_for(25.0) == MUSCLE.pressure_for(19.0)
    assert MUSCLE.pressure_for(-3.0) == 0.0
    assert MUSCLE.contraction_for(12.0) == 19.0
    assert MUSCLE.contraction_for(-1.0) == 0.0


def test_eq9_inverse_is_accurate_between_table_points() -> None:
    for dr in np.linspace(0.0, 19.0, 97):
        assert MUSCLE.contraction_for(MUSCLE.pressure_for(float(dr))) == pytest.approx(dr, abs=0.01)


def _cubic_with_a_dip(at: float, half_width: float) -> tuple[float, ...]:
    """(dr - a)^3 - eps (dr - a) without its constant: falls only within a +- half_width."""
    eps = 3 * half_width**2
    return (0.0, 0.0, 0.0, 1.0, -3 * at, 3 * at**2 - eps)


@pytest.mark.parametrize(
    "coefficients",
    [
        (0, 0, 0, 0, -1.0, 2.0),  # falls beyond 1 mm
        (0, 0, 0, 0, 1.0, -1.0),  # falls below 0.5 mm only
        (0, 0, 0, 0, 0, 0),  # flat
        _cubic_with_a_dip(10.1, 0.05),  # dips over 0.1 mm around 10.1 mm
    ],
)
def test_a_muscle_profile_that_is_not_monotonic_is_refused(coefficients: tuple[float, ...]) -> None:
    message = re.escape("'bent' is not monotonic on 0..19.0 mm")
    with pytest.raises(ConfigurationError, match=message):
        MuscleCalibration(coefficients=coefficients, profile_id="bent")


def test_a_profile_monotonic_only_on_its_valid_range_is_accepted() -> None:
    rising_to_50mm = MuscleCalibration(coefficients=(0, 0, 0, 0, -0.01, 1.0))
    assert rising_to_50mm.pressure_for(19.0) == pytest.approx(19.0 - 3.61)
    wide = MuscleCalibration(coefficients=(0, 0, 0, 0, 0, 0.5), max_contraction_mm=30.0)
    assert wide.pressure_for(30.0) == pytest.approx(15.0)
    assert wide.contraction_for(15.0) == pytest.approx(30.0)


def test_profiles_name_the_papers_fits() -> None:
    assert (JAW.profile_id, MUSCLE.profile_id) == ("paper-eq7", "paper-eq9")


@pytest.mark.parametrize(
    ("pressure", "force"),
    [(1.0, 0.0), (1.19, 0.0), (1.2, 0.0), (1.21, 1.05), (1.5, 2.5), (3.0, 10.0), (0.4, 0.0)],
)
def test_proxy_is_five_newtons_per_psi_above_a_fifth_of_a_psi(
    pressure: float, force: float
) -> None:
    assert ForceProxy().force(pressure) == pytest.approx(force, abs=1e-9)


def test_proxy_needs_a_rise_strictly_above_its_threshold() -> None:
    assert ForceProxy(baseline_psig=0.0).force(0.2) == 0.0
    assert ForceProxy(baseline_psig=0.0).force(0.2000001) == pytest.approx(1.0000005)


def test_proxy_baseline_and_inverse() -> None:
    held = ForceProxy(baseline_psig=0.96)
    assert held.force(1.46) == pytest.approx(2.5)
    assert held.pressure_for(2.5) == pytest.approx(1.46)
    assert ForceProxy().pressure_for(-3.0) == 1.0
    assert ForceProxy().pressure_for(10.0) == pytest.approx(3.0)
