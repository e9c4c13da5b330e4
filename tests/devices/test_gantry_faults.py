"""The Marlin driver against hostile boards on pseudo-terminals: silent, busy forever, dripping.

Every wait must be bounded by what the command should take, and a slow reply must not be
mistaken for a lost one.
"""

from __future__ import annotations

import asyncio
import time
from dataclasses import replace

import pytest

from devices.errors import DeviceTimeout, NotConnected
from devices.marlin.driver import MarlinGantry
from devices.virtual_hardware import VirtualHardware
from tests.devices.conftest import FAST_MARLIN, FAST_TIMEOUTS, executed


@pytest.mark.parametrize(
    ("keepalive_required", "bounds"),
    [
        # 1 s of motion x 1.5 + 0.4 s margin, then 2 retransmissions of 0.4 s: about 2.7 s.
        (False, (2.3, 3.5)),
        # a board that keeps alive is late after 0.5 s of silence: 0.5 + 2 x 0.4 s.
        (True, (1.1, 2.0)),
    ],
)
async def test_a_board_silent_during_m400_is_given_up_on_in_bounded_time(
    hardware: VirtualHardware, keepalive_required: bool, bounds: tuple[float, float]
) -> None:
    timeouts = replace(FAST_TIMEOUTS, keepalive_required=keepalive_required)
    gantry = MarlinGantry(hardware.ports.gantry, timeouts=timeouts)
    await gantry.connect()
    await gantry.home()
    await gantry.move(0.0, 0.0, 5.0)  # 1 s of motion planned
    hardware.inject("gantry.silent")
    t0 = time.monotonic()
    with pytest.raises(DeviceTimeout, match=r"the gantry on .* did not answer 'M400'"):
        await gantry.settled_position()
    assert bounds[0] < time.monotonic() - t0 < bounds[1]
    await gantry.close()


async def test_a_board_silent_during_homing_is_noticed_by_its_missing_keepalives() -> None:
    far = replace(FAST_MARLIN, start_mm=(0.0, 0.0, 100.0))  # G28 travels 100 mm at 4 mm/s
    with VirtualHardware(gantry=far) as hw:
        driver = MarlinGantry(hw.ports.gantry, timeouts=FAST_TIMEOUTS)
        await driver.connect()
        homing = asyncio.ensure_future(driver.home())
        await asyncio.sleep(0.4)  # busy keep-alives have come in
        assert driver.stats["chatter"] >= 0 and not homing.done()
        hw.inject("gantry.silent")
        t0 = time.monotonic()
        with pytest.raises(DeviceTimeout, match="did not answer 'G28'"):
            await homing
        # silent for keepalive_s (0.5 s), then 2 retransmissions of 0.4 s
        assert time.monotonic() - t0 < 2.0
        await driver.close()


async def test_a_board_busy_forever_is_given_up_on(hardware: VirtualHardware) -> None:
    timeouts = replace(FAST_TIMEOUTS, busy_cap_s=1.0)
    driver = MarlinGantry(hardware.ports.gantry, timeouts=timeouts)
    await driver.connect()
    hardware.inject("gantry.busy_forever")
    t0 = time.monotonic()
    with pytest.raises(DeviceTimeout, match=r"within 0.4 s and 1.0 s of keep-alives"):
        await driver.settled_position()
    assert 1.2 < time.monotonic() - t0 < 2.0
    await driver.close()


async def test_dripped_replies_arrive_whole() -> None:
    """Every byte 5 ms apart: M115's reply takes over a second against a 0.4 s deadline."""
    quiet = replace(FAST_MARLIN, temperature_report_s=0.0)  # chatter would outrun the drip
    with VirtualHardware(gantry=quiet) as hw:
        hw.inject("gantry.drip=5")
        driver = MarlinGantry(hw.ports.gantry, timeouts=FAST_TIMEOUTS)
        await driver.connect()
        assert driver.capabilities.firmware == "Marlin 2.0.9.3 (virtual)"
        assert driver.capabilities.emergency_parser
        assert len(driver.capabilities.flags) == 5
        await driver.home()
        await driver.move(5.0, 0.0, 0.0)
        assert await driver.settled_position() == (5.0, 0.0, 0.0)
        assert driver.stats["retransmissions"] == 0
        handshake_and_home = ["M110 N0", "M115", "G90", "M114", "M503", "G28", "M114"]
        move = ["G1 X5.000 Y0.000 Z0.000 F18000.0", "M400", "M114"]
        assert executed(hw) == [*handshake_and_home, *move]
        await driver.close()


async def test_a_stopped_gantry_never_retransmits_a_move(
    hardware: VirtualHardware, gantry: MarlinGantry
) -> None:
    """A move whose ``ok`` was lost when the stop latches: it is not recovered by sending it
    again (had the board missed it, the copy would run after the stop)."""
    hardware.inject("gantry.drop_ok=1")
    moving = asyncio.ensure_future(gantry.move(10.0, 0.0, 0.0))
    await asyncio.sleep(0.1)  # executed, its ok lost; the 0.4 s deadline has not passed
    await gantry.quick_stop()
    with pytest.raises(NotConnected, match="stopped"):
        await moving
    assert hardware.gantry.rejected == []  # no copy was sent
    assert executed(hardware, "G1") == ["G1 X10.000 Y0.000 Z0.000 F18000.0"]
