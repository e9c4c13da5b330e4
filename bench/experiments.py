"""Experiment benchmarks: episodes per second per engine and worker count, Ray's overhead
against the local engine, and what storing the episodes costs, in one command.

    .venv/bin/python -m bench.experiments --n 1000      # 30-40 min on 2 loaded cores

Every run is a real experiment (``run_experiment`` into a fresh SQLite file) of the same
episodes (seed 0, default ranges and grasp settings, 120 s limit), so the runs differ
only in how they are executed. ``local x2`` and ``ray x2`` run back to back (in
``--order``), then ``local x1``; the load average of this machine is printed before and
after each, as other work on it slows the runs. Ray's wall time includes starting and
stopping its private local instance; its start-up is also reported on its own. The
storage share is the time spent in ``ExperimentStore.add_episode`` over the wall time.
The cluster projection assumes what the two runs show: episodes are independent, so a
cluster runs about (CPUs x one worker's rate x Ray's efficiency here) episodes a second.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path
from typing import Any

from experiments import ExperimentConfig, ExperimentStore, create_experiment, make_engine
from experiments.runner import run_experiment

CLUSTER_CPUS = (16, 64, 256)


class _TimedStore(ExperimentStore):
    """The real store, timing each episode write."""

    write_s = 0.0

    def add_episode(self, experiment_id: int, idx: int, record: dict[str, Any]) -> None:
        t0 = time.perf_counter()
        super().add_episode(experiment_id, idx, record)
        self.write_s += time.perf_counter() - t0


def _load() -> str:
    return "/".join(f"{v:.1f}" for v in os.getloadavg())


def _run(config: ExperimentConfig, engine_name: str, workers: int) -> dict[str, Any]:
    """One stored experiment; wall time, episodes, write time, start-up and load."""
    load_before = _load()
    with tempfile.TemporaryDirectory() as tmp:
        store = _TimedStore(Path(tmp) / "bench.sqlite")
        engine = make_engine(engine_name, workers)
        experiment_id = create_experiment(store, config, engine)
        start = time.perf_counter()
        row = run_experiment(store, experiment_id, engine)
        wall = time.perf_counter() - start
        store.close()
    return {
        "name": f"{engine_name} x{workers}",
        "wall_s": wall,
        "episodes": row.done,
        "successes": row.successes,
        "write_s": store.write_s,
        "startup_s": getattr(engine, "startup_s", None),
        "load": f"{load_before} -> {_load()}",
    }


def _print_run(r: dict[str, Any]) -> None:
    startup = "" if r["startup_s"] is None else f", start-up {r['startup_s']:.1f} s"
    print(
        f"{r['name']:9} {r['episodes']} episodes ({r['successes']} placed) in"
        f" {r['wall_s']:7.1f} s = {r['episodes'] / r['wall_s']:.3f} episodes/s{startup};"
        f" writes {1000 * r['write_s'] / max(r['episodes'], 1):.2f} ms each ="
        f" {100 * r['write_s'] / r['wall_s']:.3f} % of wall; load (1/5/15 min) {r['load']}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--n", type=int, default=1000, help="episodes per run")
    parser.add_argument(
        "--order", choices=("local-first", "ray-first"), default="local-first",
        help="which of local x2 / ray x2 runs first",
    )  # fmt: skip
    parser.add_argument("--skip-single", action="store_true", help="leave out local x1")
    args = parser.parse_args()
    config = ExperimentConfig.from_dict({"episodes": args.n, "seed": 0})
    pair = [("local", 2), ("ray", 2)]
    if args.order == "ray-first":
        pair.reverse()
    print(f"{args.n} episodes per run, {os.cpu_count()} CPUs, started {time.ctime()}")
    runs: dict[str, dict[str, Any]] = {}
    for name, workers in [*pair, *([] if args.skip_single else [("local", 1)])]:
        r = _run(config, name, workers)
        runs[r["name"]] = r
        _print_run(r)
    local2, ray2 = runs["local x2"], runs["ray x2"]
    ratio = ray2["wall_s"] / local2["wall_s"]
    steady = (ray2["wall_s"] - (ray2["startup_s"] or 0.0)) / local2["wall_s"]
    print(f"ray x2 / local x2 wall: {ratio:.3f} (overhead {100 * (ratio - 1):+.1f} %);"
          f" without Ray's start-up {steady:.3f} ({100 * (steady - 1):+.1f} %)")  # fmt: skip
    if "local x1" in runs:
        rate1 = runs["local x1"]["episodes"] / runs["local x1"]["wall_s"]
        rate2 = local2["episodes"] / local2["wall_s"]
        print(f"scaling local 1 -> 2 workers: {rate1:.3f} -> {rate2:.3f} episodes/s"
              f" = {rate2 / rate1:.2f}x (ideal 2x on 2 idle cores)")  # fmt: skip
        for cpus in CLUSTER_CPUS:
            print(f"projection: {cpus} CPUs at one worker's rate here x Ray's efficiency"
                  f" {1 / steady:.2f}: {cpus * rate1 / steady:.1f} episodes/s,"
                  f" 10000 episodes in {10000 * steady / (cpus * rate1) / 60:.1f} min")  # fmt: skip
    print(f"finished {time.ctime()}")


if __name__ == "__main__":
    main()
