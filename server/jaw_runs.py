"""The jaw indentation run: a job of a rig session that measures Eq. 7 point by point.

The plan is a grid of points, each jaw pressure of a list at each indentation step. Two
sources measure them:

- ``probe`` (sim rig): the simulated load tester, ``sim.jaw_probe``: a probe body presses
  on a simulated jaw built with the active jaw profile. It runs in a worker thread with
  its own PyBullet world, so the rig's loop stays free for e-stop and shutdown.
- ``operator`` (virtual, hardware rigs): the regulator holds the jaws at the point's
  pressure (``regulate_jaws``: through the driver's limits, judged by the watchdogs), the
  operator sets the indentation on the load tester and enters the force (``submit``).
  Each pressure settles ``settle_s``; the readings' pressure is the jaw's, measured then.

Controls as the muscle sweep's: pause (the run holds after the current point), resume,
redo a point or a whole pressure, abort (as e-stop and shutdown: the rig stops, muscle
vented, jaws held). Every wait is bounded: no readings, or a pause not resumed, within
``operator_timeout_s`` ends the run. At the end the readings are fitted (Eq. 7) and stored
as a jaw profile (not activated).
"""

from __future__ import annotations

import asyncio
import time
from typing import Any, Literal, Protocol, runtime_checkable

import numpy as np

from calibration.errors import CalibrationError
from calibration.profiles import analyse_jaw
from devices.errors import DeviceError, SafetyLimitExceeded
from devices.regulator.driver import PneumaticRegulator
from devices.rig import Rig
from server.calibration_run_state import PAUSED, RunAborted, SteppedRun
from server.rig_jobs import JobContext
from server.rig_providers import RigProvider
from sim.jaw_probe import JawProbe, ProbePlan, Reading
from sim.task import TaskSpec

Source = Literal["probe", "operator"]
HELD_READINGS = 5
"""The jaw's pressure at a point is the mean of its last readings as the jaws settled."""


@runtime_checkable
class JawRegulator(Protocol):
    """A rig whose regulator can hold the jaws at a pressure (``HardwareRig``)."""

    regulator: PneumaticRegulator

    async def regulate_jaws(self, psig: float) -> tuple[float, float, float]: ...


class JawRun(SteppedRun):
    """One run's plan and state: run in the rig's process, mirrored in the server's."""

    kind = "run"

    def __init__(
        self,
        run_id: int,
        rig: str,
        plan: ProbePlan,
        source: Source,
        settle_s: float = 2.0,
        **kw: Any,
    ) -> None:
        self.plan = plan
        self.source = source
        self.settle_s = settle_s
        self.points = [(p, d) for p in plan.pressures_psig for d in plan.depths_mm()]
        super().__init__(run_id, rig, len(self.points), **kw)
        self.jaw_profile: str | None = None
        self.held_psig: float | None = None

    # ------------------------------------------------------------ commands (any thread)

    def redo_pressure(self, pressure_psig: float) -> None:
        """Measure every point of one pressure again."""
        points = [k for k, (p, _) in enumerate(self.points) if abs(p - pressure_psig) < 1e-6]
        if not points:
            plan = ", ".join(f"{p:g}" for p in self.plan.pressures_psig)
            raise ValueError(f"{pressure_psig:g} psig is not in the run (psig: {plan})")
        self._clear(points)

    def submit(self, forces_n: list[float]) -> None:
        """The operator's force reading(s) at the current point (operator runs only)."""
        with self._lock:
            if self.source != "operator":
                raise ValueError("this run takes its readings from the simulated load tester")
            if self.status != "waiting_for_readings":
                raise ValueError(f"the run is {self.status}, not waiting for readings")
            if len(forces_n) != self.repeats:
                raise ValueError(f"{len(forces_n)} readings given, the run takes {self.repeats}")
            pressure, depth = self.points[self.step]
            held = pressure if self.held_psig is None else self.held_psig
            rows: list[Reading] = []
            for k, force in enumerate(forces_n):
                row = {"pressure_psig": held, "indentation_mm": depth, "force_n": float(force)}
                rows.append({**row, "repeat": float(k)} if self.repeats > 1 else row)
            self.results[self.step] = rows
            self.version += 1

    def state(self) -> dict[str, Any]:
        if self._mirrored is not None:  # the server's copy of a running run
            return self._mirrored
        with self._lock:
            pressure, depth = self.points[self.step]
            readings = [dict(r) for rows in self.results if rows for r in rows]
            return {
                **self._common_state(),
                "source": self.source,
                "jaw_profile": self.jaw_profile,
                "pressures_psig": list(self.plan.pressures_psig),
                "depths_mm": self.plan.depths_mm(),
                "setpoint_psig": pressure,
                "depth_mm": depth,
                "held_psig": self.held_psig,
                "settle_s": self.settle_s,
                "readings": readings,
                "point_readings": [
                    None if r is None else [dict(x) for x in r] for r in self.results
                ],
            }

    def rows(self) -> list[Reading]:
        with self._lock:
            return [dict(r) for rows in self.results if rows for r in rows]

    # ------------------------------------------------------------------- the job

    async def execute(self, provider: RigProvider, ctx: JobContext) -> None:
        rig: Rig | None = None
        try:
            if self.source == "probe":
                await asyncio.to_thread(self._probe, ctx)
            else:
                rig = await provider.acquire(TaskSpec())
                await self._guide(rig, ctx)
                await rig.stop()  # the readings are in: stop before the fit
            draft = await asyncio.to_thread(analyse_jaw, self.rows())
            what = "simulated" if self.source == "probe" else "operator-guided"
            note = self.note or f"{what} indentation run {self.run_id} on the {self.rig} rig"
            profile = await asyncio.to_thread(self.store.create, draft, note)
            self._change(status="finished", profile_id=profile["id"])
        except RunAborted as exc:
            self._change(status="aborted", message=str(exc))
        except CalibrationError as exc:
            self._change(status="failed", message=f"the readings cannot be fitted: {exc.message}")
        except (DeviceError, OSError) as exc:
            self._change(status="failed", message=f"{type(exc).__name__}: {exc}")
        finally:
            if rig is not None:
                await self.release(provider, rig)

    def _probe(self, ctx: JobContext) -> None:
        """The simulated load tester, point by point (in a worker thread)."""
        jaw = self.calibrations().jaw
        self._change(status="measuring", jaw_profile=jaw.profile_id)
        probe = JawProbe(jaw, self.plan)
        try:
            while (k := self._pick(ctx)) is not None:
                if k == PAUSED:
                    time.sleep(self.POLL_S)
                    continue
                generation = self._begin(k, "measuring")
                reading = probe.measure(*self.points[k])
                self._record(k, generation, [] if reading is None else [reading])
        finally:
            probe.close()

    async def _guide(self, rig: Rig, ctx: JobContext) -> None:
        """The operator at the load tester, the regulator holding each point's pressure."""
        if not isinstance(rig, JawRegulator):
            raise RunAborted(f"the {self.rig} rig cannot hold its jaws at a set pressure")
        limit = rig.regulator.limits.jaw_max_psig
        over = [p for p in self.plan.pressures_psig if p > limit]
        if over:  # refused before the operator measures anything
            listed = ", ".join(f"{p:g}" for p in over)
            raise SafetyLimitExceeded(
                f"jaw pressure(s) {listed} psig above the regulator's {limit:g} psig jaw"
                " limit: nothing was sent"
            )
        dt = rig.description.control_period_s
        jaw = self.plan.jaw_index
        regulated: float | None = None

        async def tick() -> float:
            await rig.advance(dt)
            await asyncio.sleep(dt)
            pressure = (await rig.read()).jaw_pressures[jaw]
            self._change(live_pressure_psig=pressure)
            return pressure

        while (k := self._pick(ctx)) is not None:
            if k == PAUSED:
                await tick()
                continue
            pressure, depth = self.points[k]
            if pressure != regulated:
                self._begin(k, "regulating")
                self._change(held_psig=None)
                settled = [(await rig.regulate_jaws(pressure))[jaw]]
                until = time.monotonic() + self.settle_s
                while time.monotonic() < until:  # the regulator closes in on the set-point
                    self._check(ctx)
                    settled.append(await tick())
                regulated = pressure
                self._change(held_psig=float(np.mean(settled[-HELD_READINGS:])))
            self._begin(k, "waiting_for_readings")
            deadline = time.monotonic() + self.timeout_s
            while self._waiting_on(k):
                if time.monotonic() > deadline:
                    raise RunAborted(
                        f"no readings for point {k} ({pressure:g} psig, {depth:g} mm) in"
                        f" {self.timeout_s:g} s: the run ended and the rig was stopped"
                    )
                self._check(ctx)
                await tick()
