"""What a rig job is: work that needs a rig to itself, run in the rig's own process.

A job is built in the server process (a request) and run by the rig process
(``server.rig_process``), so it crosses the process boundary pickled: it holds plain data
and reaches what the server serves (the trial log, the live feeds, its state for the API)
through its context's ``services``. A job whose caller waits for an outcome is a
``ResultJob``: the server's copy keeps ``result``, the rig process forwards its own copy's.
A job whose state the API reads and commands while it runs is a ``MirroredJob``: the rig
process publishes the running copy's state, the server's copy shows the last one and
forwards commands to the running copy.
"""

from __future__ import annotations

import concurrent.futures
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol

from devices.errors import DeviceError

if TYPE_CHECKING:
    from server.rig_providers import RigProvider

StepRow = tuple[Any, ...]


class JobServices(Protocol):
    """The server's side of a job, as the rig process reaches it (messages, never blocking)."""

    @property
    def log_failure(self) -> str | None:
        """Why the server cannot store steps now (a trial must not run on without its log)."""

    def record_run(self, trial_id: int, names: list[str], config: dict[str, Any]) -> None: ...

    def open_feed(self, trial_id: int) -> None: ...

    def show_task(self, task: dict[str, Any]) -> None: ...

    def step(self, trial_id: int, row: StepRow) -> None: ...

    def finish(
        self,
        trial_id: int,
        status: str,
        reason: str | None,
        summary: dict[str, Any] | None,
        overruns: int,
    ) -> None: ...


@dataclass(eq=False)
class JobContext:
    """What a running job sees of its supervision: its id, its abort request, the services."""

    job_id: int
    services: JobServices
    abort_event: threading.Event = field(default_factory=threading.Event)
    """Set by abort, e-stop and shutdown, from any thread; the job checks it every step."""
    abort_reason: str | None = None
    abort_status: str = "aborted"

    def request_abort(self, reason: str, status: str = "aborted") -> None:
        """The first request names the outcome; later ones only repeat the signal."""
        if self.abort_reason is None:
            self.abort_reason, self.abort_status = reason, status
        self.abort_event.set()

    @property
    def abort_outcome(self) -> tuple[str, str] | None:
        """``(final status, reason)`` requested by abort / e-stop / shutdown, if any."""
        return None if self.abort_reason is None else (self.abort_status, self.abort_reason)


class RigJob(Protocol):
    async def execute(self, provider: RigProvider, ctx: JobContext) -> None:
        """Run on the rig's loop; record its own outcome; never raise for rig faults."""


class ResultJob:
    """A job with an outcome its caller awaits (``result``), set in the rig process and
    forwarded to the server's copy when the job ends."""

    result: concurrent.futures.Future[Any]

    def __init__(self) -> None:
        self.result = concurrent.futures.Future()

    def __getstate__(self) -> dict[str, Any]:
        return {k: v for k, v in self.__dict__.items() if k != "result"}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self.result = concurrent.futures.Future()


class MirroredJob:
    """A job whose live state the API reads and whose commands it sends while it runs.

    The rig process publishes the running copy's ``state()`` whenever its ``version``
    changes; the server's copy keeps the last one (``mirror``: a subclass's ``state()``
    returns ``_mirrored`` when set) and sends each ``command`` to the running copy, which
    answers or raises (the error is raised here).
    """

    status: str
    _lock: threading.Lock
    _mirrored: dict[str, Any] | None = None
    _remote: Callable[[str, tuple[Any, ...]], Any] | None = None

    def state(self) -> dict[str, Any]:
        raise NotImplementedError

    def attach(self, remote: Callable[[str, tuple[Any, ...]], Any]) -> None:
        """Server side, when the job is sent to its rig process: commands go there."""
        self._remote = remote

    def mirror(self, state: dict[str, Any]) -> None:
        self._mirrored = state
        self.status = state["status"]

    def lost(self, reason: str) -> None:
        """Server side: the rig process ended while the job ran."""
        self.mirror({**self.state(), "status": "failed", "message": reason})

    def command(self, name: str, *args: Any) -> Any:
        """Run a command on the running copy if there is one (its answer or its error),
        else on this one (a job not started yet)."""
        if self._remote is not None:
            return self._remote(name, args)
        return getattr(self, name)(*args)

    def __getstate__(self) -> dict[str, Any]:
        drop = {"_remote", "_mirrored", "_lock"}
        return {k: v for k, v in self.__dict__.items() if k not in drop}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._lock = threading.Lock()


RECONNECT_JOB_ID = 0
BRINGUP_JOB_IDS_BELOW = -(2**32)
"""Bring-up controls have session ids below this; calibration runs lie between it and 0."""
"""The session id of a reconnect (trials are positive, calibration runs negative)."""


class ReconnectJob(ResultJob):
    """Reopen a persistent rig (after a fault, or a failed start-up) as a job of its session,
    so that it never overlaps a trial; ``result`` tells the caller how it went."""

    async def execute(self, provider: RigProvider, ctx: JobContext) -> None:
        try:
            await provider.open()
        except (DeviceError, OSError) as exc:
            self.result.set_exception(exc)
        else:
            self.result.set_result(None)
