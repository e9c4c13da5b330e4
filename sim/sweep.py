"""Randomised episodes: the task of a seed, and one episode of it as a plain record.

Episode ``i`` of a sweep with seed ``s`` draws its task from ``random_task(seed_i)``, where
``seed_i`` comes from ``numpy.random.SeedSequence(s).spawn`` (``episode_seeds``): the same
``(N, s)`` always gives the same tasks and, the simulation being deterministic, the same
outcomes, whichever process runs them. A task, with the default ``SweepRanges``:

- shape uniformly among box, cylinder, sphere; size uniform within the graspable range of
  ``sim.geometry`` (1 mm inside each limit); mass 50-1000 g; friction 0.5-1.0;
- the platform surface at z in [-0.40, -0.30] m; the object on it, or (two times in
  three) on a pedestal of 0-2.5 cm; object and target anywhere on the bed, the target at
  least a grasper's width from a pedestal;
- the grasper starting anywhere over the bed, 0-1 cm above the object's hover height.

``run_seed_episode`` is what every engine's worker runs: it loads the controller once per
process and returns a JSON-ready record (``episode_record``).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from sim.episode import StepRecord, StopFlag
from sim.geometry import DEFAULT_GEOMETRY, DEFAULT_RANGE, HOVER_HEIGHT_M
from sim.objects import ObjectSpec, Shape
from sim.task import TaskSpec

if TYPE_CHECKING:
    from controllers.grasp_modes import GraspMode
    from sim.rig import ForceSensing

BED_HALF_M = 0.255
START_RISE_M = 0.01
"""The start lies up to this far above the object's hover height."""
Span = tuple[float, float]
Harm = tuple[float | Span | None, float | None]
"""(crush force, yield force) of every object of a sweep, N; None: not fragile / rigid. A
crush force given as a span (lo, hi) is drawn per task, with a mass friction can hold."""
NO_HARM: Harm = (None, None)
FRAGILE_CRUSH_N: Span = (5.0, 20.0)
"""The crush forces of ``grasper sim --sweep N --fragile``."""
GRAVITY_M_S2 = 9.81


@dataclass(frozen=True, slots=True)
class SweepRanges:
    """The random ranges of a sweep (``experiments.config`` checks them against the rig)."""

    mass_kg: Span = (0.05, 1.0)
    friction: Span = (0.5, 1.0)
    platform_z_m: Span = (-0.40, -0.30)
    pedestal_m: Span = (0.0, 0.025)
    shapes: tuple[Shape, ...] = ("box", "cylinder", "sphere")

    def to_dict(self) -> dict[str, Any]:
        return {k: list(v) for k, v in asdict(self).items()}


DEFAULT_RANGES = SweepRanges()


def episode_seeds(seed: int, n: int) -> list[int]:
    """The task seed of each of the ``n`` episodes of a sweep seeded ``seed``.

    31 bits, so that any episode replays as a trial (whose seed is a signed 32-bit int).
    """
    return [int(s.generate_state(1)[0]) >> 1 for s in np.random.SeedSequence(seed).spawn(n)]


def _random_object(rng: np.random.Generator, ranges: SweepRanges) -> ObjectSpec:
    g = DEFAULT_RANGE
    shape = ranges.shapes[int(rng.integers(len(ranges.shapes)))]
    lo_w, hi_w = 2 * g.min_inradius_mm + 1.0, 2 * g.max_circumradius_mm - 1.0
    lo_h, hi_h = g.min_height_mm + 1.0, g.max_height_mm - 1.0
    mass, friction = float(rng.uniform(*ranges.mass_kg)), float(rng.uniform(*ranges.friction))
    if shape == "sphere":
        d = float(rng.uniform(max(lo_w, lo_h), min(hi_w, hi_h))) / 1000
        return ObjectSpec("sphere", (d, d, d), mass, friction)
    height = float(rng.uniform(lo_h, hi_h)) / 1000
    if shape == "cylinder":
        d = float(rng.uniform(lo_w, hi_w)) / 1000
        return ObjectSpec("cylinder", (d, d, height), mass, friction)
    while True:
        x, y = (float(v) for v in rng.uniform(lo_w, hi_w, size=2))
        if math.hypot(x, y) / 2 <= g.max_circumradius_mm - 1.0:
            return ObjectSpec("box", (x / 1000, y / 1000, height), mass, friction)


def random_task(
    seed: int,
    ranges: SweepRanges = DEFAULT_RANGES,
    *,
    pneumatics: bool = True,
    harm: Harm = NO_HARM,
) -> TaskSpec:
    """A valid random task (see the module docstring for the distributions), its object
    made fragile or deformable by ``harm`` = (crush force, yield force) if given (the
    draws stay the same)."""
    rng = np.random.default_rng(seed)
    crush, yield_ = harm
    obj = _random_object(rng, ranges)
    if isinstance(crush, tuple):
        obj = fragile_object(obj, crush, np.random.default_rng([seed, 1]), ranges)
    else:
        obj = replace(obj, crush_force_n=crush)
    obj = replace(obj, yield_force_n=yield_)
    r = obj.circumradius_xy
    half = obj.height / 2
    platform = float(rng.uniform(*ranges.platform_z_m))
    pedestal = 0.0 if rng.random() < 1 / 3 else float(rng.uniform(*ranges.pedestal_m))
    reach = BED_HALF_M - r - 0.005
    clearance = r + DEFAULT_GEOMETRY.muscle_radius_mm / 1000 + 0.01
    ox, oy = (float(v) for v in rng.uniform(-reach, reach, size=2))
    while True:
        tx, ty = (float(v) for v in rng.uniform(-reach, reach, size=2))
        if max(abs(tx - ox), abs(ty - oy)) >= clearance:
            break
    oz = platform + pedestal + half
    sx, sy = (float(v) for v in rng.uniform(-0.2, 0.2, size=2))
    sz = oz + HOVER_HEIGHT_M + float(rng.uniform(0.0, START_RISE_M))
    task = TaskSpec(
        object=obj,
        object_position=(ox, oy, oz),
        target_position=(tx, ty, platform + half),
        start_position=(sx, sy, sz),
        seed=seed,
        pneumatics=pneumatics,
    )
    task.validate()
    return task


def holdable_mass_kg(crush_force_n: float, friction: float) -> float:
    """The heaviest mass friction holds under a crush force: m g <= mu F_crush.

    Three jaws pressing F each hold m g <= 3 mu F (the friction cone of each contact, the
    normals horizontal), so such an object is held at a third of its crush force; and
    pushing it across the platform (friction mu m g <= mu^2 F_crush) takes less than it.
    """
    return friction * crush_force_n / GRAVITY_M_S2


def fragile_object(
    obj: ObjectSpec, crush_n: Span, rng: np.random.Generator, ranges: SweepRanges
) -> ObjectSpec:
    """``obj`` made fragile: a crush force uniform on ``crush_n``, the mass redrawn at the
    same place of its range but capped to what friction holds (``holdable_mass_kg``)."""
    crush = float(rng.uniform(*crush_n))
    lo, hi = ranges.mass_kg
    top = max(lo, min(hi, holdable_mass_kg(crush, obj.friction)))
    share = (obj.mass_kg - lo) / (hi - lo) if hi > lo else 0.0
    return replace(obj, crush_force_n=crush, mass_kg=lo + share * (top - lo))


def failure_cause(reason: str) -> str:
    """Group reasons: drop the numbers so that equal causes count together."""
    return "".join(ch for ch in reason.split(" after ")[0] if not ch.isdigit()).replace(".", "")


class _PeakForces:
    """Per-jaw peak force over an episode, fed by the runner's ``on_step``."""

    def __init__(self) -> None:
        self.peaks = [0.0, 0.0, 0.0]

    def __call__(self, step: StepRecord) -> None:
        self.peaks = [max(p, f) for p, f in zip(self.peaks, step.jaw_forces, strict=True)]


_CONTROLLERS: dict[Any, Any] = {}
"""The controller of each (version, grasp mode), loaded once per worker process."""


def run_seed_episode(
    seed: int,
    ranges: SweepRanges = DEFAULT_RANGES,
    *,
    pneumatics: bool = True,
    max_time_s: float = 120.0,
    stop: StopFlag | None = None,
    grasp_mode: GraspMode | None = None,
    harm: Harm = NO_HARM,
    force_sensing: ForceSensing = "contact",
    controller_version: str | None = None,
) -> dict[str, Any]:
    """One episode of ``random_task(seed)`` with the controller ``controller_version``
    (default: the shipped one) in ``grasp_mode`` (default ``original``), reading the jaw
    forces ``force_sensing`` gives, as a record.

    The record: ``seed, task, outcome`` (``success``, ``failure`` or ``aborted``),
    ``success, reason, failure_cause, sim_time_s, wall_time_s, max_jaw_force_n,
    peak_forces_n, crushed, deformation_mm, grasp_attempts`` (the controller's, not the
    engine's ``attempts``) ``, final_object_position, calibration`` (the sim's profile ids),
    ``controller_sha256``.
    """
    import asyncio

    from controllers import GrasperController
    from sim.episode import run_episode
    from sim.rig import SimRig

    key = (controller_version, grasp_mode)
    if key not in _CONTROLLERS:
        _CONTROLLERS[key] = GrasperController.load(controller_version, grasp_mode=grasp_mode)
    controller = _CONTROLLERS[key]
    task = random_task(seed, ranges, pneumatics=pneumatics, harm=harm)
    peaks = _PeakForces()

    async def episode() -> dict[str, Any]:
        rig = SimRig(task, force_sensing=force_sensing)
        try:
            result = await run_episode(rig, controller, task, max_time_s=max_time_s,
                                       keep_steps=False, on_step=peaks, stop=stop)  # fmt: skip
            scene = rig.scene
            calibration = {"jaw": scene.jaw.profile_id, "muscle": scene.muscle_cal.profile_id}
        finally:
            await rig.close()
        summary = result.summary()
        aborted = stop is not None and stop.is_set() and not result.success
        outcome = "success" if result.success else "aborted" if aborted else "failure"
        reason = summary["reason"]
        return {
            "seed": seed,
            "task": task.to_dict(),
            "outcome": outcome,
            "success": result.success,
            "reason": reason,
            "failure_cause": None if result.success else failure_cause(reason or "unknown"),
            "sim_time_s": summary["sim_time_s"],
            "wall_time_s": summary["wall_time_s"],
            "max_jaw_force_n": summary["max_jaw_force_n"],
            "peak_forces_n": [round(p, 4) for p in peaks.peaks],
            "crushed": summary["crushed"],
            "deformation_mm": summary["deformation_mm"],
            "grasp_attempts": summary["attempts"],
            "final_object_position": summary["final_object_position"],
            "calibration": calibration,
            "controller_sha256": controller.weights_sha256,
        }

    return asyncio.run(episode())
