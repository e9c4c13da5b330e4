"""Robustness to sensor noise: success against noise level, SNS against a feed-forward baseline.

    .venv/bin/python -m bench.noise --episodes 60 --records docs/noise.jsonl --plot docs/noise.png
    .venv/bin/python -m bench.noise --episodes 2 --levels none gauss-4 --workers 1   # a quick look

Every controller runs the same randomised tasks (the first ``--episodes`` of sweep seed 0)
at every level, the rig's observations passed through ``sim.noise.NoisyRig`` seeded by the
task, so all controllers see the same noise on the same task. Controllers: the hand-derived
SNS (``grasper``), the shipped trained SNS (``grasper-trained``, or ``--trained FILE``) and
``reference``, the specification run without neurons (``controllers.reference_controller``:
exact thresholds, no motor time constant). Each finished episode is appended to the
``--records`` file (JSON lines) as it arrives, and a rerun skips the episodes already there,
so an interrupted run resumes; the table (Wilson 95 % intervals) and the plot are drawn from
the records. ``--report-only`` draws them without running anything.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import sys
import time
from pathlib import Path
from typing import Any

from bench.noise_report import plot, table
from bench.training_sweeps import REFERENCE, Episode, run_one
from sim.noise import SensorNoise
from sim.sweep import episode_seeds

LEVELS: dict[str, dict[str, float]] = {
    "none": {},
    "gauss-1": {"position_mm": 1.0, "force_n": 1.0, "dropout": 0.1},
    "gauss-2": {"position_mm": 2.0, "force_n": 2.0, "dropout": 0.2},
    "gauss-4": {"position_mm": 4.0, "force_n": 4.0, "dropout": 0.3},
    "gauss-8": {"position_mm": 8.0, "force_n": 8.0, "dropout": 0.4},
    "gauss-16": {"position_mm": 16.0, "force_n": 16.0, "dropout": 0.5},
    "gauss-32": {"position_mm": 32.0, "force_n": 32.0, "dropout": 0.6},
    "position-16": {"position_mm": 16.0},
    "force-16": {"force_n": 16.0},
    "dropout-60": {"dropout": 0.6},
    "spikes-10": {"spike": 0.1, "spike_mm": 20.0, "spike_n": 20.0},
    "spikes-20": {"spike": 0.2, "spike_mm": 20.0, "spike_n": 20.0},
}
"""Named levels: Gaussian position noise (mm sd per axis), force noise (N sd per jaw), the
share of readings dropped (held), and transient outliers (``spike``: probability per reading
and control step; sizes ``spike_mm`` / ``spike_n``, random sign, one step long)."""
LADDER = ("none", "gauss-1", "gauss-2", "gauss-4", "gauss-8", "gauss-16", "gauss-32")
"""The levels drawn as lines (Gaussian noise and dropouts together, rising)."""
CONTROLLERS = ("grasper", "grasper-trained", REFERENCE)


def _run(item: tuple[str, str, Episode]) -> dict[str, Any]:
    """One episode's record; a noisy reading the controller refuses (a position pushed out
    of its encodable box) ends the episode as a failure, as it would stop a trial."""
    from controllers.errors import ObservationError

    level, name, ep = item
    try:
        result = run_one(ep)
    except ObservationError as e:
        result = {"seed": ep.seed, "success": False, "reason": f"reading refused: {e}"}
    return {"level": level, "controller": name, **result}


def read_records(path: Path | None) -> list[dict[str, Any]]:
    if path is None or not path.is_file():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def pending(
    levels: list[str], episodes: int, trained: str, done: set[tuple[Any, ...]]
) -> list[tuple[str, str, Episode]]:
    """The episodes still to run, task by task (every level and controller of one task
    together), so that a partial run holds paired samples."""
    todo = []
    for seed in episode_seeds(0, episodes):
        for level in levels:
            for name in CONTROLLERS:
                which = trained if name == "grasper-trained" else name
                if (level, name, seed) not in done:
                    todo.append((level, name, Episode(which, seed, SensorNoise(**LEVELS[level]))))
    return todo


def run(
    todo: list[tuple[str, str, Episode]], workers: int, records: Path | None
) -> list[dict[str, Any]]:
    """Runs ``todo``, appending each record to ``records`` as it arrives; prints progress."""
    out: list[dict[str, Any]] = []
    start = time.monotonic()
    sink = records.open("a") if records is not None else None
    pool = multiprocessing.get_context("spawn").Pool(workers) if workers > 1 else None
    try:
        results = pool.imap_unordered(_run, todo) if pool is not None else map(_run, todo)
        for n, rec in enumerate(results, 1):
            out.append(rec)
            if sink is not None:
                sink.write(json.dumps(rec) + "\n")
                sink.flush()
            spent = time.monotonic() - start
            verdict = "ok" if rec["success"] else f"FAIL ({rec['reason']})"
            print(
                f"[{n}/{len(todo)}] {rec['level']} {rec['controller']} seed {rec['seed']}: "
                f"{verdict}  {spent:.0f} s, ~{spent / n * (len(todo) - n):.0f} s left",
                file=sys.stderr,
                flush=True,
            )
    finally:
        if pool is not None:
            pool.terminate()
        if sink is not None:
            sink.close()
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=60, help="tasks per level")
    parser.add_argument("--levels", nargs="+", choices=list(LEVELS), default=list(LEVELS))
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--records", type=Path, help="JSON-lines file of episodes (resumes)")
    parser.add_argument("--plot", type=Path)
    parser.add_argument("--trained", default="grasper-trained", help="the trained set to run")
    parser.add_argument("--report-only", action="store_true", help="draw from --records only")
    args = parser.parse_args()
    records = read_records(args.records)
    if not args.report_only:
        done = {(r["level"], r["controller"], r["seed"]) for r in records}
        records += run(
            pending(args.levels, args.episodes, args.trained, done), args.workers, args.records
        )
    levels = [lv for lv in LEVELS if lv in args.levels]
    tasks = set(episode_seeds(0, args.episodes))
    records = [r for r in records if r["seed"] in tasks]
    if args.plot is not None:
        plot(records, levels, LADDER, CONTROLLERS, LEVELS, args.plot)
    print(table(records, levels, CONTROLLERS, LEVELS))


if __name__ == "__main__":
    main()
