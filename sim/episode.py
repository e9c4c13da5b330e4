"""The closed-loop episode runner, generic over any ``devices.rig.Rig``.

    result = await run_episode(rig, controller, task, dt=0.1, max_time_s=120.0,
                               on_step=callback, pace=hook, stop=asyncio.Event())

Each control step: ``rig.read()`` -> the 12 controller inputs (grasper position and jaw
forces from the observation, object and target positions from the task: fixed task
parameters, the rig does not track the object) -> ``controller.step`` -> ``rig.send`` (the
rig clips; the record keeps what was actually sent) -> a ``StepRecord`` -> ``on_step`` (a
plain or async callable) -> ``rig.advance(dt)`` -> ``pace()`` if given (real-time rigs:
wait for the next deadline). ``stop`` (anything with ``is_set()``, e.g. ``asyncio.Event``)
aborts at the next step.

The runner connects the rig if it is not connected; it never closes it (the caller owns
the rig). It calls ``rig.stop()`` whenever the episode ends without reaching phase IX
(timeout, abort, rig error), so the grasper is left safe.

Harm to the object (``sim.deformation``) is judged from the jaw forces the rig reports:
a fragile object whose crush force a jaw exceeds ends the episode as failed, reason
``crushed in phase III (close_grasper) after 9.1 s: jaw 2 pressed 23.4 N, ...`` (the rig
is stopped); a deformable object's permanent dent is reported as ``deformation_mm``. A
controller's ``attempts`` count (``regrasp`` mode) is reported as ``attempts`` (else 1).

A timeout's reason says what the phase still lacked (``sim.shortfall``), e.g. ``timeout
in phase III (close_grasper) after 120.0 s: jaw 3 at 6.1 N of the 15 N grip threshold
(jaws 1, 2 at 16.2, 15.9 N)``.

Success: when the rig knows the object position (simulation), the controller must reach
phase IX (done) with the object released within ``SUCCESS_RADIUS_M`` of the target in x-y
and resting on the platform (centre within ``REST_TOLERANCE_M`` of the target height,
checked after ``settle_s`` of hold); a rig without object knowledge (hardware) succeeds
when the controller reaches done. A ``DeviceError`` raised by the rig (including
``sim.errors.SimulationDiverged``) ends the episode as failed with the error as reason;
other exceptions propagate after ``rig.stop()``.
"""

from __future__ import annotations

import inspect
import math
import time
from collections.abc import Awaitable, Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

from devices.errors import DeviceError
from devices.rig import Command, Observation, Rig
from sim.deformation import ObjectHarm
from sim.phases import DONE_PHASE, roman
from sim.shortfall import controller_thresholds, shortfall

Vec3 = tuple[float, float, float]
SUCCESS_RADIUS_M = 0.01
REST_TOLERANCE_M = 0.003


class MotorOutput(Protocol):
    """Gantry position commands (m) and radial contraction (mm), read-only."""

    @property
    def x_c(self) -> float: ...

    @property
    def y_c(self) -> float: ...

    @property
    def z_c(self) -> float: ...

    @property
    def jaw_c(self) -> float: ...


class EpisodeController(Protocol):
    """What the runner needs of a controller (``controllers.GrasperController`` fits)."""

    def reset(self) -> None: ...

    def step(self, observation: Sequence[float]) -> MotorOutput: ...

    @property
    def phase(self) -> int: ...

    @property
    def phase_name(self) -> str: ...

    @property
    def activities(self) -> dict[str, float]: ...


class TaskPositions(Protocol):
    """The task parameters the controller is fed (``sim.task.TaskSpec`` fits)."""

    @property
    def object_position(self) -> Vec3: ...

    @property
    def target_position(self) -> Vec3: ...


class StopFlag(Protocol):
    def is_set(self) -> bool: ...


@dataclass(frozen=True, slots=True)
class StepRecord:
    """Everything about one control step (the per-step log row)."""

    t: float
    phase: int
    phase_name: str
    inputs: tuple[float, ...]
    """[x_g, y_g, z_g, x_o, y_o, z_o, x_t, y_t, z_t, F1, F2, F3]"""
    activities: dict[str, float]
    motor: tuple[float, float, float, float]
    """Controller output x_c, y_c, z_c (m), Jaw_c (mm)."""
    sent: Command
    jaw_forces: Vec3
    jaw_pressures: Vec3
    muscle_pressure: float
    radial_contraction_mm: float
    object_position: Vec3 | None
    contact_forces: Vec3 | None = None
    """Simulated contact force per jaw, when the rig knows it."""
    proxy_forces: Vec3 | None = None
    """Pressure force proxy per jaw, when the rig computes it beside ``jaw_forces``."""


@dataclass(frozen=True, slots=True)
class PhaseSpan:
    phase: int
    name: str
    start_s: float
    end_s: float

    @property
    def roman(self) -> str:
        return roman(self.phase)

    def to_dict(self) -> dict[str, Any]:
        """``{"phase": 3, "roman": "III", "name": "close_grasper", "start_s", "end_s"}``."""
        return {
            "phase": self.phase,
            "roman": self.roman,
            "name": self.name,
            "start_s": round(self.start_s, 4),
            "end_s": round(self.end_s, 4),
        }


@dataclass(slots=True)
class EpisodeResult:
    success: bool
    reason: str | None
    sim_time_s: float
    wall_time_s: float
    phases: list[PhaseSpan]
    final_object_position: Vec3 | None
    max_jaw_force_n: float
    steps: list[StepRecord] = field(default_factory=list)
    crushed: bool = False
    deformation_mm: float = 0.0
    """Deepest permanent dent left in a plastically deformable object (0 otherwise)."""
    attempts: int = 1
    """Grasp attempts the controller made (``regrasp`` mode: 1 + its retries)."""
    timing_s: dict[str, float] = field(default_factory=dict)
    """Wall time spent in the rig, the controller and record keeping."""

    def summary(self) -> dict[str, Any]:
        """The JSON summary (``grasper sim --json``): everything but the per-step log."""
        return {
            "success": self.success,
            "reason": self.reason,
            "sim_time_s": round(self.sim_time_s, 4),
            "wall_time_s": round(self.wall_time_s, 4),
            "phases": [p.to_dict() for p in self.phases],
            "final_object_position": (
                None
                if self.final_object_position is None
                else [round(v, 6) for v in self.final_object_position]
            ),
            "max_jaw_force_n": round(self.max_jaw_force_n, 4),
            "crushed": self.crushed,
            "deformation_mm": round(self.deformation_mm, 4),
            "attempts": self.attempts,
            "steps": len(self.steps),
        }


async def _maybe_await(value: object) -> None:
    if inspect.isawaitable(value):
        await value


def _placement_failure(obs: Observation, task: TaskPositions) -> str | None:
    """Why a finished episode did not place the object, or ``None`` if it did."""
    if obs.object_position is None:
        return None
    ox, oy, oz = obs.object_position
    tx, ty, tz = task.target_position
    miss = math.hypot(ox - tx, oy - ty)
    if miss > SUCCESS_RADIUS_M:
        return f"object placed {100 * miss:.1f} cm from the target in x-y (limit 1 cm)"
    if abs(oz - tz) > REST_TOLERANCE_M or sum(obs.jaw_forces) >= 0.5:
        return (
            f"object not resting on the platform (centre z = {oz:.4f} m, target z = {tz:.4f} m,"
            f" jaw forces {sum(obs.jaw_forces):.1f} N)"
        )
    return None


async def run_episode(
    rig: Rig,
    controller: EpisodeController,
    task: TaskPositions,
    *,
    dt: float = 0.1,
    max_time_s: float = 120.0,
    on_step: Callable[[StepRecord], object] | None = None,
    pace: Callable[[], Awaitable[None]] | None = None,
    stop: StopFlag | None = None,
    keep_steps: bool = True,
    settle_s: float = 0.5,
) -> EpisodeResult:
    """Run one pick-and-place episode of ``controller`` on ``rig`` (see the module docstring)."""
    wall0 = time.perf_counter()
    timing = {"rig": 0.0, "controller": 0.0, "records": 0.0}
    clock = time.perf_counter
    if not rig.connected:
        await rig.connect()
    controller.reset()
    thresholds = controller_thresholds(controller)
    steps: list[StepRecord] = []
    spans: list[PhaseSpan] = []
    phase_start, phase, name = 0.0, 0, ""
    max_force = 0.0
    reason: str | None = None
    done = False
    harm = ObjectHarm.of(getattr(task, "object", None))
    obj = task.object_position
    tar = task.target_position
    t = 0.0
    obs: Observation | None = None
    try:
        while True:
            if stop is not None and stop.is_set():
                where = f"in phase {roman(phase)} ({name})" if phase else "before the first step"
                reason = f"aborted {where}"
                break
            c0 = clock()
            obs = await rig.read()
            c1 = clock()
            t = obs.t
            forces = obs.jaw_forces
            inputs = (*obs.grasper, *obj, *tar, *forces)
            motor = controller.step(inputs)
            new_phase = controller.phase
            c2 = clock()
            if new_phase != phase:
                if phase:
                    spans.append(PhaseSpan(phase, name, phase_start, t))
                phase, name, phase_start = new_phase, controller.phase_name, t
            max_force = max(max_force, *forces)
            harm.update(forces)
            crush = harm.crush_reason()
            if crush is not None:
                reason = f"crushed in phase {roman(phase)} ({name}) after {t:.1f} s: {crush}"
                break
            if phase == DONE_PHASE:
                done = True
                timing["rig"] += c1 - c0
                timing["controller"] += c2 - c1
                break
            if t >= max_time_s:
                missing = shortfall(phase, obs.grasper, forces, obj, tar, thresholds)
                reason = f"timeout in phase {roman(phase)} ({name}) after {t:.1f} s: {missing}"
                break
            c3 = clock()
            sent = await rig.send(Command(motor.x_c, motor.y_c, motor.z_c, motor.jaw_c))
            c4 = clock()
            record = StepRecord(
                t=t,
                phase=phase,
                phase_name=name,
                inputs=inputs,
                activities=controller.activities,
                motor=(motor.x_c, motor.y_c, motor.z_c, motor.jaw_c),
                sent=sent,
                jaw_forces=forces,
                jaw_pressures=obs.jaw_pressures,
                muscle_pressure=obs.muscle_pressure,
                radial_contraction_mm=obs.radial_contraction_mm,
                object_position=obs.object_position,
                contact_forces=obs.contact_forces,
                proxy_forces=obs.proxy_forces,
            )
            if keep_steps:
                steps.append(record)
            if on_step is not None:
                await _maybe_await(on_step(record))
            c5 = clock()
            await rig.advance(dt)
            c6 = clock()
            timing["rig"] += (c1 - c0) + (c4 - c3) + (c6 - c5)
            timing["controller"] += c2 - c1
            timing["records"] += c5 - c4
            if pace is not None:
                await pace()
    except DeviceError as exc:
        reason = f"{type(exc).__name__}: {exc}"
    except BaseException:
        await rig.stop()
        raise
    if phase:
        spans.append(PhaseSpan(phase, name, phase_start, t))
    final_position: Vec3 | None = obs.object_position if obs is not None else None
    if done:
        try:
            if obs is not None and obs.object_position is not None and settle_s > 0:
                await rig.advance(settle_s)
                obs = await rig.read()
                final_position = obs.object_position
            reason = _placement_failure(obs, task) if obs is not None else None
        except DeviceError as exc:
            reason = f"{type(exc).__name__}: {exc}"
    else:
        await rig.stop()
    return EpisodeResult(
        success=done and reason is None,
        reason=reason,
        sim_time_s=t,
        wall_time_s=time.perf_counter() - wall0,
        phases=spans,
        final_object_position=final_position,
        max_jaw_force_n=max_force,
        steps=steps,
        crushed=harm.crushed_by is not None,
        deformation_mm=harm.deformation_mm,
        attempts=int(getattr(controller, "attempts", 1)),
        timing_s=timing,
    )
