"""The drivers' limit objects against the CR-10 S5 and regulator numbers written out here.

Gantry: 510 x 510 x 510 mm, X/Y 300 mm/s, Z 5 mm/s; regulator: muscle at most 12 psig,
jaws 2.5 psig by default, no limit above the 12 psig the protocol can encode.
"""

from __future__ import annotations

import re

import pytest

from devices.errors import ConfigurationError
from devices.marlin.settings import GantryLimits
from devices.regulator.driver import PressureLimits
from devices.regulator.protocol import Port

CR10 = GantryLimits()


def test_gantry_defaults_are_the_cr10_s5() -> None:
    assert (CR10.lower_mm, CR10.upper_mm) == ((0.0, 0.0, 0.0), (510.0, 510.0, 510.0))
    assert CR10.max_feed_mm_s == (300.0, 300.0, 5.0)


@pytest.mark.parametrize(
    ("point", "inside"),
    [
        ((0.0, 0.0, 0.0), True),
        ((510.0, 510.0, 510.0), True),
        ((255.0, 10.0, 500.0), True),
        ((510.0000009, 0.0, 0.0), True),
        ((-0.0000009, 0.0, 0.0), True),
        ((510.000002, 0.0, 0.0), False),
        ((0.0, -0.000002, 0.0), False),
        ((0.0, 0.0, 511.0), False),
        ((0.0, 520.0, 0.0), False),
    ],
)
def test_workspace_membership_allows_a_micrometre_of_rounding(
    point: tuple[float, float, float], inside: bool
) -> None:
    assert CR10.contains(point) is inside


def test_a_tolerance_widens_the_workspace() -> None:
    assert CR10.contains((512.0, 0.0, 0.0), tol=2.5)
    assert not CR10.contains((512.0, 0.0, 0.0), tol=1.5)


def test_clip_moves_each_axis_into_its_range() -> None:
    assert CR10.clip((-5.0, 600.0, 100.0)) == (0.0, 510.0, 100.0)
    assert CR10.clip((700.0, -1.0, -3.0)) == (510.0, 0.0, 0.0)
    box = GantryLimits(lower_mm=(10.0, 20.0, 30.0), upper_mm=(40.0, 50.0, 60.0))
    assert box.clip((0.0, 55.0, 45.0)) == (10.0, 50.0, 45.0)
    assert box.contains((10.0, 50.0, 30.0)) and not box.contains((9.0, 50.0, 30.0))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"lower_mm": (0.0, 10.0, 0.0), "upper_mm": (510.0, 10.0, 510.0)}, "is empty"),
        ({"lower_mm": (600.0, 0.0, 0.0)}, "workspace (600.0, 0.0, 0.0)..(510.0, 510.0, 510.0)"),
        ({"max_feed_mm_s": (300.0, 0.0, 5.0)}, "feedrate limits must be positive: (300.0, 0.0"),
        ({"max_feed_mm_s": (300.0, 300.0, -5.0)}, "feedrate limits must be positive"),
    ],
)
def test_inconsistent_gantry_limits_are_refused(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(ConfigurationError, match=re.escape(message)):
        GantryLimits(**kwargs)  # type: ignore[arg-type]


def test_pressure_limits_per_port() -> None:
    limits = PressureLimits()
    assert limits.limit(Port.MUSCLE) == 12.0
    assert [limits.limit(p) for p in (Port.JAW1, Port.JAW2, Port.JAW3)] == [2.5, 2.5, 2.5]
    custom = PressureLimits(muscle_max_psig=9.5, jaw_max_psig=12.0)
    assert (custom.limit(Port.MUSCLE), custom.limit(Port.JAW3)) == (9.5, 12.0)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"muscle_max_psig": 0.0},
        {"muscle_max_psig": 12.01},
        {"jaw_max_psig": 0.0},
        {"jaw_max_psig": 12.5},
        {"muscle_max_psig": -1.0, "jaw_max_psig": 1.0},
    ],
)
def test_pressure_limits_beyond_the_protocol_are_refused(kwargs: dict[str, float]) -> None:
    with pytest.raises(ConfigurationError, match=r"pressure limits must be within 0\.\.12 psig"):
        PressureLimits(**kwargs)


def test_the_workspace_boundary_itself_is_inside_even_without_tolerance() -> None:
    assert CR10.contains((0.0, 0.0, 0.0), tol=0.0)
    assert CR10.contains((510.0, 510.0, 510.0), tol=0.0)
    assert CR10.contains((-1e-6, 510.0 + 1e-6, 0.0))
    assert not CR10.contains((510.0 + 1e-9, 0.0, 0.0), tol=0.0)


def test_a_point_with_the_wrong_number_of_axes_is_an_error_not_a_pass() -> None:
    with pytest.raises(ValueError):
        CR10.contains((1.0, 2.0))  # type: ignore[arg-type]
    with pytest.raises(ValueError):
        CR10.clip((1.0, 2.0, 3.0, 4.0))  # type: ignore[arg-type]
    with pytest.raises(ValueError):
        GantryLimits(lower_mm=(0.0, 0.0))  # type: ignore[arg-type]


def test_slow_but_positive_limits_are_accepted() -> None:
    assert GantryLimits(max_feed_mm_s=(0.5, 0.5, 0.5)).max_feed_mm_s == (0.5, 0.5, 0.5)
    low = PressureLimits(muscle_max_psig=0.5, jaw_max_psig=0.5)
    assert (low.limit(Port.MUSCLE), low.limit(Port.JAW1)) == (0.5, 0.5)
