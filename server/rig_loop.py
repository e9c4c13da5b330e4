"""A rig's event loop on a thread of its own, in the rig's process.

Rigs are async objects bound to the loop they were opened on (serial transports, the
simulation's stepping). The rig process (``server.rig_process``) runs them on this loop
while its main thread reads the server's commands, so an e-stop reaches the loop while a
job runs.
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import logging
import os
import threading
from collections.abc import Coroutine
from typing import Any, TypeVar

T = TypeVar("T")
log = logging.getLogger(__name__)


RIG_THREAD_NICE = -10
"""Scheduling priority of rig threads: a woken control loop must not wait behind the
server and the load generators of a busy machine. Lowering the nice value needs
CAP_SYS_NICE; without it the thread keeps the default priority (logged once)."""
GIL_SWITCH_INTERVAL_S = 0.001
"""A rig thread waiting for the GIL waits up to the switch interval (5 ms by default)
behind its process's other threads (the outbox, the command reader): 1 ms keeps that out
of the control loop's deadline error."""


def raise_priority() -> None:
    """Lower the calling thread's nice value (threads it starts afterwards inherit it)."""
    try:
        os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), RIG_THREAD_NICE)
    except (PermissionError, OSError) as exc:
        log.info("rig thread keeps its default priority (%s)", exc)


class RigLoop:
    def __init__(self, name: str) -> None:
        self.loop = asyncio.new_event_loop()
        self._thread = threading.Thread(target=self._run, name=f"rig-{name}", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        raise_priority()
        asyncio.set_event_loop(self.loop)
        self.loop.run_forever()
        pending = [t for t in asyncio.all_tasks(self.loop) if not t.done()]
        for task in pending:
            task.cancel()
        if pending:
            self.loop.run_until_complete(asyncio.gather(*pending, return_exceptions=True))
        self.loop.run_until_complete(self.loop.shutdown_asyncgens())
        self.loop.close()

    def submit(self, coro: Coroutine[Any, Any, T]) -> concurrent.futures.Future[T]:
        return asyncio.run_coroutine_threadsafe(coro, self.loop)

    def stop(self, timeout: float = 10.0) -> None:
        if self.loop.is_running():
            self.loop.call_soon_threadsafe(self.loop.stop)
        self._thread.join(timeout)
