"""A small async byte stream over pyserial-asyncio: the only place the drivers touch I/O.

``url`` is a port spec (``devices.serial.ports``): a device path (``/dev/ttyUSB0``,
``/dev/pts/7``), ``serial:<USB serial number>``, or any pyserial URL that has a file
descriptor, such as ``socket://host:port`` (pyserial-asyncio 0.6 cannot open ``loop://``).
Every failure to open, read or write becomes ``NotConnected`` with the reason (a path that
is not a serial device says what it is), so an unplugged cable ends a trial with a clear
message instead of a stray ``OSError``. The stream keeps the last bytes it received
(``seen``), so that a driver can say what a device that does not speak its protocol sent.
"""

from __future__ import annotations

import asyncio
import contextlib
import errno
import os
import stat

import serial
import serial_asyncio

from devices.errors import NotConnected
from devices.serial.ports import resolve

SEEN_BYTES = 32
"""How many of the last bytes received ``seen`` quotes."""


class SerialStream:
    def __init__(
        self, url: str, reader: asyncio.StreamReader, writer: asyncio.StreamWriter
    ) -> None:
        self.url = url
        self._reader = reader
        self._writer = writer
        self._closed = False
        self.received = 0
        self._recent = bytearray()

    @classmethod
    async def open(cls, url: str, *, baudrate: int = 115200, name: str = "device") -> SerialStream:
        device = resolve(url)
        where = url if device == url else f"{url} ({device})"
        _check_is_serial(device, f"the {name} port {where!r}")
        try:
            reader, writer = await serial_asyncio.open_serial_connection(
                url=device, baudrate=baudrate
            )
        except (serial.SerialException, OSError, ValueError) as exc:
            raise NotConnected(
                f"cannot open the {name} port {where!r}: {_open_failure(exc)}"
            ) from exc
        return cls(device, reader, writer)

    def seen(self) -> str:
        """What was received so far, for error messages: a count and the last bytes, escaped."""
        if not self.received:
            return "nothing was received"
        tail = bytes(self._recent)
        quoted = repr(tail)[1:]  # b'...' -> '...'
        more = "the last " if self.received > len(tail) else ""
        return f"{self.received} bytes were received, {more}{len(tail)}: {quoted}"

    @property
    def closed(self) -> bool:
        return self._closed

    async def read(self) -> bytes:
        """Return the next bytes available (at least one); NotConnected on EOF or error."""
        if self._closed:
            raise NotConnected(f"{self.url} is closed")
        try:
            data = await self._reader.read(4096)
        except (serial.SerialException, OSError) as exc:
            raise NotConnected(f"{self.url} disconnected: {exc}") from exc
        if not data:
            raise NotConnected(f"{self.url} disconnected (end of stream)")
        self.received += len(data)
        self._recent += data
        del self._recent[:-SEEN_BYTES]
        return data

    def write(self, data: bytes) -> None:
        if self._closed or self._writer.is_closing():
            raise NotConnected(f"{self.url} is closed")
        try:
            self._writer.write(data)
        except (serial.SerialException, OSError) as exc:
            raise NotConnected(f"{self.url} disconnected: {exc}") from exc

    async def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        self._writer.close()
        with contextlib.suppress(serial.SerialException, OSError):
            await self._writer.wait_closed()


def _check_is_serial(device: str, what: str) -> None:
    """Refuse, before opening, a path that exists but is no device at all."""
    if "://" in device:
        return
    try:
        mode = os.stat(device).st_mode
    except OSError:
        return  # missing or unreadable: the open says why
    if stat.S_ISCHR(mode):
        return
    if stat.S_ISDIR(mode):
        kind = "a directory"
    elif stat.S_ISREG(mode):
        kind = "a regular file"
    else:
        kind = "not a character device"
    raise NotConnected(f"{what} is not a serial device: it is {kind}")


def _open_failure(exc: BaseException) -> str:
    """Why an open failed; a device that is no terminal (``/dev/null``) is said so."""
    cause: BaseException | None = exc
    while cause is not None:  # pyserial wraps termios.error(ENOTTY, ...) in SerialException
        code = getattr(cause, "errno", None) or (cause.args[0] if cause.args else None)
        if code == errno.ENOTTY:
            return f"it is not a serial device (a character device but no terminal: {exc})"
        cause = cause.__cause__ or cause.__context__
    return str(exc)


async def shut_down(reader: asyncio.Task[None] | None, stream: SerialStream | None) -> None:
    """Cancel a driver's reader task, then close its stream; either may already be gone."""
    if reader is not None:
        reader.cancel()
        with contextlib.suppress(asyncio.CancelledError):
            await reader
    if stream is not None:
        await stream.close()
