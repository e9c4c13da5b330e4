"""``grasper sim --sweep N``: an experiment's episodes on the local engine, kept in memory.

The same tasks and outcomes as a stored experiment of the same episodes and seed
(``grasper experiment run``), without a database; the summary groups failures by cause.
"""

from __future__ import annotations

import time
from collections import Counter
from dataclasses import dataclass, field
from typing import Any

from experiments.config import ExperimentConfig
from experiments.jobs import jobs_for
from experiments.runner import make_engine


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
        n = max(len(self.episodes), 1)
        return {
            "episodes": len(self.episodes),
            "success_rate": self.success_rate,
            "failures": dict(self.failures.most_common()),
            "wall_time_s": round(self.wall_time_s, 2),
            "workers": self.workers,
            "mean_sim_time_s": round(sum(e.get("sim_time_s") or 0.0 for e in self.episodes) / n, 2),
            "failed_seeds": [e["seed"] for e in self.episodes if not e["success"]],
        }


def run_sweep(n: int, seed: int = 0, workers: int = 2) -> SweepResult:
    """Run ``n`` random episodes on ``workers`` local processes; episodes in index order."""
    config = ExperimentConfig.from_dict({"episodes": n, "seed": seed})
    engine = make_engine("local", workers)
    records: list[dict[str, Any]] = []
    start = time.perf_counter()
    engine.run(jobs_for(config), records.append, lambda: False)
    records.sort(key=lambda r: r["index"])
    result = SweepResult(records, time.perf_counter() - start, workers)
    for r in records:
        if not r["success"]:
            result.failures[r["failure_cause"] or "unknown"] += 1
    return result
