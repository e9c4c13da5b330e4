"""The server's end of one rig process: start it, send it commands, hear what it sends.

``start`` spawns the process (``multiprocessing``'s spawn context: the server has
threads, so it never forks) and waits, bounded, for its first status. A reader thread
then hands every message to the session (``on_message``) and resolves requests from
their replies. The process is taken for dead when its pipe closes (it exited or was
killed) or when it sends nothing, not even its heartbeat, for ``HEARTBEAT_TIMEOUT_S``
(it is hung: it is killed); ``on_exit`` then gets the reason, naming the process.
"""

from __future__ import annotations

import concurrent.futures
import itertools
import logging
import multiprocessing
import signal
import threading
from collections.abc import Callable
from multiprocessing.connection import Connection
from typing import Any

from server import rig_protocol as p
from server.errors import RigUnavailable
from server.rig_process import rig_process_main

log = logging.getLogger(__name__)
_SPAWN = multiprocessing.get_context("spawn")
JOIN_S = 2.0


def _exit_text(code: int | None) -> str:
    if code is None:
        return "stopped answering"
    if code < 0:
        try:
            return f"was killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"was killed by signal {-code}"
    return f"exited with code {code}"


class RigLink:
    def __init__(
        self,
        spec: p.RigSpec,
        on_message: Callable[[tuple[Any, ...]], None],
        on_exit: Callable[[str], None],
    ) -> None:
        self.spec = spec
        self._on_message = on_message
        self._on_exit = on_exit
        self._send_lock = threading.Lock()
        self._replies: dict[int, concurrent.futures.Future[Any]] = {}
        self._ids = itertools.count(1)
        self._closing = False
        self._process: Any = None
        self._conn: Connection | None = None
        self.alive = False

    @property
    def pid(self) -> int | None:
        return None if self._process is None else int(self._process.pid)

    def start(self) -> p.RigSnapshot:
        """Spawn the process and return its first status; ``RigUnavailable`` names why not."""
        ours, theirs = _SPAWN.Pipe()
        self._process = _SPAWN.Process(
            target=rig_process_main,
            args=(theirs, self.spec),
            name=f"rig-{self.spec.kind}",
            daemon=True,
        )
        self._process.start()
        theirs.close()
        self._conn = ours
        name = f"the {self.spec.kind} rig process (pid {self.pid})"
        try:
            ready = ours.poll(p.START_WAIT_S)
            first = ours.recv() if ready else None
        except (EOFError, OSError):
            first = None
        if first is None or first[0] != p.STATUS:
            self._process.kill()
            self._process.join(JOIN_S)
            raise RigUnavailable(f"{name} did not start: it {_exit_text(self._process.exitcode)}")
        self.alive = True
        threading.Thread(target=self._read, name=f"rig-{self.spec.kind}-link", daemon=True).start()
        snapshot: p.RigSnapshot = first[1]
        return snapshot

    def send(self, *message: Any) -> None:
        """Send a command; ``RigUnavailable`` when the process is not running."""
        if not self.alive or self._conn is None:
            raise RigUnavailable(f"the {self.spec.kind} rig process is not running")
        try:
            with self._send_lock:
                self._conn.send(message)
        except (OSError, ValueError) as exc:
            raise RigUnavailable(f"the {self.spec.kind} rig process is gone: {exc}") from None

    def request(self, tag: str, *args: Any) -> concurrent.futures.Future[Any]:
        """Send a command that the process answers; the future gets the answer or error."""
        request_id = next(self._ids)
        future: concurrent.futures.Future[Any] = concurrent.futures.Future()
        self._replies[request_id] = future
        try:
            self.send(tag, request_id, *args)
        except RigUnavailable as exc:
            self._replies.pop(request_id, None)
            future.set_exception(exc)
        return future

    def _read(self) -> None:
        assert self._conn is not None
        reason = None
        while reason is None:
            try:
                if not self._conn.poll(p.HEARTBEAT_TIMEOUT_S):
                    self._process.kill()
                    self._process.join(JOIN_S)
                    reason = f"stopped answering for {p.HEARTBEAT_TIMEOUT_S:g} s and was killed"
                    break
                message = self._conn.recv()
            except (EOFError, OSError):
                self._process.join(JOIN_S)
                reason = _exit_text(self._process.exitcode)
                break
            if message[0] == p.REPLY:
                self._reply(*message[1:])
                continue
            try:
                self._on_message(message)
            except Exception:  # a bad message must not end the link
                log.exception("rig %s: handling %r failed", self.spec.kind, message[0])
        self.alive = False
        why = f"the {self.spec.kind} rig process (pid {self.pid}) {reason}"
        for future in self._replies.values():
            future.set_exception(RigUnavailable(why))
        self._replies.clear()
        if not self._closing:
            log.error("%s", why)
            self._on_exit(why)

    def _reply(self, request_id: int, value: Any, error: p.PackedError | None) -> None:
        future = self._replies.pop(request_id, None)
        if future is None:
            return
        if error is not None:
            future.set_exception(p.unpack_error(error))
        else:
            future.set_result(value)

    def close(self, reason: str) -> None:
        """Ask the process to make its rig safe and exit (bounded); kill it if it does not."""
        self._closing = True
        if self._process is None:
            return
        if self.alive:
            done = self.request(p.CLOSE, reason)
            try:
                done.result(2 * p.SHUTDOWN_WAIT_S + p.MAKE_SAFE_WAIT_S)
            except (concurrent.futures.TimeoutError, RigUnavailable) as exc:
                log.error("rig %s did not close cleanly: %s", self.spec.kind, exc or "timeout")
        self._process.join(JOIN_S)
        if self._process.is_alive():
            self._process.kill()
            self._process.join(JOIN_S)
        if self._conn is not None:
            self._conn.close()
