"""A rig's own process: its provider, its event loop and its jobs, away from the API.

The server (uvicorn) starts one per configured rig kind (``spawn``, never fork: the server
has threads) and keeps only the bookkeeping (``server.rig_session``). Request handling
holds the server's GIL; here nothing but the rig runs, so a control step waits for no
request. This process builds the provider (``server.rig_providers``: the rigs and, for the
virtual rig, the virtual firmwares), runs the jobs on a ``RigLoop`` and sends the server
what it serves (``server.rig_protocol``): steps and results for the trial log and the live
view, job states, and a status snapshot every ``HEARTBEAT_S``.

The main thread reads commands, so an e-stop reaches the rig loop while a job runs. The
process ignores SIGINT (a terminal's Ctrl-C belongs to the server, which makes the rigs
safe through ``CLOSE``) and ends, after making its rig safe, when its pipe closes: it never
outlives the server.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import gc
import importlib
import logging
import os
import queue
import signal
import sys
import threading
from dataclasses import replace
from multiprocessing.connection import Connection
from typing import Any

from devices.hardware_rig import HardwareRig
from server import rig_protocol as p
from server.rig_jobs import JobContext, MirroredJob, ResultJob, RigJob, StepRow
from server.rig_loop import GIL_SWITCH_INTERVAL_S, RigLoop, raise_priority
from server.rig_providers import RigProvider, build_provider

log = logging.getLogger(__name__)
STATE_POLL_S = 0.05
"""How often a mirrored job's version is checked (its state is sent when it changed)."""


class _Outbox:
    """Messages to the server, sent by a thread of their own: a full pipe (a busy server)
    never blocks the control loop."""

    def __init__(self, conn: Connection) -> None:
        self._conn = conn
        self._queue: queue.SimpleQueue[tuple[Any, ...] | None] = queue.SimpleQueue()
        self._thread = threading.Thread(target=self._run, name="rig-outbox", daemon=True)
        self._thread.start()

    def put(self, message: tuple[Any, ...]) -> None:
        self._queue.put(message)

    def _run(self) -> None:
        while (message := self._queue.get()) is not None:
            try:
                self._conn.send(message)
            except (OSError, ValueError):  # the server is gone: nothing left to tell
                return

    def close(self, timeout: float) -> None:
        self._queue.put(None)
        self._thread.join(timeout)


class ServerChannel:
    """The server's services as a job in this process reaches them (``JobServices``)."""

    def __init__(self, outbox: _Outbox) -> None:
        self._outbox = outbox
        self.log_failure: str | None = None

    def record_run(self, trial_id: int, names: list[str], config: dict[str, Any]) -> None:
        self._outbox.put((p.RECORD_RUN, trial_id, names, config))

    def open_feed(self, trial_id: int) -> None:
        self._outbox.put((p.OPEN_FEED, trial_id))

    def show_task(self, task: dict[str, Any]) -> None:
        self._outbox.put((p.SHOW_TASK, task))

    def step(self, trial_id: int, row: StepRow) -> None:
        self._outbox.put((p.STEP, trial_id, row))

    def finish(
        self,
        trial_id: int,
        status: str,
        reason: str | None,
        summary: dict[str, Any] | None,
        overruns: int,
    ) -> None:
        self._outbox.put((p.FINISH, trial_id, status, reason, summary, overruns))


def snapshot_of(provider: RigProvider) -> p.RigSnapshot:
    rig = provider.current
    failure = rig.failure if isinstance(rig, HardwareRig) else None
    view = None
    if isinstance(rig, HardwareRig):
        view = p.RigView(
            p.DeviceView(rig.gantry.port, rig.gantry.connected),
            p.DeviceView(rig.regulator.port, rig.regulator.connected),
        )
    d = provider.description
    return p.RigSnapshot(
        pid=os.getpid(),
        description=replace(d, details={**d.details, "rig_process_pid": str(os.getpid())}),
        connected=provider.connected,
        failure=None if failure is None else f"{type(failure).__name__}: {failure}",
        current=view,
    )


class RigProcess:
    def __init__(self, conn: Connection, spec: p.RigSpec) -> None:
        self._conn = conn
        self.provider = build_provider(spec)
        self.loop = RigLoop(spec.kind)
        self._outbox = _Outbox(conn)
        self.services = ServerChannel(self._outbox)
        self._lock = threading.Lock()
        self._active: tuple[JobContext, RigJob, concurrent.futures.Future[None]] | None = None
        self._stopping = threading.Event()

    def _status(self) -> None:
        self._outbox.put((p.STATUS, snapshot_of(self.provider)))

    def _heartbeat(self) -> None:
        while not self._stopping.wait(p.HEARTBEAT_S):
            self._status()

    def serve(self) -> None:
        _warm_up()
        self._status()
        threading.Thread(target=self._heartbeat, name="rig-heartbeat", daemon=True).start()
        while True:
            try:
                message = self._conn.recv()
            except (EOFError, OSError):
                self._shutdown("the server stopped during this job", None)
                return
            if message[0] == p.CLOSE:
                self._shutdown(message[2], message[1])
                return
            self._handle(message)

    def _handle(self, message: tuple[Any, ...]) -> None:
        tag = message[0]
        if tag == p.RUN:
            self._run(message[1], message[2])
        elif tag == p.ABORT:
            self._abort(message[1], message[2], message[3])
        elif tag == p.ESTOP:
            self._abort(None, message[2], "aborted")
            self._make_safe(message[1])
        elif tag == p.MAKE_SAFE:
            self._make_safe(message[1])
        elif tag == p.CALL:
            self._call(*message[1:])
        elif tag == p.LOG_FAILURE:
            self.services.log_failure = message[1]
        else:
            log.error("unknown message from the server: %r", tag)

    def _run(self, job_id: int, job: RigJob) -> None:
        ctx = JobContext(job_id, self.services)
        with self._lock:
            running = self.loop.submit(self._execute(ctx, job))
            self._active = (ctx, job, running)
        if isinstance(job, MirroredJob):
            threading.Thread(
                target=self._publish_states, args=(job_id, job, running), daemon=True
            ).start()

    def _publish_state(self, job_id: int, job: MirroredJob) -> int:
        state = job.state()
        self._outbox.put((p.STATE, job_id, state))
        return int(state["version"])

    def _publish_states(
        self, job_id: int, job: MirroredJob, done: concurrent.futures.Future[None]
    ) -> None:
        """Send the job's state whenever its version changes, until it ends."""
        published = self._publish_state(job_id, job)
        while not done.done():
            with contextlib.suppress(concurrent.futures.TimeoutError):
                done.result(STATE_POLL_S)
            if job.state()["version"] != published:
                published = self._publish_state(job_id, job)

    async def _execute(self, ctx: JobContext, job: RigJob) -> None:
        try:
            await job.execute(self.provider, ctx)
        except Exception:  # the job records its own failures; never lose the loop
            log.exception("job %d crashed outside its runner", ctx.job_id)
        value: Any = None
        error: p.PackedError | None = None
        if isinstance(job, ResultJob) and job.result.done():
            if (exc := job.result.exception()) is not None:
                error = p.pack_error(exc)
            else:
                value = job.result.result()
        if isinstance(job, MirroredJob):
            self._publish_state(ctx.job_id, job)  # its final state, before its end
        with self._lock:
            self._active = None
        self._status()  # before the end, so that the session's view is current when it ends
        self._outbox.put((p.DONE, ctx.job_id, value, error))

    def _abort(self, job_id: int | None, reason: str, status: str) -> None:
        with self._lock:
            if self._active is not None and job_id in (None, self._active[0].job_id):
                self._active[0].request_abort(reason, status)

    def _make_safe(self, request_id: int) -> None:
        safe = self.loop.submit(self.provider.make_safe())

        def reply(done: concurrent.futures.Future[None]) -> None:
            exc = done.exception()
            self._outbox.put((p.REPLY, request_id, None, exc and p.pack_error(exc)))
            self._status()

        safe.add_done_callback(reply)

    def _call(self, request_id: int, job_id: int, command: str, args: tuple[Any, ...]) -> None:
        with self._lock:
            job = self._active[1] if self._active and self._active[0].job_id == job_id else None
        try:
            if job is None:
                raise ValueError(f"job {job_id} is not running")
            value = getattr(job, command)(*args)
        except Exception as exc:
            self._outbox.put((p.REPLY, request_id, None, p.pack_error(exc)))
            return
        if isinstance(job, MirroredJob):  # the caller reads the state the command left
            self._publish_state(job_id, job)
        self._outbox.put((p.REPLY, request_id, value, None))

    def _shutdown(self, reason: str, request_id: int | None) -> None:
        """End the running job (bounded), make the rig safe, close it, answer, exit."""
        with self._lock:
            active = self._active
        if active is not None:
            active[0].request_abort(reason, "interrupted")
            try:
                active[2].result(p.SHUTDOWN_WAIT_S)
            except (concurrent.futures.TimeoutError, concurrent.futures.CancelledError):
                log.error("job %d did not end within %.0f s", active[0].job_id, p.SHUTDOWN_WAIT_S)
                self._bounded(self.provider.make_safe(), p.MAKE_SAFE_WAIT_S, "making safe")
        self._bounded(self.provider.close(), p.SHUTDOWN_WAIT_S, "closing the rig")
        self._stopping.set()
        if request_id is not None:
            self._outbox.put((p.REPLY, request_id, None, None))
        self._outbox.close(1.0)
        self.loop.stop(timeout=p.SHUTDOWN_WAIT_S)

    def _bounded(self, coro: Any, timeout_s: float, what: str) -> None:
        try:
            self.loop.submit(coro).result(timeout_s)
        except concurrent.futures.TimeoutError:
            log.error("%s did not finish within %.0f s", what, timeout_s)
        except Exception as exc:
            log.error("%s: %s: %s", what, type(exc).__name__, exc)


def _warm_up() -> None:
    """Import and load what a trial needs before the first one, so that its first steps
    come as soon as they did in the server's own process."""
    from controllers import GrasperController

    importlib.import_module("server.trial_runner")
    GrasperController.load()
    gc.freeze()  # what lives as long as the process stays out of the collector's pauses


def rig_process_main(conn: Connection, spec: p.RigSpec) -> None:
    """The rig process's entry point (``multiprocessing`` spawn target)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    raise_priority()  # threads started from here inherit it
    sys.setswitchinterval(GIL_SWITCH_INTERVAL_S)
    form = f"%(levelname)s:     rig {spec.kind} (pid %(process)d): %(message)s"
    logging.basicConfig(level=logging.INFO, format=form)
    RigProcess(conn, spec).serve()
