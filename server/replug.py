"""The replug watcher: a hardware rig whose serial device vanished is reconnected, with
backoff, once the device is back, without restarting the server.

Every ``poll_s`` it checks that both configured ports are present: a path (or udev
symlink) that exists, or a ``serial:<number>`` that some USB device has now (so a board
replugged under another name is found). When one vanishes: a running trial fails on its
own with the driver's error and the rig makes itself safe; an idle rig is e-stopped (what
is still there is made safe: muscle vented, jaws held; the e-stop event says what could not
be reached). It records an ``unplugged`` event and sets the session's ``last_error``
(``GET /rig`` shows both, with ``connected: false``: the drivers noticed the lost port).
Once every port is back it calls ``Supervisor.reconnect`` (a job of the rig's session,
never overlapping a trial) after 1 s, then 2, 4, ... up to 30 s between attempts, and
records ``reconnected`` (or each failed attempt as ``reconnect_failed``).
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
from typing import TYPE_CHECKING

from devices.serial.ports import is_present
from server.errors import ServerError

if TYPE_CHECKING:
    from server.supervisor import Supervisor

log = logging.getLogger(__name__)


class ReplugWatcher:
    def __init__(
        self,
        sup: Supervisor,
        kind: str,
        ports: dict[str, str],
        *,
        poll_s: float = 0.5,
        first_delay_s: float = 1.0,
        max_delay_s: float = 30.0,
    ) -> None:
        self.sup = sup
        self.kind = kind
        self.ports = ports
        self.poll_s = poll_s
        self.first_delay_s = first_delay_s
        self.max_delay_s = max_delay_s
        self.lost: str | None = None
        """Which ports vanished, until the rig is reconnected."""
        self.attempts = 0
        self._delay = first_delay_s
        self._next_try: float | None = None
        self._task: asyncio.Task[None] | None = None

    @classmethod
    def start(cls, sup: Supervisor) -> ReplugWatcher | None:
        """Watch the hardware rig's ports, if this server drives one."""
        s = sup.settings
        if "hardware" not in sup.sessions or not (s.gantry_port and s.regulator_port):
            return None
        watcher = cls(sup, "hardware", {"gantry": s.gantry_port, "regulator": s.regulator_port})
        watcher._task = asyncio.get_running_loop().create_task(watcher._run(), name="replug")
        return watcher

    async def stop(self) -> None:
        task, self._task = self._task, None
        if task is not None:
            task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await task

    async def _run(self) -> None:
        while True:
            await asyncio.sleep(self.poll_s)
            try:
                await self.check()
            except Exception:  # the watcher must outlive any one failure
                log.exception("replug watcher of rig %s", self.kind)

    async def check(self) -> None:
        """One look at the ports: note a loss, or try to reconnect when it is time."""
        present = await asyncio.to_thread(
            lambda: {name: is_present(spec) for name, spec in self.ports.items()}
        )
        missing = [f"the {name} port {self.ports[name]}" for name, ok in present.items() if not ok]
        session = self.sup.session(self.kind)
        loop = asyncio.get_running_loop()
        if missing:
            self._next_try = None
            if self.lost is None:
                self.lost = " and ".join(missing)
                if session.state() == (None, []):  # idle: nothing else would make it safe
                    try:
                        await self.sup.estop(self.kind)
                    except Exception:  # recorded as the e-stop's failure; the loss still is
                        log.exception("e-stop of rig %s after an unplug", self.kind)
                detail = f"{self.lost} vanished (unplugged?); the rig is disconnected"
                session.last_error = detail
                self.sup.store.record_event(self.kind, "unplugged", None, detail)
                log.warning("rig %s: %s", self.kind, detail)
            return
        if self.lost is None:
            return
        if self._next_try is None:
            self._next_try = loop.time() + self._delay
        if loop.time() < self._next_try:
            return
        await self._reconnect(loop)

    async def _reconnect(self, loop: asyncio.AbstractEventLoop) -> None:
        self.attempts += 1
        try:
            await self.sup.reconnect(self.kind)
        except ServerError as exc:
            self._delay = min(self._delay * 2, self.max_delay_s)
            self._next_try = loop.time() + self._delay
            detail = f"attempt {self.attempts}: {exc}; next in {self._delay:.0f} s"
            self.sup.store.record_event(self.kind, "reconnect_failed", None, detail)
            return
        detail = f"{self.lost} back; reconnected (attempt {self.attempts})"
        self.sup.store.record_event(self.kind, "reconnected", None, detail)
        log.info("rig %s: %s", self.kind, detail)
        self.lost, self.attempts, self._next_try = None, 0, None
        self._delay = self.first_delay_s
