"""Randomised episode sweeps (``grasper sim --sweep N``), spread over worker processes.

Episode ``i`` of a sweep with seed ``s`` draws its task from ``random_task(seed_i)``, where
``seed_i`` comes from ``numpy.random.SeedSequence(s).spawn``: the same ``(N, s)`` always
gives the same tasks and, the simulation being deterministic, the same outcomes. A task:

- shape uniformly among box, cylinder, sphere; size uniform within the graspable range of
  ``sim.geometry`` (1 mm inside each limit); mass 50-1000 g; friction 0.5-1.0;
- the platform surface at z in [-0.40, -0.30] m; the object on it, or (two times in
  three) on a pedestal of 0-2.5 cm; object and target anywhere on the bed, the target at
  least a grasper's width from a pedestal;
- the grasper starting anywhere over the bed, 0-1 cm above the object's hover height.

Each worker process owns its PyBullet clients and loads the controller once.
"""

from __future__ import annotations

import math
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from functools import partial
from multiprocessing import get_context
from typing import Any

import numpy as np

from sim.geometry import DEFAULT_GEOMETRY, DEFAULT_RANGE, HOVER_HEIGHT_M
from sim.objects import ObjectSpec, Shape
from sim.rig import ForceSensing
from sim.task import TaskSpec

BED_HALF_M = 0.255


def _random_object(rng: np.random.Generator) -> ObjectSpec:
    g = DEFAULT_RANGE
    shape: Shape = ("box", "cylinder", "sphere")[int(rng.integers(3))]
    lo_w, hi_w = 2 * g.min_inradius_mm + 1.0, 2 * g.max_circumradius_mm - 1.0
    lo_h, hi_h = g.min_height_mm + 1.0, g.max_height_mm - 1.0
    mass, friction = float(rng.uniform(0.05, 1.0)), float(rng.uniform(0.5, 1.0))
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


def random_task(seed: int) -> TaskSpec:
    """A valid random task (see the module docstring for the distributions)."""
    rng = np.random.default_rng(seed)
    obj = _random_object(rng)
    r = obj.circumradius_xy
    half = obj.height / 2
    platform = float(rng.uniform(-0.40, -0.30))
    pedestal = 0.0 if rng.random() < 1 / 3 else float(rng.uniform(0.0, 0.025))
    reach = BED_HALF_M - r - 0.005
    clearance = r + DEFAULT_GEOMETRY.muscle_radius_mm / 1000 + 0.01
    ox, oy = (float(v) for v in rng.uniform(-reach, reach, size=2))
    while True:
        tx, ty = (float(v) for v in rng.uniform(-reach, reach, size=2))
        if max(abs(tx - ox), abs(ty - oy)) >= clearance:
            break
    oz = platform + pedestal + half
    sx, sy = (float(v) for v in rng.uniform(-0.2, 0.2, size=2))
    sz = oz + HOVER_HEIGHT_M + float(rng.uniform(0.0, 0.01))
    task = TaskSpec(
        object=obj,
        object_position=(ox, oy, oz),
        target_position=(tx, ty, platform + half),
        start_position=(sx, sy, sz),
        seed=seed,
    )
    task.validate()
    return task


_CONTROLLER: Any = None


def run_task_episode(
    task: TaskSpec, max_time_s: float = 120.0, force_sensing: ForceSensing = "contact"
) -> dict[str, Any]:
    """One episode of ``task`` with the shipped controller; returns its JSON summary."""
    import asyncio

    from controllers import GrasperController
    from sim.episode import run_episode
    from sim.rig import SimRig

    global _CONTROLLER
    if _CONTROLLER is None:
        _CONTROLLER = GrasperController.load()

    async def episode() -> dict[str, Any]:
        rig = SimRig(task, force_sensing=force_sensing)
        try:
            result = await run_episode(rig, _CONTROLLER, task, max_time_s=max_time_s,
                                       keep_steps=False)  # fmt: skip
        finally:
            await rig.close()
        return result.summary()

    return asyncio.run(episode())


def _run_seed(seed: int, force_sensing: ForceSensing = "contact") -> dict[str, Any]:
    task = random_task(seed)
    summary = run_task_episode(task, force_sensing=force_sensing)
    summary["seed"] = seed
    summary["task"] = task.to_dict()
    return summary


@dataclass(slots=True)
class SweepResult:
    episodes: list[dict[str, Any]]
    wall_time_s: float
    workers: int
    failures: Counter[str] = field(default_factory=Counter)

    @property
    def success_rate(self) -> float:
        return sum(e["success"] for e in self.episodes) / max(len(self.episodes), 1)

    def summary(self) -> dict[str, Any]:
        return {
            "episodes": len(self.episodes),
            "success_rate": self.success_rate,
            "failures": dict(self.failures.most_common()),
            "wall_time_s": round(self.wall_time_s, 2),
            "workers": self.workers,
            "mean_sim_time_s": round(
                sum(e["sim_time_s"] for e in self.episodes) / max(len(self.episodes), 1), 2
            ),
            "failed_seeds": [e["seed"] for e in self.episodes if not e["success"]],
        }


def _failure_kind(reason: str) -> str:
    """Group reasons: drop the numbers so that equal causes count together."""
    return "".join(ch for ch in reason.split(" after ")[0] if not ch.isdigit()).replace(".", "")


def run_sweep(
    n: int, seed: int = 0, workers: int = 2, force_sensing: ForceSensing = "contact"
) -> SweepResult:
    """Run ``n`` random episodes on ``workers`` processes (1: in this process)."""
    run = partial(_run_seed, force_sensing=force_sensing)
    seeds = [int(s.generate_state(1)[0]) for s in np.random.SeedSequence(seed).spawn(n)]
    start = time.perf_counter()
    if workers <= 1:
        episodes = [run(s) for s in seeds]
    else:
        with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn")) as pool:
            episodes = list(pool.map(run, seeds, chunksize=max(1, n // (4 * workers))))
    result = SweepResult(episodes, time.perf_counter() - start, max(workers, 1))
    for e in episodes:
        if not e["success"]:
            result.failures[_failure_kind(e["reason"] or "unknown")] += 1
    return result
