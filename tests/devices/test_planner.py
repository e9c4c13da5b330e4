"""The virtual planner's velocity profiles against their analytic times (pure: no ports),
then on a pty: M400 returns when the profile ends and nothing is lost or duplicated."""

from __future__ import annotations

import math
import time
from dataclasses import replace

import pytest

from devices.marlin.driver import MarlinGantry
from devices.marlin.planner import Kinematics, Planner, limited_speed
from devices.marlin.virtual_settings import VirtualMarlinSettings
from devices.virtual_hardware import VirtualHardware
from tests.devices.conftest import FAST_MARLIN, FAST_TIMEOUTS, executed

ORIGIN = (0.0, 0.0, 0.0)


def test_a_long_move_is_a_trapezoid_of_the_default_acceleration() -> None:
    planner = Planner(ORIGIN)
    planner.add((300.0, 0.0, 0.0), 300.0, now=0.0)
    # 0.1 s up to 300 mm/s (15 mm), 270 mm cruising (0.9 s), 0.1 s down: 1.1 s.
    assert planner.next_event(0.0) == pytest.approx(300 / 300 + 300 / 3000)
    assert planner.position(0.05)[0] == pytest.approx(3000 * 0.05**2 / 2)
    assert planner.position(0.55)[0] == pytest.approx(15.0 + 300 * 0.45)
    assert planner.position(1.05)[0] == pytest.approx(300 - 3000 * 0.05**2 / 2)
    assert planner.position(1.2) == (300.0, 0.0, 0.0)
    assert planner.empty(1.2)


def test_without_ramps_every_move_is_at_constant_speed() -> None:
    planner = Planner(ORIGIN, kinematics=Kinematics().without_ramps())
    planner.add((30.0, 0.0, 0.0), 300.0, now=0.0)  # 0.1 s
    planner.add((30.0, 0.0, 1.0), 300.0, now=0.0)  # then 0.2 s at Z's 5 mm/s
    assert planner.position(0.05) == pytest.approx((15.0, 0.0, 0.0))
    assert planner.position(0.2) == pytest.approx((30.0, 0.0, 0.5))
    assert planner.next_event(0.2) == pytest.approx(0.3)
    assert VirtualMarlinSettings().kinematics == Kinematics().without_ramps()


def test_a_short_move_is_a_triangle() -> None:
    planner = Planner(ORIGIN)
    planner.add((0.0, 10.0, 0.0), 300.0, now=0.0)
    half = math.sqrt(10.0 / 3000)  # peak sqrt(a d) = 173 mm/s, below the feedrate
    assert planner.next_event(0.0) == pytest.approx(2 * half)
    assert planner.position(half)[1] == pytest.approx(5.0)


def test_z_is_limited_by_its_own_feedrate_and_acceleration() -> None:
    assert limited_speed(ORIGIN, (0, 0, 10), 100.0, (300, 300, 5)) == pytest.approx(5.0)
    planner = Planner(ORIGIN)
    planner.add((0.0, 0.0, 1.0), 300.0, now=0.0)  # 5 mm/s reached in 0.05 s at 100 mm/s^2
    assert planner.next_event(0.0) == pytest.approx(1.0 / 5 + 5 / 100)


def test_queued_blocks_blend_straight_on_and_stop_at_a_reversal() -> None:
    straight = Planner(ORIGIN)
    straight.add((150.0, 0.0, 0.0), 300.0, now=0.0)
    straight.add((300.0, 0.0, 0.0), 300.0, now=0.0)  # re-planned: no stop in between
    assert straight.position(0.55)[0] == pytest.approx(150.0)
    assert straight.position(1.099)[0] == pytest.approx(300.0, abs=0.01)
    short_first = Planner(ORIGIN)
    short_first.add((2.0, 0.0, 0.0), 300.0, now=0.0)  # ends at sqrt(2 a d) = 110 mm/s
    short_first.add((102.0, 0.0, 0.0), 300.0, now=0.0)
    assert short_first.next_event(0.0) == pytest.approx(math.sqrt(2 * 2.0 / 3000))
    assert not short_first.empty(0.4399) and short_first.empty(0.4401)  # as one 102 mm move
    back = Planner(ORIGIN)
    back.add((150.0, 0.0, 0.0), 300.0, now=0.0)
    back.add((0.0, 0.0, 0.0), 300.0, now=0.0)
    assert back.position(0.6) == pytest.approx((150.0, 0.0, 0.0))  # at rest on the corner
    assert back.free_blocks(0.61) == back.blocks - 1


def test_a_corner_is_taken_at_the_junction_deviation_speed() -> None:
    jd = Kinematics().junction_deviation_mm
    planner = Planner(ORIGIN)
    planner.add((100.0, 0.0, 0.0), 300.0, now=0.0)
    planner.add((100.0, 100.0, 0.0), 300.0, now=0.0)
    sin_half = math.sqrt(0.5)
    corner = math.sqrt(3000 * jd * sin_half / (1 - sin_half))  # 9.7 mm/s
    one = (100 - (300**2 - corner**2) / 6000 - 15) / 300 + 0.1 + (300 - corner) / 3000
    assert planner.next_event(0.0) == pytest.approx(one)


def test_a_running_block_keeps_its_plan_and_stop_keeps_the_position() -> None:
    planner = Planner(ORIGIN)
    planner.add((30.0, 0.0, 0.0), 300.0, now=0.0)
    end_first = planner.next_event(0.0)
    planner.add((60.0, 0.0, 0.0), 300.0, now=0.01)  # the first block runs: it still stops
    assert planner.next_event(0.01) == pytest.approx(end_first)
    assert planner.position(end_first + 1e-6) == pytest.approx((30.0, 0.0, 0.0), abs=1e-3)
    here = planner.stop(end_first + 0.05)  # 0.05 s into the second block, from rest
    assert here == pytest.approx((30.0 + 3000 * 0.05**2 / 2, 0.0, 0.0))
    assert planner.empty(end_first + 0.05)


async def test_m400_returns_when_the_profile_ends_and_nothing_is_lost() -> None:
    slow = replace(FAST_MARLIN, acceleration=True, travel_accel_mm_s2=500.0)  # obvious ramps
    with VirtualHardware(gantry=slow) as hw:
        driver = MarlinGantry(hw.ports.gantry, timeouts=FAST_TIMEOUTS)
        await driver.connect()
        await driver.home()
        t0 = time.monotonic()
        await driver.move(200.0, 0.0, 0.0, feed_mm_s=300.0)
        await driver.settled_position()
        took = time.monotonic() - t0
        profile = 200 / 300 + 300 / 500  # 1.27 s (constant speed would be 0.67 s)
        assert profile - 0.02 < took < profile + 0.3, took
        hw.inject("gantry.drop_ok=1")
        for x in (210.0, 220.0, 230.0, 240.0):
            await driver.move(x, 0.0, 0.0)
        assert await driver.settled_position() == (240.0, 0.0, 0.0)
        moves = [c.split(" F")[0] for c in executed(hw, "G1")]
        assert moves == [f"G1 X{x:.3f} Y0.000 Z0.000" for x in (200, 210, 220, 230, 240)]
        assert hw.gantry.carriage_mm(time.monotonic()) == pytest.approx((240.0, 0.0, 0.0))
        await driver.close()
