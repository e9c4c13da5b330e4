"""The serial life cycle on real pseudo-terminals: opening a port (slow, late or missing
boot banners) and a board reset, which loses the position until the board is homed.

Every test checks the virtual firmware's own log of executed commands: nothing lost at
the start of a session, nothing moved between a reset and the G28 after it.
"""

from __future__ import annotations

import asyncio
import time
from dataclasses import replace

import pytest

from devices.errors import BoardReset, NotHomed
from devices.marlin.driver import MarlinGantry
from devices.regulator.protocol import Action, Port
from devices.rig import Command
from devices.virtual_hardware import VirtualHardware
from tests.devices.conftest import FAST_MARLIN, FAST_REGULATOR, FAST_TIMEOUTS, executed
from tests.devices.test_hardware_rig import make_rig

HANDSHAKE = ["M110 N0", "M115", "G90", "M114", "M503"]
MOVES = ("G0", "G1")


def after_last_reset(hw: VirtualHardware) -> list[str]:
    """Commands executed since the last handshake began (the board's last boot)."""
    commands = executed(hw)
    start = max(i for i, c in enumerate(commands) if c == "M110 N0")
    return commands[start:]


async def test_a_reset_loses_the_position_and_moves_wait_for_g28(
    hardware: VirtualHardware, gantry: MarlinGantry
) -> None:
    await gantry.move(20.0, 10.0, 0.0)
    assert await gantry.settled_position() == (20.0, 10.0, 0.0)
    hardware.inject("gantry.board_reset")
    await asyncio.sleep(0.1)
    with pytest.raises(BoardReset, match=rf"gantry on {hardware.ports.gantry} reset"):
        await gantry.position()
    # The carriage did not move; the firmware now believes it is at the origin.
    loop = asyncio.get_running_loop()
    assert hardware.gantry.carriage_mm(loop.time()) == pytest.approx((20.0, 10.0, 0.0))
    assert await gantry.position() == (0.0, 0.0, 0.0)
    assert not hardware.gantry.homed and gantry.position_lost is not None
    for target in ((5.0, 0.0, 0.0), (20.0, 10.0, 0.0)):
        with pytest.raises(NotHomed, match="home it \\(G28\\) first"):
            await gantry.move(*target)
    assert not any(c.startswith(MOVES) for c in after_last_reset(hardware))
    await gantry.home()
    assert gantry.position_lost is None
    await gantry.move(5.0, 0.0, 0.0)
    assert await gantry.settled_position() == (5.0, 0.0, 0.0)
    assert hardware.gantry.carriage_mm(loop.time()) == pytest.approx((5.0, 0.0, 0.0))
    since = after_last_reset(hardware)
    assert since[:5] == HANDSHAKE
    assert since.index("G28") < since.index("G1 X5.000 Y0.000 Z0.000 F18000.0")


async def test_the_open_resets_the_board_so_moves_need_homing_first(
    hardware: VirtualHardware,
) -> None:
    driver = MarlinGantry(hardware.ports.gantry, timeouts=FAST_TIMEOUTS)
    await driver.connect()
    try:
        assert hardware.gantry.resets == 1 and driver.position_lost is not None
        with pytest.raises(NotHomed):
            await driver.move(1.0, 0.0, 0.0)
        assert executed(hardware) == HANDSHAKE
    finally:
        await driver.close()


async def test_a_rig_reset_mid_trial_goes_safe_and_never_moves_before_homing(
    hardware: VirtualHardware,
) -> None:
    rig = make_rig(hardware)
    rig.settings = replace(rig.settings, home_on_connect=False)
    await rig.gantry.connect()
    await rig.gantry.home()
    await rig.connect()
    try:
        await rig.send(Command(0.0, 0.0, -0.5, 12.0))
        hardware.inject("gantry.board_reset")
        with pytest.raises(BoardReset, match="reset"):
            for _ in range(20):
                await rig.read()
        assert rig.failure is not None and "reset" in str(rig.failure)
        await asyncio.sleep(0.05)
        assert hardware.regulator.action(Port.MUSCLE) == Action.OPEN  # made safe
        await rig.connect()  # this rig does not home on connect: it still may not move
        with pytest.raises(NotHomed, match="G1 was not sent"):
            await rig.send(Command(0.01, 0.0, -0.5, 0.0))
        await asyncio.sleep(0.05)
        assert hardware.regulator.action(Port.MUSCLE) == Action.OPEN
        assert not any(c.startswith(MOVES) for c in after_last_reset(hardware))
    finally:
        await rig.close()


async def test_a_slow_boot_loses_no_first_line() -> None:
    """The banner 1.5 s after the open: the handshake waits for it, then goes out whole."""
    slow = replace(FAST_MARLIN, boot_s=1.5, temperature_report_s=0.0)
    timeouts = replace(FAST_TIMEOUTS, banner_s=2.5)
    with VirtualHardware(gantry=slow, regulator=FAST_REGULATOR) as hw:
        driver = MarlinGantry(hw.ports.gantry, timeouts=timeouts)
        t0 = time.monotonic()
        await driver.connect()
        took = time.monotonic() - t0
        await driver.close()
    assert 1.5 <= took < 2.5
    assert executed(hw) == HANDSHAKE
    assert [c.line_number for c in hw.gantry.executed] == [0, 1, 2, 3, 4]
    assert hw.gantry.rejected == [] and driver.stats["retransmissions"] == 0


async def test_a_boot_slower_than_the_banner_wait_restarts_the_handshake() -> None:
    """Lines sent while the bootloader runs are lost; ``start`` arriving mid-handshake makes
    the driver wait for the banner and handshake again, with nothing executed twice."""
    slow = replace(FAST_MARLIN, boot_s=0.8, temperature_report_s=0.0)
    timeouts = replace(FAST_TIMEOUTS, banner_s=0.3)
    with VirtualHardware(gantry=slow, regulator=FAST_REGULATOR) as hw:
        driver = MarlinGantry(hw.ports.gantry, timeouts=timeouts)
        await driver.connect()
        assert await driver.position() == (0.0, 0.0, 0.0)
        await driver.close()
    assert executed(hw) == [*HANDSHAKE, "M114"]
    assert hw.gantry.rejected == []


async def test_a_board_without_banner_is_probed_after_the_wait_and_keeps_its_position() -> None:
    """No DTR reset: no banner, and the board still knows where it is (no homing needed)."""
    quiet = replace(FAST_MARLIN, reset_on_open=False, start_mm=(12.0, 3.0, 1.0))
    with VirtualHardware(gantry=quiet, regulator=FAST_REGULATOR) as hw:
        driver = MarlinGantry(hw.ports.gantry, timeouts=FAST_TIMEOUTS)
        t0 = time.monotonic()
        await driver.connect()
        took = time.monotonic() - t0
        assert driver.target_mm == (12.0, 3.0, 1.0) and driver.position_lost is None
        await driver.move(14.0, 3.0, 1.0)
        assert await driver.settled_position() == (14.0, 3.0, 1.0)
        await driver.close()
    assert FAST_TIMEOUTS.banner_s <= took < FAST_TIMEOUTS.banner_s + 0.5
    assert executed(hw)[:6] == [*HANDSHAKE, "G1 X14.000 Y3.000 Z1.000 F18000.0"]
    assert hw.gantry.resets == 0 and hw.gantry.rejected == []
