"""The closure-muscle sweep: a job of a rig session that steps the muscle and collects diameters.

The sweep holds the gantry where it is and steps the muscle pressure through the plan,
commanding the pressure itself (``Command.muscle_pressure_psig``, clipped by the rig to
its pressure limits), so a sweep covers the whole 0-12 psig even where the active
calibration's range ends (9.53 psig for ``paper-eq9``). At each step it waits
``settle_s`` (rig time; longer while paused), then takes the diameter readings: reported
by the rig (sim, virtual: twice the contraction below the deflated radius, plus a reading
noise like a ruler's) or entered by the operator (``submit``). Pause holds the current
step's pressure, ``redo`` clears a step's readings and goes back to it, abort (also
e-stop and shutdown, through the session's abort event) vents the muscle. At the end the
readings are fitted and stored as a muscle profile. Every wait is bounded: an operator
who enters nothing, or a pause not resumed, for ``operator_timeout_s`` ends the sweep,
vented.
"""

from __future__ import annotations

import asyncio
import time
from collections.abc import Awaitable, Callable
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from calibration.errors import CalibrationError
from calibration.profiles import analyse_muscle
from devices.errors import DeviceError
from devices.rig import Command, Observation, Rig
from server.calibration_run_state import PAUSED, RunAborted, SteppedRun
from server.rig_jobs import JobContext
from server.rig_providers import RigProvider
from sim.geometry import DEFAULT_GEOMETRY
from sim.task import TaskSpec

Source = Literal["rig", "operator"]


@dataclass(frozen=True, slots=True)
class SweepPlan:
    start_psig: float = 0.0
    stop_psig: float = 12.0
    step_psig: float = 0.5
    settle_s: float = 20.0
    readings: int = 3
    source: Source = "rig"
    noise_mm: float = 0.3
    seed: int = 0
    operator_timeout_s: float = 1800.0
    note: str = ""

    def pressures(self) -> list[float]:
        count = int(np.floor((self.stop_psig - self.start_psig) / self.step_psig + 1e-9)) + 1
        return [round(self.start_psig + k * self.step_psig, 6) for k in range(count)]


class MuscleSweep(SteppedRun):
    """One sweep's plan and state: run in the rig's process, mirrored in the server's."""

    kind = "sweep"

    def __init__(self, run_id: int, rig: str, plan: SweepPlan, **kw: Any) -> None:
        self.plan = plan
        self.setpoints = plan.pressures()
        self.reached: list[float | None] = [None] * len(self.setpoints)
        """Per step, the live pressure when its settling ended (what the rig reached)."""
        super().__init__(
            run_id,
            rig,
            len(self.setpoints),
            note=plan.note,
            repeats=plan.readings,
            timeout_s=plan.operator_timeout_s,
            **kw,
        )

    # ------------------------------------------------------------ commands (any thread)

    def submit(self, diameters_mm: list[float]) -> None:
        """The operator's readings of the current step (operator sweeps only)."""
        with self._lock:
            if self.plan.source != "operator":
                raise ValueError("this sweep takes its readings from the rig")
            if self.status != "waiting_for_readings":
                raise ValueError(f"the sweep is {self.status}, not waiting for readings")
            if len(diameters_mm) != self.plan.readings:
                raise ValueError(
                    f"{len(diameters_mm)} readings given, the sweep takes {self.plan.readings}"
                )
            self.results[self.step] = [float(d) for d in diameters_mm]
            self.version += 1

    def state(self) -> dict[str, Any]:
        if self._mirrored is not None:  # the server's copy of a running run
            return self._mirrored
        with self._lock:
            return {
                **self._common_state(),
                "setpoint_psig": self.setpoints[self.step] if self.setpoints else None,
                "setpoints_psig": list(self.setpoints),
                "reached_psig": list(self.reached),
                "readings_mm": [list(r or []) for r in self.results],
                "source": self.plan.source,
                "settle_s": self.plan.settle_s,
            }

    # ------------------------------------------------------------------- the job

    async def execute(self, provider: RigProvider, ctx: JobContext) -> None:
        rig: Rig | None = None
        try:
            if len(self.setpoints) < 2:
                raise CalibrationError(f"the plan has {len(self.setpoints)} step(s) to sweep")
            rig = await provider.acquire(TaskSpec())
            await self._sweep(rig, ctx, self.calibrations().muscle.contraction_for)
            await rig.stop()  # vent before the fit: the sweep is over
            rows = [
                {"pressure_psig": p, "diameter_mm": d}
                for p, ds in zip(self.setpoints, self.results, strict=True)
                for d in ds or []
            ]
            draft = await asyncio.to_thread(analyse_muscle, rows)
            note = self.note or f"sweep {self.run_id} on the {self.rig} rig"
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

    async def _sweep(
        self, rig: Rig, ctx: JobContext, contraction_for: Callable[[float], float]
    ) -> None:
        description = rig.description
        dt = description.control_period_s
        realtime = description.realtime
        noise = np.random.default_rng(self.plan.seed)
        hold = (await rig.read()).grasper

        async def tick(wall: bool = False) -> Observation:
            """One control period; ``wall``: in real time even on the sim (a person waits)."""
            self._check(ctx)
            await rig.advance(dt)
            await asyncio.sleep(dt if realtime or wall else 0)
            obs = await rig.read()
            self._change(live_pressure_psig=obs.muscle_pressure)
            return obs

        while (step := self._pick(ctx)) is not None:
            if step == PAUSED:
                await tick(wall=True)
                continue
            target = self.setpoints[step]
            generation = self._begin(step, "settling")
            await rig.send(Command(*hold, contraction_for(target), muscle_pressure_psig=target))
            waited = 0.0
            while self._waiting_on(step) and (waited < self.plan.settle_s - 1e-9 or self.paused):
                if self.paused:
                    await tick(wall=True)
                    continue
                await tick()
                waited += dt
            if not self._waiting_on(step):
                continue  # a redo sent the sweep back to an earlier step
            with self._lock:
                self.reached[step] = self.live_pressure_psig
            if self.plan.source == "operator":
                await self._wait_for_operator(step, tick)
                continue
            self._change(status="reading")
            diameters = []
            for _ in range(self.plan.readings):
                obs = await tick()
                radius = DEFAULT_GEOMETRY.muscle_radius_mm - obs.radial_contraction_mm
                diameters.append(2 * radius + float(noise.normal(0.0, self.plan.noise_mm)))
            self._record(step, generation, diameters)

    async def _wait_for_operator(
        self, step: int, tick: Callable[[bool], Awaitable[Observation]]
    ) -> None:
        self._change(status="waiting_for_readings")
        deadline = time.monotonic() + self.plan.operator_timeout_s
        while self._waiting_on(step):
            if time.monotonic() > deadline:
                raise RunAborted(
                    f"no readings for step {step} in {self.plan.operator_timeout_s:g} s:"
                    " the sweep ended and the muscle was vented"
                )
            await tick(True)
