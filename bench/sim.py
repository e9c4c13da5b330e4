"""Simulation benchmarks: the paper's cube episode and the 100-episode sweep.

    .venv/bin/python -m bench.sim            # both (the sweep takes about a minute)
    .venv/bin/python -m bench.sim --quick    # the cube episode only

The episode is the full closed loop on one core: PyBullet physics with the jaw and muscle
models, the SNS controller, the per-step records and the CSV log. Its real-time factor is
sim time / wall time (median of the repeats); the split comes from the runner's timers
(``EpisodeResult.timing_s``) plus the CSV write.
"""

from __future__ import annotations

import argparse
import asyncio
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any


def _episode(controller: Any) -> dict[str, float]:
    from sim.episode import run_episode
    from sim.episode_log import write_csv
    from sim.rig import SimRig
    from sim.task import TaskSpec

    async def run() -> Any:
        rig = SimRig(TaskSpec())
        try:
            return await run_episode(rig, controller, rig.task)
        finally:
            await rig.close()

    start = time.perf_counter()
    result = asyncio.run(run())
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        write_csv(result.steps, Path(tmp) / "log.csv")
        csv_s = time.perf_counter() - t0
    wall = time.perf_counter() - start
    if not result.success:
        raise RuntimeError(f"benchmark episode failed: {result.reason}")
    return {
        "sim_s": result.sim_time_s,
        "wall_s": wall,
        "rig_s": result.timing_s["rig"],
        "controller_s": result.timing_s["controller"],
        "logging_s": result.timing_s["records"] + csv_s,
    }


def bench_episode(repeats: int = 7) -> dict[str, float]:
    from controllers import GrasperController

    controller = GrasperController.load()
    _episode(controller)
    runs = [_episode(controller) for _ in range(repeats)]
    med = {key: statistics.median(r[key] for r in runs) for key in runs[0]}
    med["realtime_factor"] = statistics.median(r["sim_s"] / r["wall_s"] for r in runs)
    med["physics_only_factor"] = statistics.median(r["sim_s"] / r["rig_s"] for r in runs)
    return med


def bench_sweep(n: int = 100, workers: int = 2) -> dict[str, Any]:
    from experiments.sweep import run_sweep

    return run_sweep(n, seed=0, workers=workers).summary()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="skip the 100-episode sweep")
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    e = bench_episode(args.repeats)
    total = e["wall_s"]
    print(f"cube episode: {e['sim_s']:.1f} s sim in {total:.3f} s wall (median of {args.repeats})")
    print(f"  real-time factor {e['realtime_factor']:.1f}x"
          f" (rig/physics alone {e['physics_only_factor']:.1f}x)")  # fmt: skip
    for key in ("rig_s", "controller_s", "logging_s"):
        print(f"  {key[:-2]:<10} {e[key]:.3f} s  ({100 * e[key] / total:.1f} %)")
    if not args.quick:
        s = bench_sweep()
        print(f"sweep: {s['episodes']} episodes on {s['workers']} workers in"
              f" {s['wall_time_s']:.1f} s, success {100 * s['success_rate']:.0f} %,"
              f" failures {s['failures']}")  # fmt: skip


if __name__ == "__main__":
    main()
