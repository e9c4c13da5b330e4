"""Bad input on the serial ports: a path that is no serial device, a board that never
answers, a reply stream of garbage, a regulator port where something else answers. Each
is a clear error naming the port and what was seen, and the rig is left safe."""

from __future__ import annotations

import ast
import asyncio
import random
import time
from pathlib import Path

import pytest

from devices.errors import DeviceTimeout, NotConnected, ProtocolError
from devices.hardware_rig import HardwareRig, HardwareRigSettings
from devices.marlin.driver import MarlinGantry
from devices.regulator.driver import PneumaticRegulator
from devices.virtual_hardware import VirtualHardware
from tests.devices.conftest import FAST_MARLIN, FAST_REGULATOR, FAST_TIMEOUTS, executed
from tests.devices.ptys import RawPty

_rng = random.Random(3)
NOISE = bytes(_rng.randrange(0x80, 0x100) for _ in range(48))


async def test_a_regular_file_is_not_a_serial_device(tmp_path: Path) -> None:
    log = tmp_path / "marlin.log"
    log.write_text("ok\n")
    with pytest.raises(
        NotConnected, match=rf"gantry port '{log}' is not a serial device: it is a regular file"
    ):
        await MarlinGantry(str(log), timeouts=FAST_TIMEOUTS).connect()
    with pytest.raises(NotConnected, match=r"regulator port .* is not a serial device"):
        await PneumaticRegulator(str(tmp_path)).connect()  # a directory
    assert log.read_text() == "ok\n"  # nothing was written to it


async def test_dev_null_is_a_character_device_but_no_terminal() -> None:
    with pytest.raises(NotConnected, match=r"'/dev/null'.*not a serial device \(a character"):
        await MarlinGantry("/dev/null", timeouts=FAST_TIMEOUTS).connect()


async def test_a_board_that_never_answers_times_out_naming_the_port() -> None:
    with RawPty() as dead:
        driver = MarlinGantry(dead.path, timeouts=FAST_TIMEOUTS)
        t0 = time.monotonic()
        with pytest.raises(DeviceTimeout, match=rf"{dead.path}.*'M110 N0'.*nothing was received"):
            await driver.connect()
        assert time.monotonic() - t0 < 5.0
        assert not driver.connected
        assert dead.received.startswith(b"N0 M110 N0*")  # it was asked, and asked again


async def test_a_reply_stream_of_garbage_is_given_up_on_quoting_it() -> None:
    with RawPty(chatter=NOISE) as noisy:
        driver = MarlinGantry(noisy.path, timeouts=FAST_TIMEOUTS)
        t0 = time.monotonic()
        with pytest.raises(DeviceTimeout) as failure:
            await driver.connect()
        took = time.monotonic() - t0
    message = str(failure.value)
    assert noisy.path in message and "bytes were received, the last 32" in message
    quoted = message.rpartition("the last 32: ")[2]
    assert ast.literal_eval("b" + quoted) in NOISE * 3  # the bytes themselves, escaped
    assert took < FAST_TIMEOUTS.banner_s + FAST_TIMEOUTS.ack_s + FAST_TIMEOUTS.busy_cap_s + 1.0
    assert not driver.connected


async def test_a_regulator_port_answering_another_protocol_fails_and_the_rig_is_safe() -> None:
    """A Marlin board wired where the regulator should be: its text is quoted, and the
    gantry that had already connected is quick-stopped."""
    with (
        VirtualHardware(gantry=FAST_MARLIN, regulator=FAST_REGULATOR) as hw,
        VirtualHardware(gantry=FAST_MARLIN, regulator=FAST_REGULATOR) as other,
    ):
        impostor = other.ports.gantry
        rig = HardwareRig.from_ports(
            hw.ports.gantry,
            impostor,
            kind="virtual",
            settings=HardwareRigSettings(jaw_timeout_s=2.0),
            gantry_timeouts=FAST_TIMEOUTS,
            regulator_timeout_s=0.15,
        )
        try:
            with pytest.raises(ProtocolError) as failure:
                await rig.connect()
            await asyncio.sleep(0.05)
        finally:
            await rig.close()
        gantry_log = executed(hw)
    message = str(failure.value)
    assert f"the regulator on {impostor} answers, but not with the regulator's frames" in message
    assert "bytes were received" in message and "is this the regulator's port?" in message
    assert not rig.connected and rig.failure is failure.value
    assert gantry_log[-1] == "M410" and not any(c.startswith("G1") for c in gantry_log)


async def test_a_regulator_that_never_answers_times_out_naming_the_port() -> None:
    with RawPty() as dead:
        driver = PneumaticRegulator(dead.path, reply_timeout_s=0.1)
        unanswered = rf"{dead.path} sent no frame.*nothing was received"
        with pytest.raises(DeviceTimeout, match=unanswered):
            await driver.connect(banner_s=0.05)
        assert not driver.connected
