"""Marlin-compatible dialects on a pty: where M114's position goes, Count forms, resend
request forms, text after ``ok``, idle ``wait`` lines, CRLF endings, each under faults,
with the firmware's log checked for nothing lost or executed twice; firmware names from
M115, and an unknown one (or none) talked to as plain Marlin 2.x."""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import replace

import pytest

from devices.marlin.driver import MarlinGantry
from devices.marlin.host import MarlinHost
from devices.marlin.lines import Chatter, Ok, classify, identify_firmware, parse_position
from devices.marlin.virtual_settings import DIALECTS
from devices.virtual_hardware import VirtualHardware
from tests.devices.conftest import FAST_MARLIN, FAST_TIMEOUTS, executed


@pytest.mark.parametrize("name", sorted(DIALECTS))
async def test_each_dialect_moves_exactly_once_under_faults(name: str) -> None:
    board = replace(FAST_MARLIN, dialect=DIALECTS[name], advanced_ok=name == "terse")
    with VirtualHardware(gantry=board) as hw:
        driver = MarlinGantry(hw.ports.gantry, timeouts=FAST_TIMEOUTS)
        await driver.connect()
        assert driver.capabilities.emergency_parser
        await driver.home()
        hw.inject("gantry.drop_ok=1")
        hw.inject("gantry.resend=2")
        for x in (10.0, 20.0, 30.0):
            await driver.move(x, 5.0, 0.5)
        assert await driver.settled_position() == (30.0, 5.0, 0.5)
        moves = [c.split(" F")[0] for c in executed(hw, "G1")]
        assert moves == [f"G1 X{x:.3f} Y5.000 Z0.500" for x in (10.0, 20.0, 30.0)]
        assert hw.gantry.faults.fired == {"drop_ok": 1, "resend": 2}
        await driver.close()


def test_position_on_the_ok_line_completes_m114() -> None:
    host = MarlinHost()
    host.start("M114", now=0.0, timeout_s=1.0)
    reply = host.feed("ok X:1.50 Y:2.00 Z:3.25 E:0.00 Count: A:120 B:160 C:2600", 0.1).reply
    assert reply is not None and parse_position(reply.lines) == (1.5, 2.0, 3.25)


@pytest.mark.parametrize(
    ("line", "position"),
    [
        ("X:1.00 Y:2.00 Z:3.00 E:0.00 Count X: 80 Y:160 Z:2400", (1.0, 2.0, 3.0)),
        ("X:1.00 Y:2.00 Z:3.00 E:0.00 Count X:80 Y:160 Z:2400", (1.0, 2.0, 3.0)),
        ("X:1.00 Y:2.00 Z:3.00 E:0.00 Count: A:80 B:160 C:2400", (1.0, 2.0, 3.0)),
        ("X: 1.00 Y: 2.00 Z: 3.00 E: 0.00 Count X: 1 Y: 2 Z: 3", (1.0, 2.0, 3.0)),
    ],
)
def test_count_forms_all_parse(line: str, position: tuple[float, float, float]) -> None:
    assert parse_position([line]) == position


def test_ok_with_text_and_wait_lines_classify() -> None:
    assert classify("ok T:25.00 /0.00 B:24.90 /0.00") == Ok()
    assert classify("ok T:25.00 /0.00").text == "T:25.00 /0.00"  # type: ignore[union-attr]
    assert classify("wait") == Chatter("wait")


@pytest.mark.parametrize(
    ("name", "dialect", "known"),
    [
        ("Marlin 2.0.9.3 (virtual)", "Marlin 2.x", True),
        ("Marlin bugfix-2.1.x", "Marlin 2.x", True),
        ("Marlin 1.1.9", "Marlin 1.x", True),
        ("Repetier_1.0.3", "Marlin 2.x", False),
        ("", "Marlin 2.x", False),
    ],
)
def test_firmware_names_map_to_dialects(name: str, dialect: str, known: bool) -> None:
    identity = identify_firmware(name)
    assert (identity.dialect, identity.known) == (dialect, known)


@pytest.mark.parametrize("firmware", ["Repetier_1.0.3", ""])
async def test_an_unknown_firmware_is_driven_as_plain_marlin_2(firmware: str) -> None:
    board = replace(FAST_MARLIN, firmware_name=firmware)
    with VirtualHardware(gantry=board) as hw:
        driver = MarlinGantry(hw.ports.gantry, timeouts=FAST_TIMEOUTS)
        await driver.connect()
        seen = identify_firmware(driver.capabilities.firmware).describe()
        expected = f"FIRMWARE_NAME {firmware!r}" if firmware else "no FIRMWARE_NAME"
        assert seen.startswith(f"unknown firmware ({expected}") and "Marlin 2.x" in seen
        # No M115 answer means no capabilities: the emergency parser is not assumed.
        assert driver.capabilities.emergency_parser is bool(firmware)
        await driver.home()
        hw.inject("gantry.drop_ok=1")
        await driver.move(40.0, 5.0, 0.5)
        assert await driver.settled_position() == (40.0, 5.0, 0.5)
        await driver.quick_stop()  # without the emergency parser: a queued, confirmed M410
        assert [c.split(" F")[0] for c in executed(hw, "G1")] == ["G1 X40.000 Y5.000 Z0.500"]
        if not firmware:
            assert executed(hw, "M410") == ["M410"]
        await driver.close()


@pytest.mark.parametrize("firmware", ["Marlin 2.0.9.3 (virtual)", "Repetier_1.0.3"])
def test_gantry_info_prints_the_dialect(firmware: str) -> None:
    with VirtualHardware(gantry=replace(FAST_MARLIN, firmware_name=firmware)) as hw:
        cli = [sys.executable, "-c", "from cli.main import app; app()"]
        out = subprocess.run(
            [*cli, "gantry", "--port", hw.ports.gantry, "info"],
            capture_output=True,
            text=True,
            timeout=60,
        )
    assert out.returncode == 0, out.stderr
    info = json.loads(out.stdout)
    assert (info["firmware"], info["dialect"]) == (firmware, "Marlin 2.x")
    assert info["known"] is firmware.startswith("Marlin")
    assert "EMERGENCY_PARSER" in info["capabilities"]
