"""The grasp-mode comparison figure of ``grasper sim --sweep N --compare-modes --plot P``.

Two panels over the same sweep tasks, one box per grasp mode: the peak jaw force of each
episode (with the paper's grip threshold and, for fragile or deformable objects, the
crush or yield force drawn as lines), and the permanent deformation of each episode
(deformable objects). Each box is
labelled with the mode's success and crushed rates.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from experiments.sweep import SweepResult
from sim.geometry import GRIP_FORCE_N

if TYPE_CHECKING:
    from matplotlib.figure import Figure


def modes_figure(results: dict[str, SweepResult], crush_force_n: float | None) -> Figure:
    """The figure of one sweep per mode (the caller closes it)."""
    from matplotlib.figure import Figure

    if not results or not all(r.episodes for r in results.values()):
        raise ValueError("every mode needs at least one episode to plot")
    names = list(results)
    labels = [
        f"{name}\n{100 * r.success_rate:.0f} % placed,"
        f"\n{100 * r.summary()['crushed_rate']:.0f} % crushed"
        for name, r in results.items()
    ]
    fig = Figure(figsize=(9, 7), layout="constrained")
    ax_force, ax_dent = fig.subplots(2, 1, sharex=True)
    peaks = [[e["max_jaw_force_n"] for e in results[n].episodes] for n in names]
    dents = [[e["deformation_mm"] for e in results[n].episodes] for n in names]
    ax_force.boxplot(peaks, tick_labels=labels)
    ax_force.axhline(GRIP_FORCE_N, color="tab:green", ls="--", label="paper's grip threshold")
    if crush_force_n is not None:
        ax_force.axhline(crush_force_n, color="tab:red", ls=":", label="crush force")
    ax_force.set_ylabel("peak jaw force (N)")
    ax_force.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
    yield_n = results[names[0]].episodes[0]["task"]["object"].get("yield_force_n")
    if yield_n is not None:
        ax_force.axhline(yield_n, color="tab:purple", ls="-.", label="yield force (dents above)")
        ax_force.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax_dent.boxplot(dents, tick_labels=labels)
    ax_dent.set_ylabel("permanent deformation (mm)")
    n = len(results[names[0]].episodes)
    fig.suptitle(f"grasp modes on the same {n} random tasks")
    return fig


def plot_modes(results: dict[str, SweepResult], out: Path, crush_force_n: float | None) -> None:
    """Write the comparison figure to ``out`` (PNG, PDF or SVG by suffix)."""
    out.parent.mkdir(parents=True, exist_ok=True)
    modes_figure(results, crush_force_n).savefig(out, dpi=100)
