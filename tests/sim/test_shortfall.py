"""Timeout reasons: each phase's missing condition, measured against the right point."""

from __future__ import annotations

import pytest

from controllers import GrasperController
from controllers.encoding import Thresholds
from sim.shortfall import controller_thresholds, shortfall

OBJ = (0.0, 0.0, -0.315)
TAR = (0.15, 0.15, -0.335)
TH = Thresholds()


@pytest.mark.parametrize(
    ("phase", "grasper", "expected"),
    [
        (1, (-0.1, -0.02, -0.285),
         "grasper 10.0 cm from the object (0.000, 0.000, -0.315) m, most in x"
         " (phase I ends within 8.0 cm)"),
        (4, (0.0, 0.0, -0.3), "grasper 1.5 cm from the lift point (0.000, 0.000, -0.285) m,"
         " most in z (phase IV ends within 1.0 cm)"),
        (5, (0.0, 0.02, -0.305), "grasper 15.0 cm from the target (0.150, 0.150, -0.335) m,"
         " most in x (phase V ends within 8.0 cm)"),
        (8, (0.15, 0.15, -0.33), "grasper 2.5 cm from the retract point (0.150, 0.150,"
         " -0.305) m, most in z (phase VIII ends within 1.0 cm)"),
    ],
)  # fmt: skip
def test_motion_phases_name_the_point_and_the_distance_left(
    phase: int, grasper: tuple[float, float, float], expected: str
) -> None:
    assert shortfall(phase, grasper, (0.0, 0.0, 0.0), OBJ, TAR, TH) == expected


def test_grip_and_release_name_the_forces() -> None:
    assert shortfall(3, OBJ, (4.0, 15.0, 20.5), OBJ, TAR, TH) == (
        "jaws 1, 2 at 4.0, 15.0 N of the 15 N grip threshold (jaw 3 at 20.5 N)"
    )
    assert shortfall(7, TAR, (0.3, 0.0, 1.2), OBJ, TAR, TH) == (
        "total jaw force 1.5 N, release needs below 0.5 N (jaws at 0.3, 0.0, 1.2 N)"
    )
    with pytest.raises(ValueError, match=r"1\.\.8"):
        shortfall(9, TAR, (0.0, 0.0, 0.0), OBJ, TAR, TH)


def test_thresholds_come_from_the_weights_record() -> None:
    shipped = GrasperController.load()
    assert controller_thresholds(shipped) == Thresholds(**shipped.metadata["thresholds"])
    retrained = type("Retrained", (), {"metadata": {"thresholds": {
        **TH.as_dict(), "grip_n": 12.0}}})()  # fmt: skip
    assert controller_thresholds(retrained).grip_n == 12.0
    older = type("Older", (), {"metadata": {"training": {"thresholds": {
        **TH.as_dict(), "grip_n": 13.0}}}})()  # fmt: skip
    assert controller_thresholds(older).grip_n == 13.0
    assert controller_thresholds(object()) == TH
