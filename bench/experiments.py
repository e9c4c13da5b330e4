"""Experiment benchmarks: episodes per second per engine and worker count, Ray's overhead,
and what storing the episodes costs.

    .venv/bin/python -m bench.experiments --n 16           # about 5 minutes on 2 cores

Every run executes the same episodes (seed 0, default ranges, 120 s limit), so the runs
differ only in how they are executed. ``local x1`` / ``local x2`` / ``ray x2`` run through
the engine alone (records kept in memory); Ray's wall time includes starting and stopping
its private local instance, reported on its own as ``ray startup``. ``stored`` runs
``local x2`` through ``run_experiment`` into a fresh SQLite file; its storage share is the
time spent in ``ExperimentStore.add_episode`` over the wall time.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path
from typing import Any

from experiments import ExperimentConfig, ExperimentStore, create_experiment, make_engine
from experiments.jobs import jobs_for
from experiments.runner import run_experiment


def _engine_run(config: ExperimentConfig, engine_name: str, workers: int) -> dict[str, Any]:
    engine = make_engine(engine_name, workers)
    records: list[dict[str, Any]] = []
    first: list[float] = []

    def keep(record: dict[str, Any]) -> None:
        if not first:
            first.append(time.perf_counter())
        records.append(record)

    start = time.perf_counter()
    engine.run(jobs_for(config), keep, lambda: False)
    wall = time.perf_counter() - start
    return {"wall_s": wall, "first_s": first[0] - start, "episodes": len(records)}


class _TimedStore(ExperimentStore):
    """The real store, timing each episode write."""

    write_s = 0.0

    def add_episode(self, experiment_id: int, idx: int, record: dict[str, Any]) -> None:
        t0 = time.perf_counter()
        super().add_episode(experiment_id, idx, record)
        self.write_s += time.perf_counter() - t0


def _stored_run(config: ExperimentConfig, workers: int) -> dict[str, Any]:
    with tempfile.TemporaryDirectory() as tmp:
        store = _TimedStore(Path(tmp) / "bench.sqlite")
        engine = make_engine("local", workers)
        experiment_id = create_experiment(store, config, engine)
        start = time.perf_counter()
        row = run_experiment(store, experiment_id, engine)
        wall = time.perf_counter() - start
        store.close()
    return {"wall_s": wall, "episodes": row.done, "write_s": store.write_s}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--n", type=int, default=16, help="episodes per run")
    args = parser.parse_args()
    config = ExperimentConfig.from_dict({"episodes": args.n, "seed": 0})
    runs = {
        "local x1": _engine_run(config, "local", 1),
        "local x2": _engine_run(config, "local", 2),
        "ray x2": _engine_run(config, "ray", 2),
    }
    stored = _stored_run(config, 2)
    for name, r in runs.items():
        rate = r["episodes"] / r["wall_s"]
        print(f"{name:9} {r['episodes']} episodes in {r['wall_s']:6.1f} s = {rate:.3f}"
              f" episodes/s (first after {r['first_s']:.1f} s)")  # fmt: skip
    local1, local2, ray2 = (runs[k]["wall_s"] for k in ("local x1", "local x2", "ray x2"))
    print(f"scaling 1 -> 2 local workers: {local1 / local2:.2f}x")
    ray_startup = runs["ray x2"]["first_s"] - runs["local x2"]["first_s"]
    print(f"ray x2 vs local x2 wall: {ray2 / local2:.3f} (ray startup about {ray_startup:.1f} s)")
    print(f"ray x2 vs local x2 without the startup: {(ray2 - ray_startup) / local2:.3f}")
    print(f"stored    {stored['episodes']} episodes in {stored['wall_s']:6.1f} s,"
          f" vs unstored {stored['wall_s'] / local2:.3f}; episode writes"
          f" {1000 * stored['write_s'] / stored['episodes']:.2f} ms each ="
          f" {100 * stored['write_s'] / stored['wall_s']:.3f} % of the wall time")  # fmt: skip


if __name__ == "__main__":
    main()
