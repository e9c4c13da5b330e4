"""The calibration runs of this server process (muscle sweeps, jaw indentation runs), by id.

A run is a job of its rig's session; in the session it goes by the negative of its id, so
that it can never be taken for a trial. Runs live as long as the process; what they
measured outlives them as the profile they store.
"""

from __future__ import annotations

import asyncio
import itertools
import threading
from collections.abc import Callable
from typing import Any, TypeVar

from server.errors import RunNotFound
from server.rig_session import RigSession

RunT = TypeVar("RunT")
FINAL = ("finished", "aborted", "failed")
ABORT_WAIT_S = 15.0


class CalibrationRuns:
    def __init__(self) -> None:
        self._runs: dict[int, object] = {}
        self._ids = itertools.count(1)
        self._lock = threading.Lock()

    def add(self, make: Callable[[int], RunT]) -> RunT:
        with self._lock:
            run_id = next(self._ids)
            run = make(run_id)
            self._runs[run_id] = run
        return run

    def get(self, run_id: int, kind: type[RunT]) -> RunT | None:
        run = self._runs.get(run_id)
        return run if isinstance(run, kind) else None

    @staticmethod
    def job_id(run_id: int) -> int:
        """The run's id in its rig session: negative, so never a trial's."""
        return -run_id


_lock = threading.Lock()


def runs_of(app_state: Any) -> CalibrationRuns:
    """The app's registry (created with the first run)."""
    with _lock:
        runs: CalibrationRuns | None = getattr(app_state, "calibration_runs", None)
        if runs is None:
            runs = app_state.calibration_runs = CalibrationRuns()
        return runs


def find_run(app_state: Any, run_id: int, kind: type[RunT], what: str) -> RunT:
    run = runs_of(app_state).get(run_id, kind)
    if run is None:
        raise RunNotFound(f"no {what} with id {run_id}", run_id=run_id)
    return run


async def abort_run(session: RigSession, run_id: int) -> None:
    """Abort a run through its session (as e-stop would) and wait, bounded, for its end."""
    done = session.abort(CalibrationRuns.job_id(run_id), "aborted on request")
    if done is not None:
        await asyncio.wait_for(asyncio.wrap_future(done), ABORT_WAIT_S)
