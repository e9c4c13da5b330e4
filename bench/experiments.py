"""Experiment benchmarks: episodes per second per engine and worker count, Ray's overhead
against the local engine, and what storing the episodes costs, in one command.

    .venv/bin/python -m bench.experiments --n 1000      # about 90 min on 2 loaded cores

Every run is a real experiment (``run_experiment`` into a fresh SQLite file) with the
default ranges and grasp settings and a 120 s limit. First the scaling pair: ``local x1``
and ``local x2`` on the same ``--scaling-n`` episodes (seed 1000). Then the engines side
by side: the ``--n`` episodes in blocks of ``--block`` (block b: its own experiment, seed
b), each block run by ``local x2`` and then by ``ray x2``, so that both engines run the
same episodes under the same load (this machine is shared; the load average is printed
per run). A running total follows every block, so a run cut short still compares the
engines on equal work. Each run's wall time includes starting its workers (Ray: its
private local instance, also reported on its own). The storage share is the time spent
in ``ExperimentStore.add_episode`` over the wall time. The cluster projection assumes
what the runs show: episodes are independent, so a cluster of C CPUs runs about
C x (one worker's rate here) x (Ray's efficiency here) episodes a second.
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


def _ratio_line(total: dict[str, dict[str, float]]) -> str:
    local, ray = total["local x2"], total["ray x2"]
    ratio = ray["wall_s"] / local["wall_s"]
    steady = (ray["wall_s"] - ray["startup_s"]) / local["wall_s"]
    return (
        f"after {int(local['episodes'])} episodes each: local x2 {local['wall_s']:.0f} s,"
        f" ray x2 {ray['wall_s']:.0f} s (start-up {ray['startup_s']:.0f} s);"
        f" ray / local {ratio:.3f} (overhead {100 * (ratio - 1):+.1f} %), without Ray's"
        f" start-up {steady:.3f}; writes {100 * local['write_s'] / local['wall_s']:.3f} % /"
        f" {100 * ray['write_s'] / ray['wall_s']:.3f} % of wall"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--n", type=int, default=1000, help="episodes per engine")
    parser.add_argument("--block", type=int, default=250, help="episodes per interleaved block")
    parser.add_argument("--scaling-n", type=int, default=50, help="episodes of the 1 vs 2 pair")
    args = parser.parse_args()
    print(f"{args.n} episodes per engine in blocks of {args.block}, {os.cpu_count()} CPUs,"
          f" started {time.ctime()}")  # fmt: skip
    scaling = ExperimentConfig.from_dict({"episodes": args.scaling_n, "seed": 1000})
    one, two = _run(scaling, "local", 1), _run(scaling, "local", 2)
    for r in (one, two):
        _print_run(r)
    rate1, rate2 = one["episodes"] / one["wall_s"], two["episodes"] / two["wall_s"]
    print(f"scaling local 1 -> 2 workers: {rate1:.3f} -> {rate2:.3f} episodes/s"
          f" = {rate2 / rate1:.2f}x (ideal 2x on 2 idle cores)")  # fmt: skip
    keys = ("wall_s", "episodes", "write_s", "startup_s")
    total = {name: dict.fromkeys(keys, 0.0) for name in ("local x2", "ray x2")}
    for b, first in enumerate(range(0, args.n, args.block)):
        config = ExperimentConfig.from_dict(
            {"episodes": min(args.block, args.n - first), "seed": b}
        )
        for engine in ("local", "ray"):
            r = _run(config, engine, 2)
            _print_run(r)
            for key in keys:
                total[r["name"]][key] += r[key] or 0.0
        print(_ratio_line(total), flush=True)
    ray = total["ray x2"]
    efficiency = total["local x2"]["wall_s"] / (ray["wall_s"] - ray["startup_s"])
    for cpus in CLUSTER_CPUS:
        rate = cpus * rate1 * efficiency
        print(f"projection: {cpus} CPUs x {rate1:.3f} episodes/s x Ray's efficiency"
              f" {efficiency:.2f} = {rate:.1f} episodes/s, 10000 episodes in"
              f" {10000 / rate / 60:.1f} min")  # fmt: skip
    print(f"finished {time.ctime()}")


if __name__ == "__main__":
    main()
