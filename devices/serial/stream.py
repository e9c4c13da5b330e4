"""A small async byte stream over pyserial-asyncio: the only place the drivers touch I/O.

``url`` is a device path (``/dev/ttyUSB0``, ``/dev/pts/7``) or any pyserial URL that has a
file descriptor, such as ``socket://host:port`` (pyserial-asyncio 0.6 cannot open
``loop://``). Every failure to read or write becomes ``NotConnected`` with the reason, so
an unplugged cable ends a trial with a clear message instead of a stray ``OSError``.
"""

from __future__ import annotations

import asyncio
import contextlib

import serial
import serial_asyncio

from devices.errors import NotConnected


class SerialStream:
    def __init__(
        self, url: str, reader: asyncio.StreamReader, writer: asyncio.StreamWriter
    ) -> None:
        self.url = url
        self._reader = reader
        self._writer = writer
        self._closed = False

    @classmethod
    async def open(cls, url: str, *, baudrate: int = 115200, name: str = "device") -> SerialStream:
        try:
            reader, writer = await serial_asyncio.open_serial_connection(url=url, baudrate=baudrate)
        except (serial.SerialException, OSError, ValueError) as exc:
            raise NotConnected(f"cannot open the {name} port {url!r}: {exc}") from exc
        return cls(url, reader, writer)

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


async def shut_down(reader: asyncio.Task[None] | None, stream: SerialStream | None) -> None:
    """Cancel a driver's reader task, then close its stream; either may already be gone."""
    if reader is not None:
        reader.cancel()
        with contextlib.suppress(asyncio.CancelledError):
            await reader
    if stream is not None:
        await stream.close()
