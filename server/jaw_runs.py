"""The jaw indentation run as a job of the sim rig's session: the simulated load tester.

For each jaw pressure of the plan, ``sim.jaw_probe`` holds a simulated jaw built with the
active jaw profile at that pressure and presses a probe into its pad in steps; every
reading is published as it comes. At the end the readings are fitted (Eq. 7) and stored
as a jaw profile (not activated). The probe runs in a worker thread with its own PyBullet
world, so the rig's loop stays free for e-stop and shutdown, which end the run at the next
reading, as does abort. On the virtual and hardware rigs the jaws are measured on a real
load tester and their CSV fitted instead.
"""

from __future__ import annotations

import asyncio
import threading
from dataclasses import dataclass, field
from typing import Any

from calibration.errors import CalibrationError
from calibration.profiles import analyse_jaw
from server.calibration_store import CalibrationSource, CalibrationStore
from server.rig_jobs import JobContext
from server.rig_providers import RigProvider
from sim.jaw_probe import JawProbe, ProbePlan, Reading


class RunAborted(Exception):
    pass


@dataclass
class JawRun:
    run_id: int
    rig: str
    plan: ProbePlan
    store: CalibrationStore
    calibrations: CalibrationSource
    note: str = ""
    status: str = "queued"
    readings: list[Reading] = field(default_factory=list)
    jaw_profile: str | None = None
    message: str = ""
    profile_id: str | None = None
    version: int = 0
    _lock: threading.Lock = field(default_factory=threading.Lock)

    @property
    def expected(self) -> int:
        return len(self.plan.pressures_psig) * len(self.plan.depths_mm())

    def _change(self, **values: Any) -> None:
        with self._lock:
            for key, value in values.items():
                setattr(self, key, value)
            self.version += 1

    def state(self) -> dict[str, Any]:
        with self._lock:
            last = self.readings[-1] if self.readings else None
            return {
                "id": self.run_id,
                "rig": self.rig,
                "status": self.status,
                "jaw_profile": self.jaw_profile,
                "pressures_psig": list(self.plan.pressures_psig),
                "depths_mm": self.plan.depths_mm(),
                "readings": [dict(r) for r in self.readings],
                "current_pressure_psig": last["pressure_psig"] if last else None,
                # Readings before the pad engages are dropped, so progress may end below 1.
                "progress": min(len(self.readings) / self.expected, 1.0),
                "message": self.message,
                "profile_id": self.profile_id,
                "version": self.version,
            }

    def _measure(self, ctx: JobContext) -> list[Reading]:
        jaw = self.calibrations().jaw
        self._change(status="running", jaw_profile=jaw.profile_id)

        def record(reading: Reading) -> None:
            if ctx.abort_event.is_set():
                outcome = ctx.abort_outcome
                raise RunAborted(outcome[1] if outcome else "aborted")
            with self._lock:
                self.readings.append(reading)
                self.version += 1

        probe = JawProbe(jaw, self.plan)
        try:
            return probe.run(record)
        finally:
            probe.close()

    async def execute(self, provider: RigProvider, ctx: JobContext) -> None:
        try:
            rows = await asyncio.to_thread(self._measure, ctx)
            draft = await asyncio.to_thread(analyse_jaw, rows)
            note = self.note or f"simulated indentation run {self.run_id} of {self.jaw_profile}"
            profile = await asyncio.to_thread(self.store.create, draft, note)
            self._change(status="finished", profile_id=profile["id"])
        except RunAborted as exc:
            self._change(status="aborted", message=str(exc))
        except CalibrationError as exc:
            self._change(status="failed", message=f"the readings cannot be fitted: {exc.message}")
