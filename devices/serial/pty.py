"""What every virtual firmware shares: a pseudo-terminal endpoint and run-time fault switches.

A virtual firmware owns the master side of a pty; the host opens the slave path like any
serial port. The master sees ``POLLHUP`` while no process holds the slave open (the host
closed the port). The master runs in packet mode (TIOCPKT), so the input flush that
pyserial performs on every open reaches it as a control packet: that is the virtual
board's DTR pulse (a real Marlin board resets when the port opens), noticed even when the
host closes and reopens the port within a millisecond. ``unplug`` closes the master: the
host's reads then fail, as when a USB cable is pulled.
"""

from __future__ import annotations

import fcntl
import os
import select
import struct
import termios
import threading
import tty

from devices.errors import ConfigurationError


class PtyEndpoint:
    def __init__(self) -> None:
        master, slave = os.openpty()
        tty.setraw(slave)
        self.path = os.ttyname(slave)
        os.close(slave)
        os.set_blocking(master, False)
        fcntl.ioctl(master, termios.TIOCPKT, struct.pack("i", 1))
        self.fd: int | None = master
        self.host_open = False
        self.dropped_bytes = 0
        self._opened = False

    @property
    def plugged(self) -> bool:
        return self.fd is not None

    def poll_host(self) -> bool | None:
        """Refresh ``host_open``; return the new state when it changed, else None."""
        if self.fd is None:
            return None
        poller = select.poll()
        poller.register(self.fd, select.POLLIN | select.POLLHUP)
        events = dict(poller.poll(0)).get(self.fd, 0)
        is_open = not events & select.POLLHUP
        if is_open == self.host_open:
            return None
        self.host_open = is_open
        return is_open

    def take_open(self) -> bool:
        """True once after each time the host opened the port (its input flush was seen)."""
        opened, self._opened = self._opened, False
        return opened

    def read(self) -> bytes:
        """Data the host wrote; control packets (the flush on open) only set ``take_open``."""
        data = bytearray()
        while self.fd is not None and self.host_open:
            try:
                packet = os.read(self.fd, 4097)
            except (BlockingIOError, OSError):
                break
            if not packet:
                break
            if packet[0] == termios.TIOCPKT_DATA:
                data += packet[1:]
            elif packet[0] & termios.TIOCPKT_FLUSHREAD:
                self._opened = True
                data.clear()  # anything before the open belongs to the previous session
        return bytes(data)

    def write(self, data: bytes) -> None:
        """Write what the pty accepts; a host that does not read loses the rest (like a UART)."""
        if self.fd is None or not self.host_open or not data:
            return
        try:
            written = os.write(self.fd, data)
        except (BlockingIOError, OSError):
            written = 0
        self.dropped_bytes += len(data) - written

    def unplug(self) -> None:
        fd, self.fd = self.fd, None
        self.host_open = False
        if fd is not None:
            os.close(fd)


class FaultSwitches:
    """Thread-safe fault switches: counted one-shot faults and persistent per-port faults.

    ``inject(name, value)`` arms a fault; counted faults fire ``value`` times (``take``),
    persistent ones hold a value (``get``) until ``clear``.
    """

    def __init__(self, counted: tuple[str, ...], persistent: tuple[str, ...]) -> None:
        self.counted = counted
        self.persistent = persistent
        self._lock = threading.Lock()
        self._counts: dict[str, int] = {}
        self._values: dict[str, object] = {}
        self.fired: dict[str, int] = {}

    @property
    def names(self) -> tuple[str, ...]:
        return self.counted + self.persistent

    def inject(self, name: str, value: object = 1) -> None:
        with self._lock:
            if name in self.counted:
                count = int(value)  # type: ignore[call-overload]
                if count < 0:
                    raise ConfigurationError(f"fault {name!r} needs a count >= 0, got {value!r}")
                self._counts[name] = self._counts.get(name, 0) + count
            elif name in self.persistent:
                self._values[name] = value
            else:
                raise ConfigurationError(f"unknown fault {name!r}; known: {', '.join(self.names)}")

    def take(self, name: str) -> bool:
        with self._lock:
            if self._counts.get(name, 0) <= 0:
                return False
            self._counts[name] -= 1
            self.fired[name] = self.fired.get(name, 0) + 1
            return True

    def get(self, name: str) -> object | None:
        with self._lock:
            return self._values.get(name)

    def clear(self, name: str | None = None) -> None:
        with self._lock:
            if name is None:
                self._counts.clear()
                self._values.clear()
            else:
                self._counts.pop(name, None)
                self._values.pop(name, None)

    def pending(self) -> dict[str, object]:
        with self._lock:
            return {**{k: v for k, v in self._counts.items() if v}, **self._values}
