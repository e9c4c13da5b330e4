"""The jaw force law against Eq. 7 and the isothermal cavity written out by hand."""

from __future__ import annotations

import pytest

from devices.calibration import JawCalibration
from sim.geometry import JawPressureModel
from sim.jaw_model import JawModel

ATM = 14.696
MODEL = JawModel()


def eq7(p: float, lval: float) -> float:
    return (0.0416 + 0.505 * p**1.0647) * (0.179 ** (2 * p) * lval**2 + 0.891**p * lval + 5.4641)


def cavity(held: float, lval: float, depth: float = 20.0) -> float:
    return (held + ATM) * depth / (depth - lval) - ATM


@pytest.mark.parametrize("indentation", [0.5, 2.0, 3.0, 6.0])
def test_beyond_the_onset_the_force_is_eq7_at_the_compressed_cavity(indentation: float) -> None:
    assert MODEL.pressure(1.0, indentation) == pytest.approx(cavity(1.0, indentation), rel=1e-9)
    expected = eq7(cavity(1.0, indentation), indentation)
    assert MODEL.force(1.0, indentation) == pytest.approx(expected, rel=1e-9)


def test_three_millimetres_at_one_psig_is_the_documented_point() -> None:
    assert MODEL.pressure(1.0, 3.0) == pytest.approx(3.77, abs=0.01)
    assert MODEL.force(1.0, 3.0) == pytest.approx(15.7, abs=0.1)


@pytest.mark.parametrize(
    ("indentation", "ramp"), [(0.0, 0.0), (0.05, 0.25), (0.1, 0.5), (0.2, 1.0)]
)
def test_the_force_ramps_in_from_zero_over_the_onset(indentation: float, ramp: float) -> None:
    assert MODEL.onset(indentation) == pytest.approx(ramp)
    expected = ramp * eq7(cavity(1.0, indentation), indentation)
    assert MODEL.force(1.0, indentation) == pytest.approx(expected, rel=1e-9, abs=1e-12)


def test_a_free_or_retracted_pad_pushes_with_nothing() -> None:
    assert MODEL.force(1.0, 0.0) == 0.0
    assert MODEL.force(1.0, -0.3) == 0.0
    assert MODEL.onset(-1.0) == 0.0
    assert MODEL.onset(5.0) == 1.0


def test_the_cavity_is_capped_short_of_a_flattened_jaw() -> None:
    assert MODEL.pressure(1.0, 25.0) == pytest.approx(cavity(1.0, 19.0), rel=1e-9)
    assert MODEL.pressure(1.0, -2.0) == pytest.approx(1.0)


def test_the_model_takes_its_calibration_cavity_and_onset() -> None:
    stiff = JawModel(JawCalibration(b=1.0), JawPressureModel(cavity_depth_mm=10.0), onset_mm=0.4)
    assert stiff.onset(0.1) == pytest.approx(0.25)
    by_hand = (0.0416 + 1.0 * cavity(0.5, 1.0, 10.0) ** 1.0647) * (
        0.179 ** (2 * cavity(0.5, 1.0, 10.0)) + 0.891 ** cavity(0.5, 1.0, 10.0) + 5.4641
    )
    assert stiff.force(0.5, 1.0) == pytest.approx(by_hand, rel=1e-9)
