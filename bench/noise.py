"""Robustness to sensor noise: success against noise level, SNS against a feed-forward baseline.

    .venv/bin/python -m bench.noise --plot docs/noise.png          # 50 episodes per cell
    .venv/bin/python -m bench.noise --episodes 10 --levels 0 2      # a quick look

Every controller runs the same randomised tasks (sweep seed 0) at every noise level, the
rig's observations passed through ``sim.noise.NoisyRig`` seeded by the task, so all
controllers see the same noise on the same task. Controllers: the hand-derived SNS
(``grasper``), the shipped trained SNS (``grasper-trained``, or ``--trained FILE``) and
``reference``, the specification run without neurons (``controllers.reference_controller``:
exact thresholds, no motor time constant). Prints a markdown table, writes the figures as JSON
(``--json``) and the plot (``--plot``).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from bench.training_sweeps import REFERENCE, run_episodes, success_rate, sweep_episodes

LEVELS = (
    {"position_mm": 0.0, "force_n": 0.0, "dropout": 0.0},
    {"position_mm": 0.5, "force_n": 0.5, "dropout": 0.05},
    {"position_mm": 1.0, "force_n": 1.0, "dropout": 0.1},
    {"position_mm": 2.0, "force_n": 2.0, "dropout": 0.2},
    {"position_mm": 4.0, "force_n": 4.0, "dropout": 0.3},
)
"""Noise levels: position noise (mm, per axis), force noise (N, per jaw), dropped share."""
CONTROLLERS = ("grasper", "grasper-trained", REFERENCE)


def label(level: dict[str, float]) -> str:
    return f"{level['position_mm']:g} mm, {level['force_n']:g} N, {100 * level['dropout']:g} %"


def measure(episodes: int, levels: list[int], workers: int, trained: str) -> list[dict[str, Any]]:
    rows = []
    for k in levels:
        level = LEVELS[k]
        row: dict[str, Any] = {"level": k, **level}
        for name in CONTROLLERS:
            which = trained if name == "grasper-trained" else name
            records = run_episodes(sweep_episodes(which, episodes, 0, **level), workers)
            row[name] = success_rate(records)
            row[f"{name}_failures"] = sorted({str(r["reason"]).split(" after ")[0]
                                              for r in records if not r["success"]})  # fmt: skip
        rows.append(row)
        print(json.dumps(row), flush=True)
    return rows


def plot(rows: list[dict[str, Any]], tasks: str, path: Path) -> None:
    """Success against noise level, one line per controller; ``tasks`` names the sample."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 4.2), constrained_layout=True)
    x = [r["level"] for r in rows]
    for name, style in zip(CONTROLLERS, ("o-", "s--", "^:"), strict=True):
        ax.plot(x, [100 * r[name] for r in rows], style, label=name)
    ax.set_xticks(x, [label(LEVELS[k]).replace(", ", "\n") for k in x], fontsize=8)
    ax.set(xlabel="noise: position sd, force sd, dropped readings", ylabel="success, %")
    ax.set_title(f"success against sensor noise ({tasks} randomised tasks per point)")
    ax.set_ylim(0, 102)
    ax.legend()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--levels", type=int, nargs="+", default=list(range(len(LEVELS))))
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--plot", type=Path)
    parser.add_argument("--json", type=Path)
    parser.add_argument("--trained", default="grasper-trained", help="the trained set to run")
    args = parser.parse_args()
    rows = measure(args.episodes, args.levels, args.workers, args.trained)
    if args.json is not None:
        args.json.write_text(json.dumps({"episodes": args.episodes, "rows": rows}, indent=2))
    if args.plot is not None:
        plot(rows, str(args.episodes), args.plot)
    print(f"\n{args.episodes} episodes per cell (sweep seed 0)\n")
    print("| noise (position sd, force sd, dropped) | " + " | ".join(CONTROLLERS) + " |")
    print("| --- |" + " --- |" * len(CONTROLLERS))
    for r in rows:
        cells = " | ".join(f"{100 * r[name]:.0f} %" for name in CONTROLLERS)
        print(f"| {label(LEVELS[r['level']])} | {cells} |")


if __name__ == "__main__":
    main()
