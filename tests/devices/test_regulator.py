"""The regulator driver against the virtual regulator over real pseudo-terminals."""

from __future__ import annotations

import asyncio
import contextlib
import math
import os
import tty

import pytest

from devices.errors import NotConnected, PneumaticFault, PreparationFailed, SafetyLimitExceeded
from devices.regulator.driver import PneumaticRegulator
from devices.regulator.protocol import (
    JAWS,
    Action,
    Port,
    encode_command,
    encode_pressures,
    make_command,
)
from devices.virtual_hardware import VirtualHardware


async def test_connect_reads_banner_and_pressures(
    hardware: VirtualHardware, regulator: PneumaticRegulator
) -> None:
    assert regulator.messages == ["SoftGrasperController ready"]
    reading = await regulator.read()
    assert abs(reading.muscle) < 0.05 and all(abs(p) < 0.05 for p in reading.jaws)
    ignore_all = encode_command(make_command({}))
    assert ignore_all == b">!\x77\x77!<"
    assert len(hardware.regulator.executed) == 2  # connect's read and this one


async def test_muscle_follows_its_setpoint_first_order(
    hardware: VirtualHardware, regulator: PneumaticRegulator
) -> None:
    sent = await regulator.set_muscle_contraction(10.0)
    assert sent.contraction_mm == 10.0
    assert sent.pressure_psig == pytest.approx(5.85, abs=12 / 255)
    assert sent.sent.frame == b">!\x76\x77" + bytes([round(5.85 * 255 / 12)]) + b"!<"
    await asyncio.sleep(0.5)  # five time constants of the fast test muscle
    assert (await regulator.read()).muscle == pytest.approx(sent.pressure_psig, abs=0.05)
    clamped = await regulator.set_muscle_contraction(25.0)
    assert clamped.contraction_mm == 19.0
    assert clamped.pressure_psig == pytest.approx(9.53, abs=12 / 255)
    await regulator.vent()
    await asyncio.sleep(0.5)
    assert (await regulator.read()).muscle == pytest.approx(0.0, abs=0.05)


async def test_pressure_limits_are_enforced_before_sending(
    hardware: VirtualHardware, regulator: PneumaticRegulator
) -> None:
    before = len(hardware.regulator.executed)
    with pytest.raises(SafetyLimitExceeded, match=r"JAW2 set-point 3\.0"):
        await regulator.set_pressure(Port.JAW2, 3.0)
    with pytest.raises(SafetyLimitExceeded):
        await regulator.set_pressure(Port.MUSCLE, math.nan)
    with pytest.raises(SafetyLimitExceeded, match="unregulated INFLATE"):
        await regulator.send({Port.MUSCLE: Action.INFLATE})
    assert len(hardware.regulator.executed) == before


async def test_prepare_jaws_inflates_waits_then_holds(
    hardware: VirtualHardware, regulator: PneumaticRegulator
) -> None:
    held = await regulator.prepare_jaws()
    setpoint = 12 * 21 / 255
    assert all(abs(p - setpoint) <= 0.05 for p in held.jaws)
    assert [hardware.regulator.action(j) for j in JAWS] == [Action.HOLD] * 3
    await asyncio.sleep(0.3)
    later = (await regulator.read()).jaws
    assert all(abs(p - q) < 0.03 for p, q in zip(later, held.jaws, strict=True))


async def test_stuck_valve_fails_preparation_clearly(
    hardware: VirtualHardware, regulator: PneumaticRegulator
) -> None:
    hardware.inject("regulator.stuck_valve=jaw2")
    with pytest.raises(PreparationFailed, match=r"JAW2 off") as info:
        await regulator.prepare_jaws(timeout_s=0.5)
    assert "JAW1" not in str(info.value).split("off")[0]
    assert [hardware.regulator.action(j) for j in (Port.JAW1, Port.JAW3)] == [Action.OPEN] * 2


async def test_sensor_dropout_is_a_pneumatic_fault(
    hardware: VirtualHardware, regulator: PneumaticRegulator
) -> None:
    hardware.inject("regulator.sensor_dropout=jaw3")
    with pytest.raises(PneumaticFault, match="JAW3 read nan"):
        await regulator.read()
    assert regulator.stats["invalid_readings"] == regulator.retries + 1
    hardware.inject("regulator.clear")
    assert math.isfinite((await regulator.read()).jaws[2])


async def test_garbage_between_frames_is_skipped_without_retry(
    hardware: VirtualHardware, regulator: PneumaticRegulator
) -> None:
    hardware.inject("regulator.garbage=5")
    before = len(hardware.regulator.executed)
    for _ in range(5):
        await regulator.read()
    assert regulator.stats["retries"] == 0
    assert regulator.skipped_bytes > 5 * 3
    assert len(hardware.regulator.executed) - before == 5  # no command lost or repeated


async def test_partial_frames_are_retried(
    hardware: VirtualHardware, regulator: PneumaticRegulator
) -> None:
    hardware.inject("regulator.partial=2")
    before = len(hardware.regulator.executed)
    sent = await regulator.set_pressure(Port.JAW1, 1.0)
    assert regulator.stats["retries"] == 2
    # The reply, not the command, was lost: the idempotent frame ran three times, unchanged.
    frames = [e.command for e in hardware.regulator.executed[before:]]
    assert frames == [sent.command] * 3


async def test_disconnect_is_not_connected(
    hardware: VirtualHardware, regulator: PneumaticRegulator
) -> None:
    hardware.inject("regulator.disconnect")
    await asyncio.sleep(0.1)
    with pytest.raises(NotConnected, match="disconnected"):
        await regulator.read()


async def _frames_from(master: int, count: int) -> bytes:
    """Read what the host wrote until ``count`` command frames (each ends in ``!<``) came."""
    data = b""
    while data.count(b"!<") < count:
        with contextlib.suppress(BlockingIOError):
            data += os.read(master, 64)
        await asyncio.sleep(0.002)
    return data


async def test_a_cancelled_transactions_late_reply_does_not_confirm_the_next_frame() -> None:
    """A send cancelled while it waits (a rig send whose gantry move failed) leaves its
    reply in flight. The next send, the stop's vent, must wait for its own reply: this
    peer answers the cancelled frame only after the vent has been written."""
    master, slave = os.openpty()
    tty.setraw(slave)
    os.set_blocking(master, False)
    regulator = PneumaticRegulator(os.ttyname(slave), reply_timeout_s=2.0, retries=0)
    reply = encode_pressures((0.0, 0.0, 0.0, 0.0))
    try:
        connecting = asyncio.create_task(regulator.connect(banner_s=0.0))
        await _frames_from(master, 1)
        os.write(master, reply)
        await connecting
        waiting = asyncio.create_task(regulator.read())
        await _frames_from(master, 1)
        waiting.cancel()
        with pytest.raises(asyncio.CancelledError):
            await waiting
        venting = asyncio.create_task(regulator.vent([Port.MUSCLE]))
        await _frames_from(master, 1)  # the vent is written
        os.write(master, reply)  # the cancelled read's reply, late
        await asyncio.sleep(0.2)
        assert not venting.done()
        os.write(master, reply)  # the vent's own
        await asyncio.wait_for(venting, 2.0)
    finally:
        await regulator.close()
        os.close(master)
        os.close(slave)
