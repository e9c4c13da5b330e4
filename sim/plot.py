"""The Fig. 7 / Fig. 9 style figure of one episode (matplotlib, Agg backend).

Seven panels on one labelled time axis, the SNS phases I-IX shaded and numbered on top:
command-neuron activity (one line per phase neuron, as Fig. 7); gantry x, y and z, each on
its own axis scaled to its own travel, measured solid and commanded dashed (Fig. 9A); the
radial command and the measured contraction; the muscle pressure (Fig. 9B); the three jaw
forces with the grip threshold (Fig. 9C). Every legend sits right of its panel, outside
the curves; the title names the object, its mass, the seed and the outcome.
"""

from __future__ import annotations

import textwrap
from pathlib import Path
from typing import TYPE_CHECKING

from sim.episode import EpisodeResult
from sim.geometry import GRIP_FORCE_N
from sim.task import TaskSpec

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

COMMAND_NEURONS = (
    "move_to_object", "reach_object", "close_grasper", "lift_object",
    "move_to_target", "reach_target", "release_object", "retract_grasper",
)  # fmt: skip
JAW_COLORS = ("tab:blue", "tab:orange", "tab:green")
TITLE_WIDTH = 100


def figure_title(object_name: str, task: TaskSpec, result: EpisodeResult) -> str:
    """E.g. ``cylinder (250 g), seed 4: failed, timeout in phase III ...``, wrapped."""
    outcome = "succeeded" if result.success else f"failed, {result.reason}"
    shape = "" if object_name == task.object.shape else f"{task.object.shape}, "
    text = (
        f"{object_name} ({shape}{1000 * task.object.mass_kg:g} g), seed {task.seed}:"
        f" {outcome} ({result.sim_time_s:.1f} s of sim time)"
    )
    return "\n".join(textwrap.wrap(text, TITLE_WIDTH))


def _legend(ax: Axes) -> None:
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, borderaxespad=0.0)


def episode_figure(result: EpisodeResult, title: str) -> Figure:
    """The figure of ``result`` (which must keep its steps); the caller closes it."""
    from matplotlib.figure import Figure

    steps = result.steps
    if not steps:
        raise ValueError("the episode has no recorded steps to plot")
    t = [s.t for s in steps]
    fig = Figure(figsize=(11, 15), layout="constrained")
    axes = fig.subplots(7, 1, sharex=True, height_ratios=(1.4, 1, 1, 1, 1, 1, 1.2))
    ax_cmd, ax_x, ax_y, ax_z, ax_jaw, ax_p, ax_force = axes
    for k, span in enumerate(result.phases):
        if k % 2 == 0:
            for ax in axes:
                ax.axvspan(span.start_s, max(span.end_s, span.start_s + 0.05), color="0.93")
        ax_cmd.annotate(
            span.roman, xy=((span.start_s + span.end_s) / 2, 1.0),
            xycoords=("data", "axes fraction"), xytext=(0, 3), textcoords="offset points",
            ha="center", va="bottom", fontsize=9,
        )  # fmt: skip
    for name in (n for n in COMMAND_NEURONS if n in steps[0].activities):
        ax_cmd.plot(t, [s.activities[name] for s in steps], label=name, lw=1.4)
    ax_cmd.set_ylabel("command neuron\nactivity")
    ax_cmd.set_ylim(-0.05, 1.1)
    for i, (ax, axis) in enumerate(((ax_x, "x"), (ax_y, "y"), (ax_z, "z"))):
        ax.plot(t, [s.inputs[i] for s in steps], color="tab:blue", label=f"{axis} grasper")
        ax.plot(t, [s.sent.position[i] for s in steps], color="tab:red", ls="--", lw=1.0,
                label=f"{axis} command")  # fmt: skip
        ax.set_ylabel(f"gantry {axis} (m)")
    ax_jaw.plot(t, [s.radial_contraction_mm for s in steps], color="tab:blue",
                label="radial contraction")  # fmt: skip
    ax_jaw.plot(t, [s.sent.radial_contraction_mm for s in steps], color="tab:red", ls="--",
                lw=1.0, label="radial command Jaw_c")  # fmt: skip
    ax_jaw.set_ylabel("radial (mm)")
    ax_p.plot(t, [s.muscle_pressure for s in steps], color="tab:purple", label="muscle")
    ax_p.set_ylabel("muscle pressure\n(psig)")
    for i, color in enumerate(JAW_COLORS):
        ax_force.plot(t, [s.jaw_forces[i] for s in steps], color=color, label=f"jaw {i + 1}")
    ax_force.axhline(GRIP_FORCE_N, color="0.3", ls=":", lw=1.2,
                     label=f"grip threshold {GRIP_FORCE_N:g} N")  # fmt: skip
    ax_force.set_ylabel("jaw force (N)")
    ax_force.set_xlabel("time t (s, since the episode started)")
    for ax in axes:
        _legend(ax)
    fig.suptitle(title)
    return fig


def plot_episode(result: EpisodeResult, path: str | Path, title: str) -> Path:
    """Draw the figure for ``result`` into ``path`` (PNG, SVG...: by its suffix)."""
    out = Path(path)
    episode_figure(result, title).savefig(out, dpi=100)
    return out
