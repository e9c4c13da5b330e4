"""One rig under supervision: its thread, its jobs (one at a time, FIFO queue), e-stop.

A job is anything that needs the rig exclusively (``RigJob``): a trial today, and the
calibration runs of the calibration issue tomorrow, which are admitted, queued, aborted
and e-stopped exactly like trials.

State changes happen under ``_lock`` because the API (server loop) and the control loop
(rig thread) both touch them. A trial is admitted or refused synchronously, before its
row is written, so a refused request leaves nothing behind.

Every wait on the rig is bounded, so that neither the e-stop's reply nor the server's
shutdown waits on a hung device: making the rig safe gets ``MAKE_SAFE_WAIT_S``, the end of
the running trial ``ESTOP_TRIAL_WAIT_S`` (e-stop; the trial still ends by itself, aborted,
within its own step deadline) or ``SHUTDOWN_WAIT_S`` (shutdown).
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import logging
import threading
from collections import deque
from dataclasses import dataclass, field
from typing import Protocol, TypeVar

from devices.errors import DeviceError
from devices.hardware_rig import HardwareRig
from devices.rig import RigDescription
from server.errors import RigBusy, RigUnavailable
from server.rig_events import record_connection, record_fault
from server.rig_loop import RigLoop
from server.rig_providers import RigProvider
from server.trial_store import TrialStore

T = TypeVar("T")
log = logging.getLogger(__name__)

MAKE_SAFE_WAIT_S = 3.0
ESTOP_TRIAL_WAIT_S = 3.0
SHUTDOWN_WAIT_S = 5.0


async def _bounded(future: asyncio.Future[T], timeout_s: float) -> bool:
    """Wait up to ``timeout_s`` for ``future`` (never cancelling it); True when it is done."""
    done, _ = await asyncio.wait({future}, timeout=timeout_s)
    return bool(done)


@dataclass(frozen=True, slots=True)
class JobContext:
    """What a running job sees of its supervision: its id and its abort request."""

    job_id: int
    abort_event: threading.Event
    """Set by abort, e-stop and shutdown, from any thread; the job checks it every step."""
    _trial: ScheduledJob

    @property
    def abort_outcome(self) -> tuple[str, str] | None:
        """``(final status, reason)`` requested by abort / e-stop / shutdown, if any."""
        t = self._trial
        return None if t.abort_reason is None else (t.abort_status, t.abort_reason)


class RigJob(Protocol):
    async def execute(self, provider: RigProvider, ctx: JobContext) -> None:
        """Run on the rig's loop; record its own outcome; never raise for rig faults."""


RECONNECT_JOB_ID = 0
"""The session id of a reconnect (trials are positive, calibration runs negative)."""


class ReconnectJob:
    """Reopen a persistent rig (after a fault, or a failed start-up) as a job of its session,
    so that it never overlaps a trial; ``result`` tells the caller how it went."""

    def __init__(self) -> None:
        self.result: concurrent.futures.Future[None] = concurrent.futures.Future()

    async def execute(self, provider: RigProvider, ctx: JobContext) -> None:
        try:
            await provider.open()
        except (DeviceError, OSError) as exc:
            self.result.set_exception(exc)
        else:
            self.result.set_result(None)


@dataclass(eq=False)
class ScheduledJob:
    trial_id: int
    job: RigJob
    abort_event: threading.Event = field(default_factory=threading.Event)
    abort_reason: str | None = None
    abort_status: str = "aborted"
    done: concurrent.futures.Future[None] = field(default_factory=concurrent.futures.Future)


class RigSession:
    def __init__(self, provider: RigProvider, store: TrialStore) -> None:
        self.provider = provider
        self.kind = provider.kind
        self.store = store
        self.loop = RigLoop(self.kind)
        self.last_error: str | None = None
        self._lock = threading.Lock()
        self._active: ScheduledJob | None = None
        self._queue: deque[ScheduledJob] = deque()
        self._closing = False

    @property
    def description(self) -> RigDescription:
        return self.provider.description

    @property
    def connected(self) -> bool:
        return self.provider.connected

    @property
    def failure(self) -> str | None:
        """Why the live hardware rig went safe, until it is reconnected."""
        rig = self.provider.current
        error = rig.failure if isinstance(rig, HardwareRig) else None
        return None if error is None else f"{type(error).__name__}: {error}"

    async def start(self) -> None:
        """Open a persistent rig (virtual, hardware); a failure is kept, not raised."""
        try:
            await self.loop.run(self.provider.open())
            self.last_error = None
            record_connection(self.store, self.kind, self.provider.description)
        except (DeviceError, OSError) as exc:
            self.last_error = f"{type(exc).__name__}: {exc}"
            log.error("rig %s failed to connect: %s", self.kind, self.last_error)

    def state(self) -> tuple[int | None, list[int]]:
        with self._lock:
            running = self._active.trial_id if self._active else None
            return running, [t.trial_id for t in self._queue]

    def admit(self, queue: bool) -> None:
        """Raise unless a new trial may be created now (runs at once, or queues)."""
        with self._lock:
            if self._closing:
                raise RigUnavailable(f"rig {self.kind!r} is shutting down")
            if (self._active or self._queue) and not queue:
                busy = self._active or self._queue[0]
                raise RigBusy(
                    f"rig {self.kind!r} is running trial {busy.trial_id}; retry when it is"
                    " done, or pass queue: true",
                    running_trial_id=busy.trial_id,
                )

    def enqueue(self, trial_id: int, job: RigJob) -> bool:
        """Start the job now if the rig is free (True) or queue it (False)."""
        trial = ScheduledJob(trial_id, job)
        with self._lock:
            if self._active is None and not self._queue:
                self._active = trial
                start = True
            else:
                self._queue.append(trial)
                start = False
        if start:
            self.loop.submit(self._run(trial))
        return start

    async def _run(self, trial: ScheduledJob) -> None:
        while True:
            ctx = JobContext(trial.trial_id, trial.abort_event, trial)
            try:
                await trial.job.execute(self.provider, ctx)
            except Exception:  # the runner records failures itself; never lose the loop
                log.exception("trial %d crashed outside its runner", trial.trial_id)
            finally:
                record_fault(self.store, self.kind, trial.trial_id, self.failure)
                trial.done.set_result(None)
            with self._lock:
                self._active = self._queue.popleft() if self._queue and not self._closing else None
                if self._active is None:
                    return
                trial = self._active

    def abort(self, trial_id: int, reason: str) -> concurrent.futures.Future[None] | None:
        """Abort a queued or running trial; return the future of its end (None if not here)."""
        with self._lock:
            for queued in self._queue:
                if queued.trial_id == trial_id:
                    self._queue.remove(queued)
                    self.store.finish(trial_id, "aborted", reason, None)
                    queued.done.set_result(None)
                    return queued.done
            active = self._active
            if active is None or active.trial_id != trial_id:
                return None
            self._signal_abort(active, reason)
            return active.done

    def _signal_abort(self, trial: ScheduledJob, reason: str, status: str = "aborted") -> None:
        if trial.abort_reason is None:
            trial.abort_reason = reason
            trial.abort_status = status
        trial.abort_event.set()

    async def estop(self, reason: str) -> tuple[list[int], str | None]:
        """Abort everything on this rig and make it safe now.

        Returns the aborted trial ids and, if the rig could not be made safe, why (the
        trials are aborted regardless; the failure is logged and recorded as an event).
        """
        with self._lock:
            queued = list(self._queue)
            self._queue.clear()
            active = self._active
            if active is not None:
                self._signal_abort(active, reason)
        for trial in queued:
            self.store.finish(trial.trial_id, "aborted", reason, None)
            trial.done.set_result(None)
        failure = await self._make_safe()
        if active is not None and not await _bounded(
            asyncio.wrap_future(active.done), ESTOP_TRIAL_WAIT_S
        ):
            log.error(
                "trial %d is still ending %.0f s after the e-stop",
                active.trial_id,
                ESTOP_TRIAL_WAIT_S,
            )
        # Jobs that are not trials (calibration sweeps) have negative ids: no trial row.
        ids = [t.trial_id for t in queued] + ([active.trial_id] if active else [])
        ids = [i for i in ids if i > 0]
        detail = reason if failure is None else f"{reason}; making the rig safe failed: {failure}"
        trial_id = active.trial_id if active and active.trial_id > 0 else None
        self.store.record_event(self.kind, "estop", trial_id, detail)
        return sorted(ids), failure

    async def _make_safe(self) -> str | None:
        """Run the provider's stop on the rig loop, bounded; return why it failed, if it did."""
        safe = asyncio.wrap_future(self.loop.submit(self.provider.make_safe()))
        failure: str | None = None
        if not await _bounded(safe, MAKE_SAFE_WAIT_S):
            failure = f"the rig did not confirm it was safe within {MAKE_SAFE_WAIT_S:.0f} s"
        elif (exc := safe.exception()) is not None:
            if not isinstance(exc, DeviceError | OSError):
                raise exc
            failure = f"{type(exc).__name__}: {exc}"
        if failure is not None:
            self.last_error = failure
            log.error("e-stop of rig %s failed: %s", self.kind, failure)
        return failure

    async def close(self, reason: str) -> None:
        """Stop the running trial (it ends ``interrupted``), make the rig safe, end the thread."""
        with self._lock:
            self._closing = True
            queued = list(self._queue)
            self._queue.clear()
            active = self._active
        for trial in queued:
            self.store.finish(trial.trial_id, "interrupted", reason, None)
        if active is not None:
            self._signal_abort(active, reason, "interrupted")
            if not await _bounded(asyncio.wrap_future(active.done), SHUTDOWN_WAIT_S):
                log.error(
                    "trial %d did not end within %.0f s of the shutdown",
                    active.trial_id,
                    SHUTDOWN_WAIT_S,
                )
                await self._make_safe()
        closing = asyncio.wrap_future(self.loop.submit(self.provider.close()))
        if not await _bounded(closing, SHUTDOWN_WAIT_S):
            log.error("closing rig %s did not finish within %.0f s", self.kind, SHUTDOWN_WAIT_S)
        elif (exc := closing.exception()) is not None:
            log.error("closing rig %s: %s", self.kind, exc)
        self.loop.stop(timeout=SHUTDOWN_WAIT_S)
