"""``grasper sim``: one closed-loop PyBullet episode (or a randomised sweep) with the SNS.

Exit status: 0 when the episode succeeded (a sweep: always 0 once it ran), 1 when it
failed, 2 for bad input (the message names the field).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Annotated, Any

import typer

Triple = tuple[float, float, float]


def _fail(message: str) -> None:
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(2)


def _print_summary(summary: dict[str, Any]) -> None:
    outcome = "SUCCESS" if summary["success"] else f"FAILED: {summary['reason']}"
    typer.echo(f"{outcome}  sim {summary['sim_time_s']:.1f} s, wall {summary['wall_time_s']:.2f} s")
    for p in summary["phases"]:
        typer.echo(f"  {p['phase']:>4}  {p['name']:<16} {p['start_s']:7.1f} -> {p['end_s']:7.1f} s")
    final = summary["final_object_position"]
    if final is not None:
        typer.echo(f"  object at ({final[0]:.4f}, {final[1]:.4f}, {final[2]:.4f}) m")
    typer.echo(f"  max jaw force {summary['max_jaw_force_n']:.1f} N")


def _sweep(n: int, seed: int, workers: int, as_json: bool) -> None:
    from sim.sweep import run_sweep

    result = run_sweep(n, seed=seed, workers=workers)
    summary = result.summary()
    if as_json:
        typer.echo(json.dumps(summary))
        return
    typer.echo(
        f"{summary['episodes']} episodes, success {100 * summary['success_rate']:.0f} %,"
        f" wall {summary['wall_time_s']:.1f} s on {summary['workers']} workers"
    )
    for reason, count in summary["failures"].items():
        typer.echo(f"  {count} x {reason}")


def sim(
    as_json: Annotated[bool, typer.Option("--json", help="print the summary as JSON")] = False,
    object: Annotated[
        str, typer.Option("--object", help="preset: cube, box, cylinder, sphere, fig8-i..vi")
    ] = "cube",
    mass: Annotated[float | None, typer.Option("--mass", help="object mass, kg")] = None,
    size: Annotated[
        Triple | None,
        typer.Option("--size", help="X Y Z in metres (round shapes: diameter, diameter, height)"),
    ] = None,
    friction: Annotated[float | None, typer.Option("--friction", help="0..2")] = None,
    object_pos: Annotated[
        Triple | None, typer.Option("--object-pos", help="object centre X Y Z, metres")
    ] = None,
    target_pos: Annotated[
        Triple | None, typer.Option("--target-pos", help="target centre X Y Z, metres")
    ] = None,
    seed: Annotated[int, typer.Option("--seed", help="placement jitter and sensor noise")] = 0,
    no_pneumatics: Annotated[
        bool, typer.Option("--no-pneumatics", help="the paper's instantaneous muscle")
    ] = False,
    log: Annotated[Path | None, typer.Option("--log", help="per-step CSV log")] = None,
    sweep: Annotated[
        int | None, typer.Option("--sweep", help="run N randomised episodes instead", min=1)
    ] = None,
    plot: Annotated[Path | None, typer.Option("--plot", help="Fig. 7/9 style figure")] = None,
    gui: Annotated[bool, typer.Option("--gui", help="open the PyBullet viewer")] = False,
    max_time: Annotated[float, typer.Option("--max-time", help="episode limit, s")] = 120.0,
    workers: Annotated[int, typer.Option("--workers", help="processes for --sweep")] = 2,
    controller_version: Annotated[
        str, typer.Option("--controller", help="controller version name or .npz file")
    ] = "grasper",
) -> None:
    """Run the paper's pick-and-place task (or any object/target) in PyBullet with the SNS."""
    from sim.errors import TaskError

    if sweep is not None:
        if controller_version != "grasper":
            _fail("--controller applies to single episodes; sweeps run the default controller")
        _sweep(sweep, seed, workers, as_json)
        return
    import asyncio

    from controllers import ControllerError, GrasperController
    from sim.episode import run_episode
    from sim.rig import SimRig
    from sim.task import PAPER_OBJECT_POSITION, PAPER_TARGET_POSITION, TaskSpec

    try:
        task = TaskSpec.from_options(
            object=object,
            mass_kg=mass,
            size=size,
            friction=friction,
            object_position=object_pos or PAPER_OBJECT_POSITION,
            target_position=target_pos or PAPER_TARGET_POSITION,
            seed=seed,
            pneumatics=not no_pneumatics,
        )
    except TaskError as exc:
        _fail(str(exc))
    try:
        controller = GrasperController.load(controller_version)
    except ControllerError as exc:
        _fail(str(exc))

    async def episode() -> Any:
        rig = SimRig(task, gui=gui)
        try:
            return await run_episode(rig, controller, task, max_time_s=max_time)
        finally:
            await rig.close()

    result = asyncio.run(episode())
    summary = result.summary()
    if log is not None:
        from sim.episode_log import write_csv

        write_csv(result.steps, log)
    if plot is not None:
        from sim.plot import plot_episode

        plot_episode(result, plot)
    if as_json:
        typer.echo(json.dumps(summary))
    else:
        _print_summary(summary)
    sys.stdout.flush()
    if not result.success:
        raise typer.Exit(1)
