"""The serial ports present on this machine, and port specs resolved to device paths.

A port spec is a device path (``/dev/ttyACM0``, or a udev symlink such as
``/dev/grasper-gantry``), a pyserial URL (``socket://host:port``), or
``serial:<USB serial number>``: the device whose USB serial number (iSerial, as
``grasper devices list`` prints it) is that, wherever it is now. The drivers resolve the
spec at every open, so a board replugged under another name is found again. Boards
without a USB serial number (CH340 chips) are named by a udev symlink instead.

``list_ports`` wraps pyserial's ``serial.tools.list_ports.comports``; a pseudo-terminal is
listed by nothing (it is not a USB device), which is why the listing takes its source as
an argument.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

from serial.tools import list_ports as pyserial_ports

from devices.errors import ConfigurationError, NotConnected

SERIAL_PREFIX = "serial:"
PortSource = Callable[[], Iterable[Any]]
"""What lists the ports: ``comports`` or anything returning objects with its attributes."""


@dataclass(frozen=True, slots=True)
class PortInfo:
    device: str
    vid: int | None = None
    pid: int | None = None
    serial_number: str | None = None
    description: str = ""
    manufacturer: str | None = None
    hwid: str = ""

    @property
    def usb_id(self) -> str | None:
        """``VID:PID`` in hex, as lsusb and udev print it (``1a86:7523``)."""
        if self.vid is None or self.pid is None:
            return None
        return f"{self.vid:04x}:{self.pid:04x}"

    def as_dict(self) -> dict[str, Any]:
        return {
            "device": self.device,
            "usb_id": self.usb_id,
            "serial_number": self.serial_number,
            "description": self.description,
            "manufacturer": self.manufacturer,
            "hwid": self.hwid,
        }


def _info(port: Any) -> PortInfo:
    description = port.description if port.description not in (None, "n/a") else ""
    return PortInfo(
        device=port.device,
        vid=port.vid,
        pid=port.pid,
        serial_number=port.serial_number or None,
        description=description,
        manufacturer=port.manufacturer,
        hwid=port.hwid if port.hwid not in (None, "n/a") else "",
    )


def list_ports(source: PortSource = pyserial_ports.comports) -> list[PortInfo]:
    """The serial ports present, sorted by device path."""
    return sorted((_info(p) for p in source()), key=lambda p: p.device)


def serial_number_of(spec: str) -> str | None:
    """The USB serial number a ``serial:...`` spec names (None for paths and URLs)."""
    if not spec.startswith(SERIAL_PREFIX):
        return None
    number = spec.removeprefix(SERIAL_PREFIX).strip()
    if not number:
        raise ConfigurationError(f"port spec {spec!r} names no USB serial number")
    return number


def resolve(spec: str, source: PortSource = pyserial_ports.comports) -> str:
    """The device path (or URL) to open for ``spec``; ``NotConnected`` if it is not present."""
    number = serial_number_of(spec)
    if number is None:
        return spec
    ports = list_ports(source)
    matches = [p.device for p in ports if p.serial_number == number]
    if len(matches) > 1:
        raise ConfigurationError(
            f"USB serial number {number!r} is shared by {', '.join(matches)}; name the port by path"
        )
    if not matches:
        present = ", ".join(f"{p.device} ({p.serial_number})" for p in ports if p.serial_number)
        raise NotConnected(
            f"no serial port with USB serial number {number!r} is present"
            f" (serial numbers present: {present or 'none'})"
        )
    return matches[0]


def is_present(spec: str, source: PortSource = pyserial_ports.comports) -> bool:
    """Whether ``spec`` names a device that is there now (a URL is taken as present)."""
    number = serial_number_of(spec)
    if number is not None:
        return any(p.serial_number == number for p in list_ports(source))
    if "://" in spec:
        return True
    return os.path.exists(spec)
