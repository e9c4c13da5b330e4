"""The drivers' limit checks at their edges, over the virtual firmwares on real ptys.

Every refusal must name the problem and send nothing; every value on the safe side of a
limit, including the limit itself, must go out unchanged.
"""

from __future__ import annotations

import math
import re

import pytest

from devices.errors import SafetyLimitExceeded
from devices.marlin.driver import MarlinGantry
from devices.marlin.settings import GantryLimits
from devices.regulator.driver import PneumaticRegulator
from devices.regulator.protocol import Port
from devices.virtual_hardware import VirtualHardware


async def test_refused_moves_name_the_problem_and_send_nothing(
    hardware: VirtualHardware, gantry: MarlinGantry
) -> None:
    await gantry.home()
    sent = len(hardware.gantry.executed)
    with pytest.raises(SafetyLimitExceeded, match=re.escape("move target (nan, 1.0, 2.0) is not")):
        await gantry.move(math.nan, 1.0, 2.0)
    with pytest.raises(SafetyLimitExceeded, match=re.escape("feedrate 0.0 mm/s must be positive")):
        await gantry.move(10.0, 10.0, 10.0, feed_mm_s=0.0)
    outside = "move target (600.0, 0.0, 0.0) mm is outside the workspace"
    outside += " (0.0, 0.0, 0.0)..(510.0, 510.0, 510.0) mm; nothing was sent"
    with pytest.raises(SafetyLimitExceeded, match=re.escape(outside)):
        await gantry.move(600.0, 0.0, 0.0)
    assert len(hardware.gantry.executed) == sent


async def test_a_requested_feedrate_and_the_rounded_target_go_out(gantry: MarlinGantry) -> None:
    await gantry.home()
    move = await gantry.move(10.4, 20.00049, 0.0, feed_mm_s=10.0)
    assert (move.x, move.y, move.z) == (10.4, 20.0, 0.0)
    assert move.feed_mm_min == 600.0
    assert move.command == "G1 X10.400 Y20.000 Z0.000 F600.0"
    assert gantry.target_mm == (10.4, 20.0, 0.0), "the next move's feed starts from here"
    slow = await gantry.move(10.4, 20.5, 0.0, feed_mm_s=0.5)
    assert slow.feed_mm_min == 30.0


def test_the_feed_limit_follows_the_slowest_axis_of_the_move() -> None:
    gantry = MarlinGantry("/dev/null")
    assert gantry.feed_limit((1.0, 2.0, 3.0)) == 5.0, "unknown start: the slowest axis"
    gantry.target_mm = (100.0, 100.0, 100.0)
    assert gantry.feed_limit((200.0, 100.0, 100.0)) == pytest.approx(300.0)
    assert gantry.feed_limit((100.0, 100.0, 103.0)) == pytest.approx(5.0)
    assert gantry.feed_limit((103.0, 100.0, 104.0)) == pytest.approx(5.0 * 5.0 / 4.0)
    assert gantry.feed_limit((200.0, 100.0, 100.0), 50.0) == 50.0
    assert gantry.feed_limit((100.0, 100.0, 100.0)) == 5.0, "no move: the slowest axis"
    assert gantry.feed_limit((100.5, 100.0, 100.0)) == pytest.approx(300.0), "half a mm in X"
    gantry.target_mm = (0.0, 0.0, 0.0)
    assert gantry.feed_limit((1e-9, 0.0, 0.0)) == 5.0, "a nanometre is no move"
    two_axes = MarlinGantry("/dev/null", limits=GantryLimits(max_feed_mm_s=(300.0, 300.0)))  # type: ignore[arg-type]
    two_axes.target_mm = (0.0, 0.0, 0.0)
    with pytest.raises(ValueError):
        two_axes.feed_limit((1.0, 1.0, 1.0))


@pytest.mark.parametrize(("port", "psi"), [(Port.MUSCLE, 0.0), (Port.JAW1, 0.5), (Port.JAW2, 2.5),
                                          (Port.MUSCLE, 12.0)])  # fmt: skip
async def test_set_points_up_to_the_limit_itself_are_sent(
    regulator: PneumaticRegulator, port: Port, psi: float
) -> None:
    sent = await regulator.set_pressure(port, psi)
    assert sent.setpoint(port) == pytest.approx(psi, abs=12 / 255)


async def test_refused_set_points_name_the_port_the_value_and_the_limit(
    hardware: VirtualHardware, regulator: PneumaticRegulator
) -> None:
    before = len(hardware.regulator.executed)
    message = "JAW2 set-point 3.0 psig is outside 0..2.5 psig; nothing was sent"
    with pytest.raises(SafetyLimitExceeded, match=re.escape(message)):
        await regulator.set_pressure(Port.JAW2, 3.0)
    muscle = "MUSCLE set-point 13.0 psig is outside 0..12.0 psig"
    with pytest.raises(SafetyLimitExceeded, match=re.escape(muscle)):
        await regulator.set_pressure(Port.MUSCLE, 13.0)
    with pytest.raises(SafetyLimitExceeded, match="radial contraction nan mm is not finite"):
        await regulator.set_muscle_contraction(math.nan)
    assert len(hardware.regulator.executed) == before


async def test_a_negative_contraction_is_clamped_to_an_open_grasper(
    regulator: PneumaticRegulator,
) -> None:
    sent = await regulator.set_muscle_contraction(-2.0)
    assert sent.contraction_mm == 0.0
    assert sent.pressure_psig == 0.0
