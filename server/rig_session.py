"""One rig under supervision: its process, its jobs (one at a time, FIFO queue), e-stop.

A job needs the rig exclusively (``server.rig_jobs``: a trial, a calibration run, a
bring-up control, a reconnect). Jobs are admitted (synchronously, before a trial's row is
written), queued, aborted and e-stopped here, under ``_lock`` (the API and the link's
reader thread both change them), and run in the rig's process (``server.rig_link``).
Every wait on the rig is bounded (``rig_protocol``'s ``MAKE_SAFE_WAIT_S``,
``ESTOP_TRIAL_WAIT_S``, ``SHUTDOWN_WAIT_S``). A rig process that dies or hangs fails its
jobs with a reason naming it; ``reopen`` starts a new one.
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import contextlib
import logging
import pickle
import threading
from collections import deque
from dataclasses import dataclass, field
from typing import Any

from server import rig_protocol as p
from server.errors import RigBusy, RigUnavailable
from server.rig_events import record_connection, record_fault
from server.rig_jobs import (
    BRINGUP_JOB_IDS_BELOW,
    RECONNECT_JOB_ID,
    MirroredJob,
    ReconnectJob,
    ResultJob,
    RigJob,
)
from server.rig_link import RigLink
from server.rig_process_state import RigProcessState
from server.trial_sink import TrialSink

log = logging.getLogger(__name__)


async def _bounded(future: concurrent.futures.Future[Any], timeout_s: float) -> bool:
    """Wait up to ``timeout_s`` for ``future`` (never cancelling it); True when it is done."""
    done, _ = await asyncio.wait({asyncio.wrap_future(future)}, timeout=timeout_s)
    return bool(done)


@dataclass(eq=False)
class ScheduledJob:
    trial_id: int
    job: RigJob
    done: concurrent.futures.Future[None] = field(default_factory=concurrent.futures.Future)
    abort: tuple[str, str] | None = None
    """(reason, status) once aborted: also sent after the job if it was not sent yet."""


class RigSession(RigProcessState):
    def __init__(self, spec: p.RigSpec, sink: TrialSink) -> None:
        super().__init__(spec.kind)
        self.spec = spec
        self.sink = sink
        self.store = sink.store
        self._told_log_failure: str | None = None
        self._lock = threading.Lock()
        self._active: ScheduledJob | None = None
        self._queue: deque[ScheduledJob] = deque()
        self._closing = False
        self._reopening = False

    # ------------------------------------------------------------------ the rig's process

    async def start(self) -> None:
        """Start the rig's process and open its rig; a failure is kept, not raised."""
        try:
            await self.reopen()
        except RigUnavailable as exc:
            log.error("rig %s failed to connect: %s", self.kind, self.last_error or exc)

    async def reopen(self) -> None:
        """Start the rig process if it is not running, then (re)open its rig as a job of the
        session; ``RigUnavailable`` names why not (also kept in ``last_error``)."""
        self.admit(queue=False)
        with self._lock:
            if self._reopening:
                raise RigBusy(f"rig {self.kind!r} is reconnecting; retry when it is done")
            self._reopening = True
        try:
            if not self.alive:
                link = RigLink(self.spec, self._on_message, self._on_exit)
                self._snapshot = await asyncio.to_thread(link.start)
                self._link, self._exit_reason = link, None
            job = ReconnectJob()
            self.enqueue(RECONNECT_JOB_ID, job)
            await asyncio.wrap_future(job.result)
        except Exception as exc:
            self.last_error = str(exc) if isinstance(exc, RigUnavailable) else _named(exc)
            why = f"rig {self.kind!r} did not reconnect: {self.last_error}"
            raise RigUnavailable(why) from None
        finally:
            self._reopening = False
        self.last_error = None
        record_connection(self.store, self.kind, self.description)

    def _on_message(self, message: tuple[Any, ...]) -> None:
        """A message of the rig process (the link's reader thread)."""
        tag = message[0]
        if tag == p.STATUS:
            self._snapshot = message[1]
        elif tag == p.DONE:
            self._job_done(message[1], message[2], message[3])
        elif tag == p.STATE:
            active = self._active
            if active and active.trial_id == message[1] and isinstance(active.job, MirroredJob):
                active.job.mirror(message[2])
        else:
            self.sink.handle(message)
            failure = self.sink.writer.failure
            if tag == p.STEP and failure != self._told_log_failure and self._link:
                self._told_log_failure = failure
                self._link.send(p.LOG_FAILURE, failure)

    def _on_exit(self, reason: str) -> None:
        """The rig process died or hung: its jobs end, failed, with the reason."""
        self._exit_reason = self.last_error = reason
        with self._lock:
            ended = ([self._active] if self._active else []) + list(self._queue)
            self._active = None
            self._queue.clear()
        for job in ended:
            self._lose(job, reason)
        self.store.record_event(self.kind, "process_exit", None, reason)

    def _lose(self, scheduled: ScheduledJob, reason: str, status: str = "failed") -> None:
        job = scheduled.job
        if scheduled.trial_id > 0:
            self.sink.lost(scheduled.trial_id, reason, status)
        if isinstance(job, ResultJob) and not job.result.done():
            job.result.set_exception(RigUnavailable(reason))
        if isinstance(job, MirroredJob):
            job.lost(reason)
        if not scheduled.done.done():
            scheduled.done.set_result(None)

    # ------------------------------------------------------------------------ the jobs

    def state(self) -> tuple[int | None, list[int]]:
        with self._lock:
            running = self._active.trial_id if self._active else None
            return running, [t.trial_id for t in self._queue]

    def admit(self, queue: bool) -> None:
        """Raise unless a new job may be created now (runs at once, or queues)."""
        if self._closing:
            raise RigUnavailable(f"rig {self.kind!r} is shutting down")
        if self._reopening:
            raise RigBusy(f"rig {self.kind!r} is reconnecting; retry when it is done")
        with self._lock:
            busy = self._active or (self._queue[0] if self._queue else None)
        if busy is not None and not queue:
            raise RigBusy(
                f"rig {self.kind!r} is running {_job_name(busy.trial_id)}; retry when it is"
                " done, or pass queue: true",
                running_trial_id=busy.trial_id,
            )

    def enqueue(self, trial_id: int, job: RigJob) -> bool:
        """Start the job now if the rig is free (True) or queue it (False)."""
        scheduled = ScheduledJob(trial_id, job)
        with self._lock:
            start = self._active is None and not self._queue
            if start:
                self._active = scheduled
            else:
                self._queue.append(scheduled)
        if start:
            self._send(scheduled)
        return start

    def _send(self, scheduled: ScheduledJob) -> None:
        job, job_id = scheduled.job, scheduled.trial_id
        if isinstance(job, MirroredJob):
            job.attach(lambda command, args: self._call(job_id, command, args))
        try:
            if self._link is None:
                raise RigUnavailable(f"the {self.kind} rig process is not running")
            self._link.send(p.RUN, job_id, job)
            if scheduled.abort is not None:  # aborted (e-stop) while it was being sent
                self._link.send(p.ABORT, job_id, *scheduled.abort)
        except (RigUnavailable, pickle.PicklingError, TypeError, AttributeError) as exc:
            why = f"the job could not be sent to its rig process: {exc}"
            self._job_ended(scheduled, lambda: self._lose(scheduled, why))

    def _call(self, job_id: int, command: str, args: tuple[Any, ...]) -> Any:
        """A command to the running copy of a mirrored job; its answer, or its error."""
        if self._link is None:
            raise RigUnavailable(f"the {self.kind} rig process is not running")
        return self._link.request(p.CALL, job_id, command, args).result(p.MAKE_SAFE_WAIT_S)

    def _job_done(self, job_id: int, value: Any, error: p.PackedError | None) -> None:
        scheduled = self._active
        if scheduled is None or scheduled.trial_id != job_id:
            log.error("rig %s: job %d ended but was not running", self.kind, job_id)
            return
        record_fault(self.store, self.kind, job_id, self.failure)

        def settle() -> None:
            job = scheduled.job
            if isinstance(job, ResultJob) and not job.result.done():
                if error is not None:
                    job.result.set_exception(p.unpack_error(error))
                else:
                    job.result.set_result(value)
            scheduled.done.set_result(None)

        self._job_ended(scheduled, settle)

    def _job_ended(self, scheduled: ScheduledJob, settle: Any) -> None:
        """Free the rig (the next queued job starts), then tell the job's waiters."""
        with self._lock:
            if self._active is scheduled:
                queued = self._queue and not self._closing
                self._active = self._queue.popleft() if queued else None
            following = self._active if self._active is not scheduled else None
        settle()
        if following is not None:
            self._send(following)

    def abort(self, trial_id: int, reason: str) -> concurrent.futures.Future[None] | None:
        """Abort a queued or running job; return the future of its end (None if not here)."""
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
        self._abort(active, reason, "aborted")
        return active.done

    def _abort(self, active: ScheduledJob, reason: str, status: str) -> None:
        active.abort = active.abort or (reason, status)
        if self._link is not None and self.alive:
            with contextlib.suppress(RigUnavailable):  # gone: its job ends with it
                self._link.send(p.ABORT, active.trial_id, reason, status)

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
                active.abort = active.abort or (reason, "aborted")
        for trial in queued:
            self.store.finish(trial.trial_id, "aborted", reason, None)
            trial.done.set_result(None)
        failure = await self._make_safe(p.ESTOP, reason)
        if active is not None and not await _bounded(active.done, p.ESTOP_TRIAL_WAIT_S):
            log.error(
                "trial %d is still ending %.0f s after the e-stop",
                active.trial_id,
                p.ESTOP_TRIAL_WAIT_S,
            )
        # Jobs that are not trials (calibration, bring-up) have ids <= 0: no trial row.
        ids = [t.trial_id for t in queued] + ([active.trial_id] if active else [])
        ids = [i for i in ids if i > 0]
        detail = reason if failure is None else f"{reason}; making the rig safe failed: {failure}"
        trial_id = active.trial_id if active and active.trial_id > 0 else None
        self.store.record_event(self.kind, "estop", trial_id, detail)
        return sorted(ids), failure

    async def _make_safe(self, tag: str, *args: Any) -> str | None:
        """The rig process's stop (``ESTOP`` also aborts its job), bounded; why it failed."""
        failure: str | None = None
        if self._link is None or not self.alive:
            failure = f"its rig process is not running ({self._exit_reason or 'not started'})"
        else:
            safe = self._link.request(tag, *args)
            if not await _bounded(safe, p.MAKE_SAFE_WAIT_S):
                failure = f"the rig did not confirm it was safe within {p.MAKE_SAFE_WAIT_S:.0f} s"
            elif (exc := safe.exception()) is not None:
                failure = _named(exc)
        if failure is not None:
            self.last_error = failure
            log.error("e-stop of rig %s failed: %s", self.kind, failure)
        return failure

    async def close(self, reason: str) -> None:
        """End the running job (``interrupted``), make the rig safe, end its process."""
        with self._lock:
            self._closing = True
            queued = list(self._queue)
            self._queue.clear()
            active = self._active
        for trial in queued:
            self.store.finish(trial.trial_id, "interrupted", reason, None)
        if self._link is not None:
            await asyncio.to_thread(self._link.close, reason)
        if active is not None and not active.done.done():
            self._lose(active, reason, "interrupted")


def _job_name(job_id: int) -> str:
    """What holds the rig, by its session id (trials > 0, reconnect 0, calibration runs
    -1..-2**32, bring-up controls below)."""
    if job_id > 0:
        return f"trial {job_id}"
    if job_id == 0:
        return "a reconnect"
    return "a calibration run" if job_id >= BRINGUP_JOB_IDS_BELOW else "a bring-up control"


def _named(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {exc}"
