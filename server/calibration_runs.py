"""The calibration runs of this server process (muscle sweeps, jaw indentation runs), by id.

A run is a job of its rig's session; in the session it goes by the negative of its id, so
that it can never be taken for a trial. Runs live as long as the process; what they
measured outlives them as the profile they store.
"""

from __future__ import annotations

import itertools
import threading
from collections.abc import Callable
from typing import Any, TypeVar

RunT = TypeVar("RunT")
FINAL = ("finished", "aborted", "failed")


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
