"""The Fig. 7 / Fig. 9 style figure of one episode (matplotlib, Agg backend).

Four panels on one time axis, with the SNS phases I-IX shaded and labelled on top:
command-neuron activity (one line per phase neuron, as Fig. 7), gantry x/y/z (Fig. 9A),
radial command with the actual contraction and the muscle pressure (Fig. 9B), and the
three jaw forces with the 15 N grip threshold (Fig. 9C).
"""

from __future__ import annotations

from pathlib import Path

from sim.episode import EpisodeResult

COMMAND_NEURONS = (
    "move_to_object", "reach_object", "close_grasper", "lift_object",
    "move_to_target", "reach_target", "release_object", "retract_grasper",
)  # fmt: skip
GRIP_FORCE_N = 15.0


def plot_episode(result: EpisodeResult, path: str | Path, title: str = "") -> Path:
    """Draw the figure for ``result`` (which must keep its steps) into ``path`` (PNG, SVG...)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    steps = result.steps
    if not steps:
        raise ValueError("the episode has no recorded steps to plot")
    t = [s.t for s in steps]
    fig, axes = plt.subplots(4, 1, figsize=(10, 11), sharex=True, constrained_layout=True)
    ax_cmd, ax_pos, ax_jaw, ax_force = axes
    for k, span in enumerate(result.phases):
        for ax in axes:
            if k % 2 == 0:
                ax.axvspan(span.start_s, max(span.end_s, span.start_s + 0.05), color="0.92")
        middle = (span.start_s + span.end_s) / 2
        ax_cmd.annotate(
            span.roman, xy=(middle, 1.0), xycoords=("data", "axes fraction"), xytext=(0, 3),
            textcoords="offset points", ha="center", va="bottom", fontsize=9,
        )  # fmt: skip
    names = [n for n in COMMAND_NEURONS if n in steps[0].activities]
    for name in names:
        ax_cmd.plot(t, [s.activities[name] for s in steps], label=name, lw=1.4)
    ax_cmd.set_ylabel("command neuron\nactivity")
    ax_cmd.set_ylim(-0.05, 1.1)
    ax_cmd.legend(ncol=4, fontsize=7, loc="center right")
    for i, label in enumerate(("x", "y", "z")):
        line = ax_pos.plot(t, [s.inputs[i] for s in steps], label=f"{label} grasper")[0]
        ax_pos.plot(t, [s.sent.position[i] for s in steps], ls="--", lw=0.8,
                    color=line.get_color(), label=f"{label} command")  # fmt: skip
    ax_pos.set_ylabel("gantry position (m)")
    ax_pos.legend(ncol=3, fontsize=7)
    ax_jaw.plot(t, [s.sent.radial_contraction_mm for s in steps], label="radial command Jaw_c")
    ax_jaw.plot(t, [s.radial_contraction_mm for s in steps], label="radial contraction")
    ax_jaw.set_ylabel("radial (mm)")
    ax_p = ax_jaw.twinx()
    ax_p.plot(t, [s.muscle_pressure for s in steps], color="tab:red", lw=1, label="muscle pressure")
    ax_p.set_ylabel("muscle pressure (psig)", color="tab:red")
    lines = ax_jaw.get_lines() + ax_p.get_lines()
    ax_jaw.legend(lines, [ln.get_label() for ln in lines], fontsize=7, loc="upper right")
    for i in range(3):
        ax_force.plot(t, [s.jaw_forces[i] for s in steps], label=f"F{i + 1}")
    ax_force.axhline(GRIP_FORCE_N, color="0.4", ls=":", lw=1, label="grip threshold")
    ax_force.set_ylabel("jaw force (N)")
    ax_force.set_xlabel("time (s)")
    ax_force.legend(fontsize=7)
    outcome = "success" if result.success else f"failed: {result.reason}"
    fig.suptitle(title or f"Pick and place, {result.sim_time_s:.1f} s of sim time ({outcome})")
    out = Path(path)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
