"""Five training seeds in closed loop: train from random conductances, then sweep each set.

    .venv/bin/python -m bench.training_seeds --out /tmp/seeds      # seeds 0-4, 200 episodes
    .venv/bin/python -m bench.training_seeds --seeds 0 1 --episodes 20 --workers 2
    .venv/bin/python -m bench.training_seeds --out /tmp/seeds --reuse   # sweeps only

For every seed: ``grasper train --init random --seed S`` at the Table 1 budget (the whole
network, written to ``OUT/grasper-random-sS.npz`` with its record); then, once all are
trained, a randomised sweep of ``--episodes`` episodes of each set on the tasks of
``grasper sim --sweep N --seed 0``, the hand-derived set on the same tasks. Prints a
markdown table (training wall time, the end-to-end figures of the record, sweep success)
and writes ``OUT/training_seeds.json``.
Training wall times are taken on whatever load the machine has: say it beside them.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
from typing import Any

from bench.training_sweeps import run_episodes, success_rate, sweep_episodes


def train_seed(seed: int, out: Path, reuse: bool) -> dict[str, Any]:
    from controllers.training import TrainingConfig
    from controllers.weight_records import train_and_save

    weights = out / f"grasper-random-s{seed}.npz"
    if reuse:
        record = json.loads(weights.with_suffix(".json").read_text())
    else:
        record = train_and_save(TrainingConfig(seed=seed), weights)
    e2e = record["end_to_end"]
    return {
        "seed": seed,
        "weights": str(weights),
        "training_wall_s": record["training_wall_s"],
        "motor_layer_s": record["layers"]["motor"]["seconds"],
        "specification_passed": record["specification"]["passed"],
        "phase_accuracy": e2e["phase_accuracy"],
        "motor_max_error_mm": e2e["motor_max_error_mm"],
        "motor_p99_error_mm": e2e["motor_p99_error_mm"],
        "detector_switching_error_mm": e2e["detector_switching_error_mm"],
        "jaw_max_error_mm": e2e["jaw_max_error_mm"],
    }


def sweep(controller: str, episodes: int, workers: int) -> dict[str, Any]:
    records = run_episodes(sweep_episodes(controller, episodes, 0), workers)
    failed = [r for r in records if not r["success"]]
    return {
        "success_rate": success_rate(records),
        "failures": [{"seed": r["seed"], "reason": r["reason"]} for r in failed],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", type=Path, default=Path("bench-training-seeds"))
    parser.add_argument(
        "--reuse", action="store_true", help="sweep the sets already trained in --out"
    )
    parser.add_argument(
        "--no-hand", action="store_true", help="skip the hand-derived set's sweep (run it once)"
    )
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    load = os.getloadavg()[0]
    rows = []
    for seed in args.seeds:
        rows.append(train_seed(seed, args.out, args.reuse))
        print(json.dumps(rows[-1]), flush=True)
    hand = None if args.no_hand else sweep("grasper", args.episodes, args.workers)
    print(json.dumps({"hand_derived": hand}), flush=True)
    for row in rows:
        row.update(sweep(row["weights"], args.episodes, args.workers))
        print(json.dumps(row), flush=True)
    result = {"episodes": args.episodes, "load_at_start": load, "hand_derived": hand, "seeds": rows}
    name = "training_seeds" + "".join(f"-s{s}" for s in args.seeds) + ".json"
    (args.out / name).write_text(json.dumps(result, indent=2))
    print(f"\nload average at start {load:.1f}; {args.episodes} episodes, sweep seed 0\n")
    print("| training seed | training wall s (motor layer) | phase acc. | motor max mm (p99) |"
          " jaw max mm | detectors switch within mm | spec | sweep success |"
          " hand-derived, same tasks | failures (task seed) |")  # fmt: skip
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    hand_rate = "-" if hand is None else f"{100 * hand['success_rate']:.1f} %"
    for r in rows:
        failures = "; ".join(f"{f['seed']}: {f['reason']}" for f in r["failures"]) or "none"
        print(
            f"| {r['seed']} | {r['training_wall_s']:.0f} ({r['motor_layer_s']:.0f}) |"
            f" {100 * r['phase_accuracy']:.3f} % | {r['motor_max_error_mm']:.2f}"
            f" ({r['motor_p99_error_mm']:.2f}) | {r['jaw_max_error_mm']:.4f} |"
            f" {r['detector_switching_error_mm']:.2f} |"
            f" {'pass' if r['specification_passed'] else 'FAIL'} |"
            f" {100 * r['success_rate']:.1f} % | {hand_rate} | {failures} |"
        )
    if hand is not None:
        hand_failures = "; ".join(f"{f['seed']}: {f['reason']}" for f in hand["failures"])
        print(f"\nhand-derived failures: {hand_failures or 'none'}")


if __name__ == "__main__":
    main()
