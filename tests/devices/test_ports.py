"""Port discovery: the listing's formatting and port specs resolved by USB serial number
(on a fake ``comports`` result: a pseudo-terminal is listed by nothing), and
``grasper devices list --probe`` against the virtual firmwares on real pseudo-terminals."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
from serial.tools.list_ports_common import ListPortInfo

from devices.errors import ConfigurationError, NotConnected
from devices.regulator.protocol import Action
from devices.serial.ports import is_present, list_ports, resolve
from devices.serial.stream import SerialStream
from devices.virtual_hardware import VirtualHardware
from tests.devices.conftest import FAST_MARLIN, FAST_REGULATOR
from tests.devices.ptys import RawPty

GRASPER = [sys.executable, "-c", "from cli.main import app; app()"]


def usb_port(device: str, vid: int, pid: int, serial: str | None, name: str) -> ListPortInfo:
    port = ListPortInfo(device, skip_link_detection=True)
    port.vid, port.pid, port.serial_number = vid, pid, serial
    port.description, port.manufacturer = name, name.split()[0]
    port.hwid = f"USB VID:PID={vid:04X}:{pid:04X} SER={serial or ''}"
    return port


def fake_ports() -> list[ListPortInfo]:
    return [
        usb_port("/dev/ttyUSB0", 0x1A86, 0x7523, None, "USB Serial"),
        usb_port("/dev/ttyACM1", 0x16C0, 0x0483, "12345670", "Teensyduino USB Serial"),
        usb_port("/dev/ttyACM0", 0x2341, 0x0042, "ABC123", "Arduino Mega 2560"),
    ]


def test_the_listing_reports_usb_ids_serial_numbers_and_descriptions() -> None:
    ports = list_ports(fake_ports)
    assert [p.device for p in ports] == ["/dev/ttyACM0", "/dev/ttyACM1", "/dev/ttyUSB0"]
    assert ports[1].as_dict() == {
        "device": "/dev/ttyACM1",
        "usb_id": "16c0:0483",
        "serial_number": "12345670",
        "description": "Teensyduino USB Serial",
        "manufacturer": "Teensyduino",
        "hwid": "USB VID:PID=16C0:0483 SER=12345670",
    }
    assert ports[2].serial_number is None and ports[2].usb_id == "1a86:7523"


def test_a_port_is_resolved_by_its_usb_serial_number() -> None:
    assert resolve("serial:ABC123", fake_ports) == "/dev/ttyACM0"
    assert resolve("/dev/ttyUSB0", fake_ports) == "/dev/ttyUSB0"  # paths pass as they are
    assert resolve("socket://127.0.0.1:5000", fake_ports) == "socket://127.0.0.1:5000"
    with pytest.raises(NotConnected, match=r"'NOPE'.*ttyACM0 \(ABC123\), /dev/ttyACM1"):
        resolve("serial:NOPE", fake_ports)
    with pytest.raises(ConfigurationError, match="names no USB serial number"):
        resolve("serial: ", fake_ports)
    twins = [*fake_ports(), usb_port("/dev/ttyACM2", 0x2341, 0x0042, "ABC123", "Arduino")]
    with pytest.raises(ConfigurationError, match="shared by /dev/ttyACM0, /dev/ttyACM2"):
        resolve("serial:ABC123", lambda: twins)


def test_presence_follows_the_serial_number_or_the_path(tmp_path: Path) -> None:
    assert is_present("serial:12345670", fake_ports)
    assert not is_present("serial:99", fake_ports)
    link = tmp_path / "grasper-gantry"
    link.symlink_to(tmp_path / "nothing-yet")
    assert not is_present(str(link))  # a dangling udev-style symlink: unplugged
    (tmp_path / "nothing-yet").touch()
    assert is_present(str(link))


async def test_opening_an_absent_serial_number_names_it() -> None:
    with pytest.raises(NotConnected, match="no serial port with USB serial number 'not-here-0'"):
        await SerialStream.open("serial:not-here-0", name="gantry")


@pytest.fixture
def hardware() -> Iterator[VirtualHardware]:
    with VirtualHardware(gantry=FAST_MARLIN, regulator=FAST_REGULATOR) as hw:
        yield hw


def devices_list(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [*GRASPER, "devices", "list", *args], capture_output=True, text=True, timeout=60
    )


def test_probe_marks_marlin_and_the_regulator_and_sends_no_motion_or_pressure(
    hardware: VirtualHardware, tmp_path: Path
) -> None:
    not_a_tty = tmp_path / "notes.txt"
    not_a_tty.write_text("hello")
    with RawPty() as silent, RawPty(chatter=bytes(range(0x80, 0xC0))) as junk:
        ports = [hardware.ports.gantry, hardware.ports.regulator, silent.path, junk.path]
        args = [a for p in [*ports, str(not_a_tty), "serial:absent-9"] for a in ("--port", p)]
        out = devices_list("--json", "--probe", "--timeout", "1.5", *args)
    assert out.returncode == 0, out.stderr
    rows = {r["spec"]: r for r in json.loads(out.stdout)["ports"]}
    answers = {spec: r.get("probe", {}).get("answer") for spec, r in rows.items()}
    assert answers == {
        hardware.ports.gantry: "marlin",
        hardware.ports.regulator: "regulator",
        silent.path: "silent",
        junk.path: "unknown",
        str(not_a_tty): "unavailable",
        "serial:absent-9": None,
    }
    assert "Marlin 2.0.9.3 (virtual)" in rows[hardware.ports.gantry]["probe"]["detail"]
    assert "EMERGENCY_PARSER" in rows[hardware.ports.gantry]["probe"]["detail"]
    assert "bytes were received" in rows[junk.path]["probe"]["detail"]
    assert "regular file" in rows[str(not_a_tty)]["probe"]["detail"]
    assert "absent-9" in rows["serial:absent-9"]["error"]
    gantry_saw = [c.command for c in hardware.gantry.executed]
    assert set(gantry_saw) <= {"M115", ">!ww!<"} and "M115" in gantry_saw
    assert hardware.regulator.executed
    assert all(a == Action.IGNORE for f in hardware.regulator.executed for a in f.command.actions)


def test_the_table_names_the_answering_board(hardware: VirtualHardware) -> None:
    out = devices_list("--probe", "--timeout", "1.5", "--port", hardware.ports.gantry)
    assert out.returncode == 0, out.stderr
    header, row = out.stdout.splitlines()
    assert header.split() == [
        "DEVICE",
        "USB",
        "ID",
        "SERIAL",
        "DESCRIPTION",
        "MANUFACTURER",
        "ANSWERS",
    ]
    assert row.startswith(hardware.ports.gantry) and "marlin: Marlin 2.0.9.3" in row


def test_listing_without_ports_given_lists_what_pyserial_finds() -> None:
    out = devices_list("--json")
    assert out.returncode == 0, out.stderr
    found = json.loads(out.stdout)["ports"]
    assert [p["device"] for p in found] == [p.device for p in list_ports()]
    assert all(os.path.exists(p["device"]) for p in found)


def test_the_bring_up_cli_takes_a_port_by_serial_number() -> None:
    out = subprocess.run(
        [*GRASPER, "gantry", "--port", "serial:absent-7", "position"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert out.returncode == 4, out.stderr  # not connected: no such device now
    error = json.loads(out.stderr)
    assert error["error"] == "NotConnected" and "serial number 'absent-7'" in error["message"]
