"""The --plot figure: separate, readable axes, legends clear of the curves, a telling title."""

from __future__ import annotations

from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg

from controllers import GrasperController
from sim.episode import EpisodeResult, run_episode
from sim.plot import episode_figure, figure_title, plot_episode
from sim.rig import SimRig
from sim.task import TaskSpec


async def _episode(task: TaskSpec, controller: GrasperController) -> EpisodeResult:
    rig = SimRig(task)
    try:
        return await run_episode(rig, controller, task, max_time_s=10.0)
    finally:
        await rig.close()


async def test_figure_axes_legends_and_title(controller: GrasperController, tmp_path: Path) -> None:
    task = TaskSpec.from_options(object="cylinder", mass_kg=0.25, seed=4)
    result = await _episode(task, controller)
    title = figure_title("cylinder", task, result)
    assert title.startswith("cylinder (250 g), seed 4: failed, timeout in phase III")
    fig = episode_figure(result, title)
    FigureCanvasAgg(fig).draw()
    axes = fig.axes
    labels = [ax.get_ylabel() for ax in axes]
    assert labels == ["command neuron\nactivity", "gantry x (m)", "gantry y (m)", "gantry z (m)",
                      "radial (mm)", "muscle pressure\n(psig)", "jaw force (N)"]  # fmt: skip
    assert fig.get_suptitle() == title
    assert "time" in axes[-1].get_xlabel() and "(s" in axes[-1].get_xlabel()
    z = [s.inputs[2] for s in result.steps] + [s.sent.z for s in result.steps]
    travel = max(z) - min(z)
    low, high = axes[3].get_ylim()
    assert travel > 0.02 and high - low < 1.5 * travel, "z is scaled to its own travel"
    for ax in axes:
        legend = ax.get_legend()
        assert legend is not None
        assert legend.get_window_extent().x0 >= ax.get_window_extent().x1, "legend outside"
    grip = [ln for ln in axes[-1].get_lines() if ln.get_label().startswith("grip threshold")]
    assert len(grip) == 1 and set(grip[0].get_ydata()) == {15.0}
    for ax in axes[1:4]:
        measured, command = ax.get_lines()
        assert measured.get_linestyle() == "-" and command.get_linestyle() == "--"
        assert measured.get_color() != command.get_color()
    out = plot_episode(result, tmp_path / "stall.png", title)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
