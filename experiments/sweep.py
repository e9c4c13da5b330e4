"""``grasper sim --sweep N``: an experiment's episodes on the local engine, kept in memory.

The same tasks and outcomes as a stored experiment of the same episodes and seed
(``grasper experiment run``), without a database; the summary groups failures by cause.
"""

from __future__ import annotations

import time
from collections import Counter
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

from controllers.grasp_modes import GraspMode
from controllers.versions import DEFAULT_VERSION
from experiments.config import ExperimentConfig
from experiments.grasp_settings import GraspSettings
from experiments.jobs import jobs_for
from experiments.runner import make_engine
from sim.sweep import NO_HARM, Harm

if TYPE_CHECKING:
    from sim.rig import ForceSensing


@dataclass(slots=True)
class SweepResult:
    episodes: list[dict[str, Any]]
    wall_time_s: float
    workers: int
    failures: Counter[str] = field(default_factory=Counter)
    grasp_mode: dict[str, Any] = field(default_factory=lambda: {"name": "original"})
    controller: dict[str, Any] = field(default_factory=lambda: {"name": DEFAULT_VERSION})

    @property
    def success_rate(self) -> float:
        return sum(e["success"] for e in self.episodes) / max(len(self.episodes), 1)

    def summary(self) -> dict[str, Any]:
        n = max(len(self.episodes), 1)
        peaks = [e.get("max_jaw_force_n") or 0.0 for e in self.episodes] or [0.0]
        by_cause: dict[str, list[int]] = {}
        for e in self.episodes:
            if not e["success"]:
                by_cause.setdefault(e["failure_cause"] or "unknown", []).append(e["seed"])
        return {
            "episodes": len(self.episodes),
            "grasp_mode": self.grasp_mode,
            "controller": self.controller,
            "success_rate": self.success_rate,
            "crushed_rate": sum(e.get("crushed", False) for e in self.episodes) / n,
            "peak_grip_force_mean_n": round(sum(peaks) / len(peaks), 3),
            "peak_grip_force_max_n": round(max(peaks), 3),
            "deformation_mean_mm": round(
                sum(e.get("deformation_mm") or 0.0 for e in self.episodes) / n, 4
            ),
            "attempts_mean": round(sum(e.get("grasp_attempts", 1) for e in self.episodes) / n, 3),
            "failure_seeds": by_cause,
            "failures": dict(self.failures.most_common()),
            "wall_time_s": round(self.wall_time_s, 2),
            "workers": self.workers,
            "mean_sim_time_s": round(sum(e.get("sim_time_s") or 0.0 for e in self.episodes) / n, 2),
            "failed_seeds": [e["seed"] for e in self.episodes if not e["success"]],
        }


def run_sweep(
    n: int,
    seed: int = 0,
    workers: int = 2,
    grasp_mode: GraspMode | None = None,
    harm: Harm = NO_HARM,
    force_sensing: ForceSensing = "contact",
    controller: str = DEFAULT_VERSION,
) -> SweepResult:
    """Run ``n`` random episodes on ``workers`` local processes in ``grasp_mode``, every
    object made fragile or deformable by ``harm``, the controller version ``controller``
    reading the jaw forces ``force_sensing`` gives; episodes in index order.
    ``InvalidExperiment`` (before anything runs) if the controller cannot be found."""
    crush, yield_force = harm
    grasp = GraspSettings(
        mode=GraspMode() if grasp_mode is None else grasp_mode,
        force_sensing=force_sensing,
        crush_force_n=crush if isinstance(crush, tuple) or crush is None else (crush, crush),
        yield_force_n=yield_force,
        controller=controller,
    ).pinned()
    config = replace(ExperimentConfig.from_dict({"episodes": n, "seed": seed}), grasp=grasp)
    engine = make_engine("local", workers)
    records: list[dict[str, Any]] = []
    start = time.perf_counter()
    engine.run(jobs_for(config), records.append, lambda: False)
    records.sort(key=lambda r: r["index"])
    mode = {"name": "original"} if grasp_mode is None else grasp_mode.to_dict()
    wall = time.perf_counter() - start
    result = SweepResult(
        records, wall, workers, grasp_mode=mode, controller=grasp.controller_dict()
    )
    for r in records:
        if not r["success"]:
            result.failures[r["failure_cause"] or "unknown"] += 1
    return result
