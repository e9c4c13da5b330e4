"""The noise benchmark's table and plot, drawn from its episode records (``bench/noise.py``).

A record is ``{"level", "controller", "seed", "success", "reason", ...}``. Success rates
carry Wilson 95 % score intervals; because every controller ran the same tasks with the
same noise, the table also counts the tasks on which the hand-derived SNS and the reference
disagree (the paired comparison a difference would show in first).
"""

from __future__ import annotations

import math
import re
from collections import Counter
from pathlib import Path
from typing import Any

Records = list[dict[str, Any]]


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """The Wilson score interval of ``k`` successes in ``n`` trials (0..1)."""
    if n == 0:
        return 0.0, 1.0
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def label(level: dict[str, float]) -> str:
    """A level in words, e.g. ``2 mm, 2 N, 20 % dropped`` or ``5 % spikes of 20 mm / 20 N``."""
    parts = []
    if level.get("position_mm") or level.get("force_n"):
        parts.append(f"{level.get('position_mm', 0):g} mm, {level.get('force_n', 0):g} N")
    if level.get("dropout"):
        parts.append(f"{100 * level['dropout']:g} % dropped")
    if level.get("spike"):
        size = f"{level.get('spike_mm', 0):g} mm / {level.get('spike_n', 0):g} N"
        parts.append(f"{100 * level['spike']:g} % spikes of {size}")
    return ", ".join(parts) or "none"


def cause(reason: str) -> str:
    """A failure reason without its episode's figures, so that like failures count together."""
    reason = reason.split(" after ")[0].split(" (")[0].split(":")[0]
    return re.sub(r"placed \d+(\.\d+)? cm from", "placed off", reason)


def outcomes(records: Records, level: str, controller: str) -> dict[int, bool]:
    return {
        r["seed"]: r["success"]
        for r in records
        if r["level"] == level and r["controller"] == controller
    }


def rate(records: Records, level: str, controller: str) -> tuple[int, int]:
    got = outcomes(records, level, controller)
    return sum(got.values()), len(got)


def table(
    records: Records,
    levels: list[str],
    controllers: tuple[str, ...],
    specs: dict[str, dict[str, float]],
) -> str:
    """The markdown table: success (95 % interval) per controller, the paired disagreements
    of ``controllers[0]`` and ``controllers[-1]``, and the commonest failure reasons."""
    first, last = controllers[0], controllers[-1]
    head = ["level", "noise", "tasks", *controllers, f"only {first} / only {last} succeeded"]
    lines = ["| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
    for level in levels:
        cells, tasks = [], set()
        for c in controllers:
            k, n = rate(records, level, c)
            lo, hi = wilson(k, n)
            cells.append(f"{100 * k / max(n, 1):.1f} % ({100 * lo:.0f}-{100 * hi:.0f})")
            tasks.add(n)
        a, b = outcomes(records, level, first), outcomes(records, level, last)
        both = a.keys() & b.keys()
        only_a = sum(a[s] and not b[s] for s in both)
        only_b = sum(b[s] and not a[s] for s in both)
        n_text = "/".join(str(n) for n in sorted(tasks))
        row = [level, label(specs[level]), n_text, *cells, f"{only_a} / {only_b}"]
        lines.append("| " + " | ".join(row) + " |")
    lines += ["", "Failure reasons (count per controller and level):"]
    for level in levels:
        for c in controllers:
            reasons = Counter(
                cause(str(r["reason"]))
                for r in records
                if r["level"] == level and r["controller"] == c and not r["success"]
            )
            if reasons:
                lines.append(
                    f"- {level}, {c}: " + "; ".join(f"{n} x {w}" for w, n in reasons.most_common())
                )
    return "\n".join(lines)


def plot(
    records: Records,
    levels: list[str],
    ladder: tuple[str, ...],
    controllers: tuple[str, ...],
    specs: dict[str, dict[str, float]],
    path: Path,
) -> None:
    """Success against level with Wilson 95 % bars: the Gaussian ladder as lines (left), the
    other variants (noise only, dropouts only, spikes) as points (right)."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    groups = [[lv for lv in levels if lv in ladder], [lv for lv in levels if lv not in ladder]]
    groups = [g for g in groups if g]
    widths = [max(len(g), 2) for g in groups]
    fig, axes = plt.subplots(
        1,
        len(groups),
        figsize=(11, 4.6),
        sharey=True,
        squeeze=False,
        gridspec_kw={"width_ratios": widths},
        constrained_layout=True,
    )
    styles = ("o-", "s--", "^:")
    for ax, group in zip(axes[0], groups, strict=True):
        lined = group[0] in ladder
        for j, (c, style) in enumerate(zip(controllers, styles, strict=False)):
            x = [i + 0.08 * (j - 1) for i in range(len(group))]
            ks = [rate(records, lv, c) for lv in group]
            y = [100 * k / max(n, 1) for k, n in ks]
            ci = [wilson(k, n) for k, n in ks]
            err = [
                [max(0.0, yi - 100 * lo) for yi, (lo, _) in zip(y, ci, strict=True)],
                [max(0.0, 100 * hi - yi) for yi, (_, hi) in zip(y, ci, strict=True)],
            ]
            fmt = style if lined else style[0]
            ax.errorbar(x, y, yerr=err, fmt=fmt, capsize=3, label=c)
        names = [label(specs[lv]).replace(", ", "\n") for lv in group]
        ax.set_xticks(range(len(group)), names, fontsize=7)
        ax.set_ylim(0, 102)
        ax.set_xlim(-0.5, len(group) - 0.5)
        ax.grid(alpha=0.3)
    n = max((rate(records, lv, c)[1] for lv in levels for c in controllers), default=0)
    axes[0][0].set(ylabel="success, % (Wilson 95 % interval)")
    for ax, group in zip(axes[0], groups, strict=True):
        what = "Gaussian noise and dropouts" if group[0] in ladder else "variants"
        ax.set_title(f"{what} ({n} tasks per point)", fontsize=10)
    axes[0][0].legend(loc="lower left")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
