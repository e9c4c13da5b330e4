"""Bare pseudo-terminals for bad-input tests: a device that never answers, or one that
answers only noise (neither is a virtual firmware: nothing here speaks a protocol)."""

from __future__ import annotations

import contextlib
import os
import threading
import tty
from types import TracebackType


class RawPty:
    """A pty whose far end reads and discards what the host writes and, with ``chatter``,
    sends those bytes every ``every_s`` (a reply stream of garbage)."""

    def __init__(self, chatter: bytes = b"", every_s: float = 0.02) -> None:
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)  # the slave stays open: writes never fail for want of a host
        os.set_blocking(self._master, False)
        self.path = os.ttyname(self._slave)
        self.chatter = chatter
        self.every_s = every_s
        self.received = bytearray()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def __enter__(self) -> RawPty:
        self._thread.start()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self._stop.set()
        self._thread.join(timeout=2)
        os.close(self._master)
        os.close(self._slave)

    def _run(self) -> None:
        while not self._stop.wait(self.every_s):
            with contextlib.suppress(OSError):  # nothing to read
                self.received += os.read(self._master, 4096)
            if self.chatter:
                with contextlib.suppress(OSError):  # the host reads slower than we write
                    os.write(self._master, self.chatter)
