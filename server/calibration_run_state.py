"""What every stepped calibration run shares: its steps' readings and its controls.

A run measures a list of steps (points) in order; each step's readings are ``None`` until
measured. The API changes the state through commands (pause, resume, redo); the job, in
the rig's process, picks the next step with ``_pick``, which also enforces the bounds: the
session's abort request (abort, e-stop, shutdown) and a pause that lasts longer than the
run's ``timeout_s`` end the run (``RunAborted``). Every change bumps ``version``: the rig
process then sends the state to the server's copy (``MirroredJob``), whose ``command``
sends a command to the running copy; the WebSocket stream follows the version.
"""

from __future__ import annotations

import threading
import time
from abc import ABC, abstractmethod
from typing import Any, Final

from devices.rig import Rig
from server.calibration_store import CalibrationSource, CalibrationStore
from server.rig_jobs import JobContext, MirroredJob
from server.rig_providers import RigProvider

PAUSED: Final = -1
"""What ``_pick`` returns while the run is paused (the job waits a period and asks again)."""


class RunAborted(Exception):
    """The run was asked to stop (abort, e-stop, shutdown, an operator timeout)."""


class SteppedRun(MirroredJob, ABC):
    POLL_S = 0.05
    kind = "run"

    def __init__(
        self,
        run_id: int,
        rig: str,
        steps: int,
        *,
        store: CalibrationStore,
        calibrations: CalibrationSource,
        note: str = "",
        repeats: int = 1,
        timeout_s: float = 1800.0,
    ) -> None:
        self.run_id = run_id
        self.rig = rig
        self.store = store
        self.calibrations = calibrations
        self.note = note
        self.repeats = repeats
        self.timeout_s = timeout_s
        self.status = "queued"
        self.step = 0
        self.results: list[list[Any] | None] = [None] * steps
        self.live_pressure_psig: float | None = None
        self.message = ""
        self.profile_id: str | None = None
        self.version = 0
        self._lock = threading.Lock()
        self._paused_since: float | None = None
        self._generation = [0] * steps

    @property
    def paused(self) -> bool:
        return self._paused_since is not None

    # ------------------------------------------------------------ commands (any thread)

    def _change(self, **values: Any) -> None:
        with self._lock:
            for key, value in values.items():
                setattr(self, key, value)
            self.version += 1

    def pause(self) -> None:
        with self._lock:
            if self._paused_since is None:
                self._paused_since = time.monotonic()
            self.version += 1

    def resume(self) -> None:
        self._change(_paused_since=None)

    def redo(self, step: int) -> None:
        """Discard a step's readings and measure it again."""
        if not 0 <= step < len(self.results):
            raise ValueError(f"step {step} is not in the run (0..{len(self.results) - 1})")
        self._clear([step])

    def _clear(self, steps: list[int]) -> None:
        with self._lock:
            for k in steps:
                self.results[k] = None
                self._generation[k] += 1
            self.version += 1

    @abstractmethod
    def state(self) -> dict[str, Any]:
        """The run's state as the API and its stream show it."""

    def _common_state(self) -> dict[str, Any]:
        """The fields every run's state has (call with the lock held)."""
        done = sum(r is not None for r in self.results)
        return {
            "id": self.run_id,
            "rig": self.rig,
            "status": self.status,
            "paused": self.paused,
            "step": self.step,
            "steps": len(self.results),
            "progress": done / len(self.results) if self.results else 0.0,
            "repeats": self.repeats,
            "timeout_s": self.timeout_s,
            "live_pressure_psig": self.live_pressure_psig,
            "message": self.message,
            "profile_id": self.profile_id,
            "version": self.version,
        }

    # ------------------------------------------------------------ the job's side

    def _check(self, ctx: JobContext) -> None:
        if ctx.abort_event.is_set():
            outcome = ctx.abort_outcome
            raise RunAborted(outcome[1] if outcome else "aborted")
        since = self._paused_since
        if since is not None and time.monotonic() - since > self.timeout_s:
            raise RunAborted(
                f"paused for more than {self.timeout_s:g} s: the run ended and the rig was stopped"
            )

    def _pick(self, ctx: JobContext) -> int | None:
        """The next step to measure, ``PAUSED``, or ``None`` when every step is measured."""
        self._check(ctx)
        with self._lock:
            if self._paused_since is not None:
                if self.status != "paused":
                    self.status = "paused"
                    self.version += 1
                return PAUSED
            pending = [k for k, r in enumerate(self.results) if r is None]
            return pending[0] if pending else None

    def _begin(self, step: int, status: str) -> int:
        """Step ``step`` is being measured now; its generation (a redo since bumps it)."""
        with self._lock:
            self.step, self.status = step, status
            self.version += 1
            return self._generation[step]

    def _record(self, step: int, generation: int, readings: list[Any]) -> None:
        """Store a step's readings unless a redo cleared it while it was measured."""
        with self._lock:
            if self._generation[step] == generation:
                self.results[step] = readings
                self.version += 1

    def _waiting_on(self, step: int) -> bool:
        """True while ``step`` still needs its readings and is still the next to measure."""
        with self._lock:
            pending = [k for k, r in enumerate(self.results) if r is None]
            return bool(pending) and pending[0] == step

    async def release(self, provider: RigProvider, rig: Rig) -> None:
        """Stop the rig and give it back; a stopped persistent rig reconnects before its
        next job (the gantry was quick-stopped, the jaws may be at a calibration pressure)."""
        try:
            await rig.stop()
        finally:
            await provider.release(rig, clean=False)
