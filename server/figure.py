"""The paper's Fig. 7 and Fig. 9 panels for stored trials, drawn with matplotlib (Agg).

Five panels on one time axis: the command neurons (Fig. 7), the gantry x and y and, on
its own axis, z (Fig. 9A), the radial command and contraction (9B), the four pressures
and the three jaw forces with the 15 N grip threshold (9C). Phases I-IX of the first
trial are shaded and labelled. Further trials are overlaid with their own line style.
"""

from __future__ import annotations

import io
import json
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any, Literal

from server.steps import STEP_COLUMNS
from server.trial_store import TrialRow

FigureFormat = Literal["svg", "pdf"]
ROMAN = ("I", "II", "III", "IV", "V", "VI", "VII", "VIII", "IX")
COMMAND_NEURONS = (
    "move_to_object", "reach_object", "close_grasper", "lift_object",
    "move_to_target", "reach_target", "release_object", "retract_grasper",
)  # fmt: skip
GRIP_FORCE_N = 15.0
# The dashboard's colours (frontend/static/palette.js): one per jaw, axis and command neuron.
JAW_COLOURS = ("#d95f02", "#1b9e77", "#7570b3")
AXIS_COLOURS = {"x": "#1f77b4", "y": "#e7298a", "z": "#66a61e"}
MUSCLE_COLOUR = "#3d3d3d"
NEURON_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
                  "#17becf", "#bcbd22")  # fmt: skip
TRIAL_STYLES = ("-", "--", ":", "-.")
COMMANDED = (0, (4, 2))
AXIS_LABELS = ("command neuron activity", "x, y (m)", "z (m)", "radial contraction (mm)",
               "pressure (psig)", "jaw force (N)")  # fmt: skip
_INDEX = {name: i for i, name in enumerate(STEP_COLUMNS)}


@dataclass
class TrialSeries:
    """One trial's logged steps, column by column."""

    row: TrialRow
    columns: dict[str, list[float]]
    activities: dict[str, list[float]]

    @classmethod
    def load(cls, row: TrialRow, rows: Iterable[Sequence[Any]]) -> TrialSeries:
        names = ("t", "x_g", "y_g", "z_g", "x_c", "y_c", "z_c", "jaw_c", "contraction_mm",
                 "p_muscle", "p_jaw1", "p_jaw2", "p_jaw3", "f1", "f2", "f3")  # fmt: skip
        columns: dict[str, list[float]] = {n: [] for n in names}
        picks = [(n, row.neuron_names.index(n)) for n in COMMAND_NEURONS if n in row.neuron_names]
        activities: dict[str, list[float]] = {n: [] for n, _ in picks}
        for values in rows:
            for n in names:
                columns[n].append(values[_INDEX[n]])
            acts = json.loads(values[_INDEX["activities"]])
            for n, i in picks:
                activities[n].append(acts[i])
        return cls(row, columns, activities)

    @property
    def label(self) -> str:
        obj = self.row.config.get("request", {}).get("object", "")
        name = obj if isinstance(obj, str) else f"{obj.get('shape')} {obj.get('mass_kg')} kg"
        seed = self.row.config.get("request", {}).get("seed", "")
        return f"trial {self.row.id} ({self.row.rig}, {name}, seed {seed}, {self.row.status})"


def _phase_bands(axes: Sequence[Any], trial: TrialSeries) -> None:
    phases = (trial.row.summary or {}).get("phases", [])
    for k, span in enumerate(phases):
        start, end = span["start_t"], max(span["end_t"], span["start_t"] + 0.05)
        for ax in axes:
            if k % 2 == 0:
                ax.axvspan(start, end, color="0.93", lw=0)
        number = int(span["phase"])
        axes[0].annotate(
            ROMAN[number - 1] if 1 <= number <= 9 else str(number),
            xy=((start + end) / 2, 1.0), xycoords=("data", "axes fraction"), xytext=(0, 3),
            textcoords="offset points", ha="center", va="bottom", fontsize=8,
        )  # fmt: skip


def _draw_trial(axes: Sequence[Any], trial: TrialSeries, style: str, suffix: str) -> None:
    ax_cmd, ax_xy, ax_z, ax_jaw, ax_p, ax_f = axes
    c, t = trial.columns, trial.columns["t"]
    for i, (name, values) in enumerate(trial.activities.items()):
        colour = NEURON_COLOURS[i % len(NEURON_COLOURS)]
        ax_cmd.plot(t, values, ls=style, color=colour, lw=1.2, label=name + suffix)
    for axis in ("x", "y"):
        ax_xy.plot(t, c[f"{axis}_g"], ls=style, color=AXIS_COLOURS[axis], label=axis + suffix)
    ax_z.plot(t, c["z_g"], ls=style, color=AXIS_COLOURS["z"], label="z" + suffix)
    ax_jaw.plot(t, c["contraction_mm"], ls=style, color=MUSCLE_COLOUR, label="contraction" + suffix)
    ax_p.plot(t, c["p_muscle"], ls=style, color=MUSCLE_COLOUR, label="muscle" + suffix)
    for j, colour in enumerate(JAW_COLOURS, start=1):
        ax_p.plot(t, c[f"p_jaw{j}"], ls=style, color=colour, lw=1, label=f"jaw {j}{suffix}")
        ax_f.plot(t, c[f"f{j}"], ls=style, color=colour, label=f"F{j} (jaw {j}){suffix}")


def _draw_commands(axes: Sequence[Any], trial: TrialSeries) -> None:
    """The commanded traces (dashed) of a single trial: x_c, y_c, z_c and Jaw_c."""
    _, ax_xy, ax_z, ax_jaw, _, _ = axes
    c, t = trial.columns, trial.columns["t"]
    for axis, ax in (("x", ax_xy), ("y", ax_xy), ("z", ax_z)):
        ax.plot(t, c[f"{axis}_c"], ls=COMMANDED, lw=0.9, color=AXIS_COLOURS[axis],
                label=f"{axis} command")  # fmt: skip
    ax_jaw.plot(t, c["jaw_c"], ls=COMMANDED, color=MUSCLE_COLOUR, label="Jaw_c command")


def render_figure(trials: Sequence[TrialSeries], fmt: FigureFormat) -> bytes:
    """The figure of ``trials`` (first one in full, the others overlaid) as SVG or PDF bytes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, panels = plt.subplots(5, 1, figsize=(9, 13), sharex=True, constrained_layout=True)
    ax_cmd, ax_xy, ax_jaw, ax_p, ax_f = panels
    ax_z = ax_xy.twinx()
    axes = (ax_cmd, ax_xy, ax_z, ax_jaw, ax_p, ax_f)
    _phase_bands(panels, trials[0])
    for k, trial in enumerate(trials):
        suffix = f" · #{trial.row.id}" if len(trials) > 1 else ""
        _draw_trial(axes, trial, TRIAL_STYLES[k % len(TRIAL_STYLES)], suffix)
    if len(trials) == 1:
        _draw_commands(axes, trials[0])
    ax_f.axhline(GRIP_FORCE_N, color="0.3", ls=":", lw=1, label=f"{GRIP_FORCE_N:g} N grip")
    for ax, label in zip(axes, AXIS_LABELS, strict=True):
        ax.set_ylabel(label)
    ax_cmd.set_ylim(-0.05, 1.1)
    ax_f.set_xlabel("time (s)")
    for ax in (ax_cmd, ax_jaw, ax_p, ax_f):
        ax.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
    lines = ax_xy.get_lines() + ax_z.get_lines()
    ax_xy.legend(lines, [ln.get_label() for ln in lines], fontsize=6, loc="upper left",
                 bbox_to_anchor=(1.1, 1.0), frameon=False)  # fmt: skip
    fig.suptitle("\n".join(trial.label for trial in trials), fontsize=9)
    out = io.BytesIO()
    fig.savefig(out, format=fmt)
    plt.close(fig)
    return out.getvalue()
