"""The supervisor: the trial log, the step writer, the live feeds and one session per rig.

``Supervisor.start`` is what the app's lifespan runs: it takes the database's lock (one
server per database), opens (and migrates) it, marks trials a dead process left running as
``interrupted``, starts one process per rig (``rig_session``) and opens the 3D view
(always on loopback: it has no access control). ``stop`` interrupts a running trial,
makes every rig safe, ends the rig processes, flushes the log and releases the lock.
While the step log cannot be written, new trials are refused (503).
"""

from __future__ import annotations

import asyncio
import gc
import logging
import threading
import time
from importlib import metadata

from server.db_lock import DatabaseLock
from server.errors import InvalidTrial, LogUnavailable, RigUnavailable, TrialNotFound
from server.feeds import Feeds
from server.models import TrialRequest
from server.replug import ReplugWatcher
from server.rig_protocol import RigSpec
from server.rig_session import RigSession
from server.settings import ServerSettings
from server.step_writer import StepWriter
from server.trial_runner import prepare_trial
from server.trial_sink import TrialSink
from server.trial_store import TrialRow, TrialStore
from server.viewer import GantryViewer

log = logging.getLogger(__name__)

ABORT_WAIT_S = 15.0
VIEWER_HOST = "127.0.0.1"


def software_version() -> str:
    try:
        return metadata.version("sns-grasper")
    except metadata.PackageNotFoundError:
        return "unknown"


class Supervisor:
    def __init__(self, settings: ServerSettings) -> None:
        self.settings = settings
        self.started_monotonic = time.monotonic()
        self.version = software_version()
        self.lock = DatabaseLock.acquire(settings.db)
        try:
            self.store = TrialStore(settings.db)
        except BaseException:
            self.lock.release()
            raise
        self.interrupted_on_start = self.store.mark_interrupted(
            "the server stopped while this trial was running (its steps up to then are kept)",
            "the server stopped before this queued trial started",
        )
        self.writer = StepWriter(settings.db, flush_interval_s=settings.flush_interval_s)
        self.feeds = Feeds(asyncio.get_running_loop())
        self.viewer: GantryViewer | None = None
        if settings.viewer:
            self.viewer = GantryViewer(VIEWER_HOST, settings.viewer_port)
        self.sink = TrialSink(self.store, self.writer, self.feeds, self.viewer)
        self._admission = threading.Lock()
        self.replug: ReplugWatcher | None = None
        self.sessions: dict[str, RigSession] = {
            kind: RigSession(
                RigSpec(kind, str(settings.db), settings.gantry_port, settings.regulator_port),
                self.sink,
            )
            for kind in settings.rigs
        }

    @classmethod
    async def start(cls, settings: ServerSettings) -> Supervisor:
        sup = cls(settings)
        if sup.interrupted_on_start:
            log.warning(
                "trials %s were left unfinished: marked interrupted", sup.interrupted_on_start
            )
        await asyncio.gather(*(s.start() for s in sup.sessions.values()))
        sup.replug = ReplugWatcher.start(sup)
        # Everything built so far lives as long as the server: keep it out of the
        # collector's generations so that its pauses stay short during trials.
        gc.freeze()
        return sup

    async def stop(self) -> None:
        if self.replug is not None:
            await self.replug.stop()
        await asyncio.gather(
            *(s.close("the server shut down during this trial") for s in self.sessions.values())
        )
        self.writer.close()
        if self.viewer is not None:
            self.viewer.stop()
        self.store.close()
        self.lock.release()

    def log_problem(self) -> str | None:
        """Why the trial log cannot be written now (None: it can)."""
        return self.writer.failure or self.store.failure

    def session(self, kind: str) -> RigSession:
        try:
            return self.sessions[kind]
        except KeyError:
            raise InvalidTrial(
                "rig",
                f"rig {kind!r} is not configured on this server (configured: "
                f"{', '.join(self.sessions)}); start it with `grasper serve --rig {kind}`",
            ) from None

    def create_trial(self, request: TrialRequest) -> TrialRow:
        """Validate, admit, record and launch a trial; nothing is written if any step fails."""
        session = self.session(request.rig)
        if self.writer.failure is not None:
            raise LogUnavailable(
                f"new trials are refused while their steps cannot be stored: {self.writer.failure}"
            )
        if not session.connected:
            why = session.last_error or session.failure or "not opened"
            raise RigUnavailable(
                f"rig {request.rig!r} is not connected: {why}; once the fault is cleared,"
                f" reconnect it with POST /rig/{request.rig}/reconnect"
            )
        job = prepare_trial(request, session.description, self.version)
        with self._admission:
            session.admit(request.queue)
            row = self.store.create(request.rig, job.config)
            if session.enqueue(row.id, job):
                self.store.set_running(row.id)
        trial = self.store.get(row.id)
        assert trial is not None
        return trial

    async def reconnect(self, kind: str) -> None:
        """Reopen a rig (a new rig process if its own ended) while nothing runs on it;
        ``RigUnavailable`` names why not."""
        await self.session(kind).reopen()

    def trial(self, trial_id: int) -> TrialRow:
        row = self.store.get(trial_id)
        if row is None:
            raise TrialNotFound(f"no trial with id {trial_id}", trial_id=trial_id)
        return row

    async def abort(self, trial_id: int) -> TrialRow:
        """Abort a queued or running trial and wait for it to end; a finished one is returned."""
        row = self.trial(trial_id)
        session = self.sessions.get(row.rig)
        done = session.abort(trial_id, "aborted on request") if session else None
        if done is not None:
            await asyncio.wait_for(asyncio.wrap_future(done), ABORT_WAIT_S)
        return self.trial(trial_id)

    async def estop(self, kind: str | None) -> tuple[list[str], list[int], dict[str, str]]:
        """E-stop one rig or all: (rigs, aborted trial ids, rig -> why it is not safe)."""
        kinds = [kind] if kind is not None else list(self.sessions)
        sessions = [self.session(k) for k in kinds]
        results = await asyncio.gather(*(s.estop("emergency stop") for s in sessions))
        aborted = sorted(i for ids, _ in results for i in ids)
        failures = {k: f for k, (_, f) in zip(kinds, results, strict=True) if f is not None}
        return kinds, aborted, failures
