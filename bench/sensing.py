"""Force sensing side by side: the simulated contact force against the hardware's proxy.

    .venv/bin/python -m bench.sensing                 # 100 random tasks, both options
    .venv/bin/python -m bench.sensing --n 20 --seed 3

Both options run the same randomised sweep (``experiments.sweep.run_sweep``, same seed, so the
same tasks): ``contact`` feeds the controller the simulated contact force, ``proxy`` the
pressure proxy of the simulated cavity pressure, as the hardware rig does. The table
gives the success rate and, over the episodes that succeeded under both, the median
duration of each phase and of the whole task, and the paired ratio proxy / contact.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
from pathlib import Path
from typing import Any

ROMAN = ("I", "II", "III", "IV", "V", "VI", "VII", "VIII")


def _durations(episode: dict[str, Any]) -> dict[str, float]:
    """Seconds per phase (0 for a phase the task skipped, e.g. I when it starts near the object)."""
    spans = {p["phase"]: p["end_s"] - p["start_s"] for p in episode["phases"]}
    return {**{r: spans.get(r, 0.0) for r in ROMAN}, "total": episode["sim_time_s"]}


def compare(n: int, seed: int, workers: int) -> dict[str, Any]:
    from experiments.sweep import run_sweep

    runs = {mode: run_sweep(n, seed=seed, workers=workers, force_sensing=mode)
            for mode in ("contact", "proxy")}  # fmt: skip
    contact, proxy = runs["contact"].episodes, runs["proxy"].episodes
    both = [(c, p) for c, p in zip(contact, proxy, strict=True) if c["success"] and p["success"]]
    rows = []
    for key in (*ROMAN, "total"):
        pairs = [(_durations(c)[key], _durations(p)[key]) for c, p in both]
        rows.append({
            "phase": key,
            "contact_s": statistics.median(c for c, _ in pairs),
            "proxy_s": statistics.median(p for _, p in pairs),
            "ratio": statistics.median([p / c for c, p in pairs if c > 0] or [math.nan]),
        })  # fmt: skip
    return {
        "episodes": n,
        "seed": seed,
        "success_rate": {mode: run.success_rate for mode, run in runs.items()},
        "failures": {mode: dict(run.failures) for mode, run in runs.items()},
        "wall_time_s": {mode: round(run.wall_time_s, 1) for mode, run in runs.items()},
        "paired": len(both),
        "phases": rows,
        "raw": {mode: run.episodes for mode, run in runs.items()},
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=100, help="random tasks per option")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--json", type=Path, help="also write every episode's summary here")
    args = parser.parse_args()
    out = compare(args.n, args.seed, args.workers)
    if args.json:
        args.json.write_text(json.dumps(out, indent=1))
    rate = out["success_rate"]
    print(f"{out['episodes']} tasks, seed {out['seed']}: success contact"
          f" {100 * rate['contact']:.0f} %, proxy {100 * rate['proxy']:.0f} %;"
          f" wall {out['wall_time_s']}; failures {out['failures']}")  # fmt: skip
    print(f"median phase durations over the {out['paired']} tasks both solved:")
    print("| phase | contact | proxy | proxy / contact (paired median) |")
    print("| --- | --- | --- | --- |")
    for row in out["phases"]:
        print(f"| {row['phase']} | {row['contact_s']:.1f} s | {row['proxy_s']:.1f} s"
              f" | {row['ratio']:.2f} |")  # fmt: skip


if __name__ == "__main__":
    main()
