"""The carriage read from M114's stepper counts, over real ptys to the virtual Marlin: it
advances during a move without waiting for it, steps per mm are learnt from M503 in every
dialect, a board whose counts cannot be trusted is refused, and the rig keeps each target
within one period's travel of the carriage it measured."""

from __future__ import annotations

import asyncio
import itertools
from dataclasses import replace

import pytest

from devices.errors import ProtocolError
from devices.hardware_rig import HardwareRig
from devices.marlin.counts import disagreement, parse_counts, parse_steps_per_mm
from devices.marlin.driver import MarlinGantry
from devices.marlin.virtual_settings import DIALECTS, VirtualMarlinSettings
from devices.rig import Command
from devices.virtual_hardware import VirtualHardware
from tests.devices.conftest import FAST_MARLIN, FAST_REGULATOR, FAST_TIMEOUTS, executed
from tests.devices.test_hardware_rig import is_safe, make_rig

PERIOD_S = 0.1
Z_STEP_M = 0.005 * PERIOD_S
"""One period's travel in z at the CR-10 S5's 5 mm/s."""


@pytest.mark.parametrize(
    "line",
    [
        "X:1.00 Y:2.00 Z:3.00 E:0.00 Count X: 80 Y:160 Z:2400",
        "X:1.00 Y:2.00 Z:3.00 E:0.00 Count X:80 Y:160 Z:2400",
        "ok X:1.00 Y:2.00 Z:3.00 E:0.00 Count: A:80 B:160 C:2400",
        "X: 1.00 Y: 2.00 Z: 3.00 E: 0.00 Count X: 80 Y: 160 Z: 2400",
    ],
)
def test_count_forms_parse(line: str) -> None:
    assert parse_counts([line]) == (80, 160, 2400)


@pytest.mark.parametrize(
    "line",
    [
        "echo: M92 X80.00 Y80.00 Z800.00 E93.00",  # Marlin 2.x
        "echo:  M92 X80.00 Y80.00 Z800.00 E93.00",  # Marlin 1.x
        "echo:M92 X80 Y80 Z800",
        "M92 X80.000 Y80.000 Z800.000",
    ],
)
def test_m92_lines_parse(line: str) -> None:
    assert parse_steps_per_mm(["echo:; Steps per unit:", line]) == (80.0, 80.0, 800.0)


def test_counts_at_rest_must_match_the_position_within_a_step() -> None:
    steps = (80.0, 80.0, 800.0)
    assert disagreement((100.0, 50.0, 7.5), (8000, 4001, 6000), steps) is None
    assert "M206" in str(disagreement((100.0, 50.0, 7.5), (8000, 4000, 6020), steps))
    # The same counts over a misreported Z (400 steps/mm): 15 mm, not 7.5.
    assert disagreement((100.0, 50.0, 7.5), (8000, 4000, 6000), (80.0, 80.0, 400.0))


async def test_the_carriage_read_during_a_move_lies_between_start_and_target_and_advances(
    hardware: VirtualHardware, gantry: MarlinGantry
) -> None:
    await gantry.move(30.0, 40.0, 5.0)  # 1 s: z's 5 mm/s limits the path
    loop = asyncio.get_running_loop()
    readings = []
    for _ in range(6):
        await asyncio.sleep(0.1)
        readings.append(await gantry.carriage_position())
        truth = hardware.gantry.carriage_mm(loop.time())
        assert gantry.target_mm == (30.0, 40.0, 5.0)  # M114's X: Y: Z: is the target
        assert readings[-1][2] == pytest.approx(truth[2], abs=0.05 * 5.0)  # within 50 ms
    for (x0, y0, z0), (x1, y1, z1) in itertools.pairwise(readings):
        assert 0.0 < x0 < x1 < 30.0 and 0.0 < y0 < y1 < 40.0 and 0.0 < z0 < z1 < 5.0
    assert executed(hardware)[-7:-6] == ["G1 X30.000 Y40.000 Z5.000 F3014.9"]
    assert executed(hardware)[-6:] == ["M114"] * 6  # no M400: no read waited on the motion
    await asyncio.sleep(0.5)
    assert await gantry.carriage_position() == (30.0, 40.0, 5.0)


@pytest.mark.parametrize("name", sorted(DIALECTS))
async def test_steps_per_mm_are_learnt_from_m503_in_every_dialect(name: str) -> None:
    steps = (100.0, 160.0, 400.0)
    board = replace(
        FAST_MARLIN,
        dialect=DIALECTS[name],
        advanced_ok=name == "terse",
        steps_per_mm=steps,
        start_mm=(50.0, 60.0, 7.0),
        home_mm=(50.0, 60.0, 7.0),
    )
    with VirtualHardware(gantry=board) as hw:
        driver = MarlinGantry(hw.ports.gantry, timeouts=FAST_TIMEOUTS)
        await driver.connect()
        assert driver.steps_per_mm == steps
        await driver.home()
        assert await driver.carriage_position() == (50.0, 60.0, 7.0)
        await driver.move(50.0, 60.0, 9.0)  # 0.4 s
        await asyncio.sleep(0.2)
        x, y, z = await driver.carriage_position()
        assert (x, y) == (50.0, 60.0) and 7.0 < z < 9.0
        assert await driver.settled_position() == (50.0, 60.0, 9.0)
        assert await driver.carriage_position() == (50.0, 60.0, 9.0)
        await driver.close()


@pytest.mark.parametrize(
    ("board", "reason"),
    [
        (replace(FAST_MARLIN, workspace_offset_mm=(0.0, 0.0, 2.0)), r"M206"),
        (replace(FAST_MARLIN, report_settings=False), r"M503 settings report gave no M92"),
    ],
    ids=["counts-disagree-after-homing", "no-steps-per-mm"],
)
async def test_a_board_whose_counts_cannot_be_trusted_is_refused(
    board: VirtualMarlinSettings, reason: str
) -> None:
    with VirtualHardware(gantry=board, regulator=FAST_REGULATOR) as hw:
        driver = MarlinGantry(hw.ports.gantry, timeouts=FAST_TIMEOUTS)
        await driver.connect()
        await driver.home()
        with pytest.raises(ProtocolError, match=reason):
            await driver.carriage_position()
        await driver.move(3.0, 0.0, 0.0)
        assert await driver.settled_position() == (3.0, 0.0, 0.0)  # the settled read works
        await driver.close()
        rig = make_rig(hw)
        with pytest.raises(ProtocolError, match=reason):
            await rig.connect()  # caught at connect, not mid-trial
        await asyncio.sleep(0.05)
        assert is_safe(hw) and not rig.connected
        await rig.close()


async def paced_descent(rig: HardwareRig, steps: int) -> list[tuple[float, float]]:
    """Ask far up every period; the (measured z, sent z) of each step."""
    loop = asyncio.get_running_loop()
    deadline = loop.time()
    pairs = []
    for _ in range(steps):
        measured = (await rig.read()).grasper
        sent = await rig.send(Command(measured[0], measured[1], -0.3, 0.0))
        assert sent.position[:2] == pytest.approx(measured[:2], abs=1e-9)
        pairs.append((measured[2], sent.z))
        deadline += PERIOD_S
        await asyncio.sleep(max(0.0, deadline - loop.time()))
    return pairs


async def test_each_target_is_one_period_ahead_of_the_measured_carriage_at_full_speed(
    hardware: VirtualHardware,
) -> None:
    rig = make_rig(hardware)
    await rig.connect()
    try:
        pairs = await paced_descent(rig, 12)
    finally:
        await rig.close()
    for measured, sent in pairs:
        assert sent - measured == pytest.approx(Z_STEP_M, abs=1e-6)
    # Moves queue, so the carriage keeps most of the axis's speed (each G1 reaches the
    # planner ~two command latencies after its read): half a period per step would
    # climb 0.25 mm per step.
    climbed = pairs[-1][0] - pairs[0][0]
    assert climbed >= 0.7 * Z_STEP_M * (len(pairs) - 1), pairs


async def test_sends_between_reads_never_run_ahead_of_the_measured_carriage(
    hardware: VirtualHardware,
) -> None:
    rig = make_rig(hardware)
    await rig.connect()
    try:
        x, y, z = (await rig.read()).grasper
        far = Command(x, y, -0.3, 0.0)
        sent = [(await rig.send(far)).z for _ in range(3)]
        await asyncio.sleep(0.4)
        settled = (await rig.read()).grasper[2]
    finally:
        await rig.close()
    assert sent == pytest.approx([z + Z_STEP_M] * 3, abs=1e-9)  # clipped from the read
    assert settled == pytest.approx(z + Z_STEP_M, abs=1e-6)
