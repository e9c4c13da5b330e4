"""The closure-muscle sweep: a job of a rig session that steps the muscle and collects diameters.

The sweep holds the gantry where it is and steps the muscle pressure through the plan. At
each step it waits ``settle_s`` (rig time), then takes the diameter readings: reported by
the rig (sim, virtual: twice the contraction below the deflated radius, plus a reading
noise like a ruler's) or entered by the operator (``submit``). Pause holds the current
step, ``redo`` clears a step's readings and goes back to it, abort (also e-stop and
shutdown, through the session's abort event) vents the muscle. At the end the readings are
fitted and stored as a muscle profile. Every wait is bounded: an operator who enters
nothing for ``operator_timeout_s`` ends the sweep, vented.

The rig is commanded through the ``Rig`` protocol (a contraction), so a set-point is the
active muscle calibration's pressure for that contraction: steps above the calibration's
top pressure cannot be commanded and are left out of the plan (the state says so).
"""

from __future__ import annotations

import asyncio
import threading
import time
from collections.abc import Awaitable, Callable
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from calibration.errors import CalibrationError
from calibration.profiles import analyse_muscle
from devices.errors import DeviceError
from devices.rig import Command, Observation, Rig
from server.calibration_store import CalibrationSource, CalibrationStore
from server.rig_jobs import JobContext
from server.rig_providers import RigProvider
from sim.geometry import DEFAULT_GEOMETRY
from sim.task import TaskSpec

Source = Literal["rig", "operator"]
TOP_TOLERANCE_PSIG = 1e-6


class SweepAborted(Exception):
    """The sweep was asked to stop (abort, e-stop, shutdown, operator timeout)."""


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

    def pressures(self, top_psig: float) -> list[float]:
        count = int(np.floor((self.stop_psig - self.start_psig) / self.step_psig + 1e-9)) + 1
        levels = [round(self.start_psig + k * self.step_psig, 6) for k in range(count)]
        return [p for p in levels if p <= top_psig + TOP_TOLERANCE_PSIG]


@dataclass
class MuscleSweep:
    """The state of one sweep, shared by the rig thread (the job) and the API (commands)."""

    sweep_id: int
    rig: str
    plan: SweepPlan
    store: CalibrationStore
    calibrations: CalibrationSource
    status: str = "queued"
    step: int = 0
    setpoints: list[float] = field(default_factory=list)
    readings: list[list[float]] = field(default_factory=list)
    live_pressure_psig: float | None = None
    message: str = ""
    profile_id: str | None = None
    version: int = 0
    _lock: threading.Lock = field(default_factory=threading.Lock)
    _paused: bool = False
    _redo: int | None = None

    # ------------------------------------------------------------ commands (any thread)

    def _change(self, **values: Any) -> None:
        with self._lock:
            for key, value in values.items():
                setattr(self, key, value)
            self.version += 1

    def pause(self) -> None:
        self._change(_paused=True)

    def resume(self) -> None:
        self._change(_paused=False)

    def redo(self, step: int) -> None:
        if not 0 <= step < len(self.setpoints):
            raise ValueError(f"step {step} is not in the sweep (0..{len(self.setpoints) - 1})")
        self._change(_redo=step)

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
            self.readings[self.step] = [float(d) for d in diameters_mm]
            self.version += 1

    def state(self) -> dict[str, Any]:
        with self._lock:
            done = sum(len(r) == self.plan.readings for r in self.readings)
            return {
                "id": self.sweep_id,
                "rig": self.rig,
                "status": self.status,
                "paused": self._paused,
                "step": self.step,
                "steps": len(self.setpoints),
                "progress": done / len(self.setpoints) if self.setpoints else 0.0,
                "setpoint_psig": self.setpoints[self.step] if self.setpoints else None,
                "live_pressure_psig": self.live_pressure_psig,
                "setpoints_psig": list(self.setpoints),
                "readings_mm": [list(r) for r in self.readings],
                "source": self.plan.source,
                "settle_s": self.plan.settle_s,
                "message": self.message,
                "profile_id": self.profile_id,
                "version": self.version,
            }

    # ------------------------------------------------------------------- the job

    async def execute(self, provider: RigProvider, ctx: JobContext) -> None:
        active = self.calibrations()
        top = active.muscle.max_pressure_psig
        setpoints = self.plan.pressures(top)
        skipped = (
            ""
            if setpoints and setpoints[-1] >= self.plan.stop_psig
            else (
                f"steps above {top:.2f} psig left out: the active muscle calibration"
                f" ({active.muscle.profile_id}) cannot command beyond its range"
            )
        )
        self._change(setpoints=setpoints, readings=[[] for _ in setpoints], message=skipped)
        rig: Rig | None = None
        clean = False
        try:
            if len(setpoints) < 2:
                raise CalibrationError(f"the plan has {len(setpoints)} step(s) to sweep")
            rig = await provider.acquire(TaskSpec())
            await self._sweep(rig, ctx, active.muscle.contraction_for)
            await rig.stop()  # vent before the fit: the sweep is over
            rows = [
                {"pressure_psig": p, "diameter_mm": d}
                for p, ds in zip(setpoints, self.readings, strict=True)
                for d in ds
            ]
            draft = await asyncio.to_thread(analyse_muscle, rows)
            note = self.plan.note or f"sweep {self.sweep_id} on the {self.rig} rig"
            profile = await asyncio.to_thread(self.store.create, draft, note)
            self._change(status="finished", profile_id=profile["id"], message=skipped)
            clean = True
        except SweepAborted as exc:
            self._change(status="aborted", message=str(exc))
        except CalibrationError as exc:
            self._change(status="failed", message=f"the readings cannot be fitted: {exc.message}")
        except (DeviceError, OSError) as exc:
            self._change(status="failed", message=f"{type(exc).__name__}: {exc}")
        finally:
            if rig is not None:
                try:
                    await rig.stop()
                finally:
                    await provider.release(rig, clean=clean)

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

        while (step := self._next_step()) is not None:
            target = self.setpoints[step]
            self._change(step=step, status="settling", _redo=None)
            await rig.send(Command(*hold, contraction_for(target)))
            waited = 0.0
            while waited < self.plan.settle_s - 1e-9 or self._paused:
                if self._paused:
                    await tick(wall=True)
                    continue
                await tick()
                waited += dt
                if self._redo is not None:
                    break
            if self._redo is not None:
                continue
            if self.plan.source == "operator":
                await self._wait_for_operator(step, tick)
                continue
            self._change(status="reading")
            diameters = []
            for _ in range(self.plan.readings):
                obs = await tick()
                radius = DEFAULT_GEOMETRY.muscle_radius_mm - obs.radial_contraction_mm
                diameters.append(2 * radius + float(noise.normal(0.0, self.plan.noise_mm)))
            with self._lock:
                self.readings[step] = diameters
                self.version += 1

    async def _wait_for_operator(
        self, step: int, tick: Callable[[bool], Awaitable[Observation]]
    ) -> None:
        self._change(status="waiting_for_readings")
        deadline = time.monotonic() + self.plan.operator_timeout_s
        while len(self.readings[step]) < self.plan.readings and self._redo is None:
            if time.monotonic() > deadline:
                raise SweepAborted(
                    f"no readings for step {step} in {self.plan.operator_timeout_s:g} s:"
                    " the sweep ended and the muscle was vented"
                )
            await tick(True)

    def _next_step(self) -> int | None:
        with self._lock:
            if self._redo is not None:
                self.readings[self._redo] = []
                return self._redo
            pending = [i for i, r in enumerate(self.readings) if len(r) < self.plan.readings]
            return pending[0] if pending else None

    def _check(self, ctx: JobContext) -> None:
        if ctx.abort_event.is_set():
            outcome = ctx.abort_outcome
            raise SweepAborted(outcome[1] if outcome else "aborted")
