"""``grasper sim``: one closed-loop PyBullet episode (or a randomised sweep) with the SNS.

Exit status: 0 when the episode succeeded (a sweep: always 0 once it ran), 1 when it
failed, 2 for bad input (the message names the field).
"""

from __future__ import annotations

import json
import sys
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, cast

import typer

if TYPE_CHECKING:
    from controllers.grasp_modes import GraspMode
    from sim.rig import ForceSensing
    from sim.sweep import Harm

Triple = tuple[float, float, float]


def _fail(message: str) -> None:
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(2)


def _print_summary(summary: dict[str, Any]) -> None:
    outcome = "SUCCESS" if summary["success"] else f"FAILED: {summary['reason']}"
    typer.echo(f"{outcome}  sim {summary['sim_time_s']:.1f} s, wall {summary['wall_time_s']:.2f} s")
    for p in summary["phases"]:
        typer.echo(
            f"  {p['phase']} {p['roman']:>4}  {p['name']:<16}"
            f" {p['start_s']:7.1f} -> {p['end_s']:7.1f} s"
        )
    final = summary["final_object_position"]
    if final is not None:
        typer.echo(f"  object at ({final[0]:.4f}, {final[1]:.4f}, {final[2]:.4f}) m")
    typer.echo(f"  max jaw force {summary['max_jaw_force_n']:.1f} N")
    mode = summary["grasp_mode"]
    if mode["name"] != "original":
        params = ", ".join(f"{k} {v:g}" for k, v in mode.items() if k != "name")
        typer.echo(f"  grasp mode {mode['name']} ({params})")
    if mode["name"] == "regrasp":
        typer.echo(f"  attempts {summary['attempts']}")
    if summary["deformation_mm"] > 0:
        typer.echo(f"  deformation {summary['deformation_mm']:.2f} mm (deepest permanent dent)")


def _grasp_mode(name: str, **options: float | int | None) -> GraspMode:
    from controllers.errors import ParameterError
    from controllers.grasp_modes import mode_from_options

    try:
        return mode_from_options(name, **options)
    except ParameterError as exc:
        _fail(str(exc))
        raise


def _harm(crush: float | None, yield_: float | None, fragile: bool) -> Harm:
    """--crush-force / --yield-force / --fragile, checked (exit 2 naming the field)."""
    from sim.errors import TaskError
    from sim.objects import preset
    from sim.sweep import FRAGILE_CRUSH_N

    if fragile and crush is not None:
        _fail("--fragile draws the crush force: give it or --crush-force, not both")
    try:
        preset("cube").with_overrides(crush_force_n=crush, yield_force_n=yield_).validate()
    except TaskError as exc:
        _fail(str(exc))
    return (FRAGILE_CRUSH_N if fragile else crush), yield_


def _sweep(
    n: int,
    seed: int,
    workers: int,
    as_json: bool,
    modes: list[GraspMode],
    harm: Harm,
    plot: Path | None,
    force_sensing: ForceSensing,
    controller: str,
) -> None:
    """One sweep per mode on the same tasks; JSON: the summary (several modes: by name)."""
    from experiments.errors import InvalidExperiment
    from experiments.sweep import run_sweep

    try:
        results = {
            m.name: run_sweep(
                n,
                seed=seed,
                workers=workers,
                grasp_mode=m,
                harm=harm,
                force_sensing=force_sensing,
                controller=controller,
            )
            for m in modes
        }
    except InvalidExperiment as exc:
        _fail(str(exc))
    summaries = {name: r.summary() for name, r in results.items()}
    if plot is not None:
        from experiments.mode_plot import plot_modes

        plot_modes(results, plot, harm[0] if not isinstance(harm[0], tuple) else None)
    if as_json:
        one = len(modes) == 1
        typer.echo(json.dumps(summaries[modes[0].name] if one else {"modes": summaries}))
        return
    for name, summary in summaries.items():
        _print_sweep(name, summary)


def _print_sweep(name: str, summary: dict[str, Any]) -> None:
    typer.echo(
        f"{summary['episodes']} episodes in mode {name}, success"
        f" {100 * summary['success_rate']:.1f} %, crushed {100 * summary['crushed_rate']:.1f} %,"
        f" wall {summary['wall_time_s']:.1f} s on {summary['workers']} workers"
    )
    typer.echo(
        f"  peak grip force mean {summary['peak_grip_force_mean_n']:.1f} N,"
        f" max {summary['peak_grip_force_max_n']:.1f} N;"
        f" mean deformation {summary['deformation_mean_mm']:.2f} mm;"
        f" mean attempts {summary['attempts_mean']:.2f}"
    )
    for reason, seeds in summary["failure_seeds"].items():
        typer.echo(f"  {len(seeds)} x {reason}  (seeds {', '.join(map(str, seeds))})")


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
        Triple | None,
        typer.Option("--object-pos", help="object centre X Y Z, metres", show_default="0 0 -0.315"),
    ] = None,
    target_pos: Annotated[
        Triple | None,
        typer.Option(
            "--target-pos", help="target centre X Y Z, metres", show_default="0.15 0.15 -0.335"
        ),
    ] = None,
    start_pos: Annotated[
        Triple | None,
        typer.Option(
            "--start-pos",
            help="grasper start X Y Z, metres",
            show_default="3 cm above the object, 10 cm beside it in x and y",
        ),
    ] = None,
    seed: Annotated[int, typer.Option("--seed", help="placement jitter and sensor noise")] = 0,
    no_pneumatics: Annotated[
        bool, typer.Option("--no-pneumatics", help="the paper's instantaneous muscle")
    ] = False,
    log: Annotated[Path | None, typer.Option("--log", help="per-step CSV log")] = None,
    sweep: Annotated[
        int | None, typer.Option("--sweep", help="run N randomised episodes instead", min=1)
    ] = None,
    plot: Annotated[
        Path | None,
        typer.Option(
            "--plot", help="Fig. 7/9 style figure; with --sweep: peak force, dent by mode"
        ),
    ] = None,
    gui: Annotated[bool, typer.Option("--gui", help="open the PyBullet viewer")] = False,
    max_time: Annotated[float, typer.Option("--max-time", help="episode limit, s")] = 120.0,
    workers: Annotated[int, typer.Option("--workers", help="processes for --sweep")] = 2,
    grasp_mode: Annotated[
        str, typer.Option("--grasp-mode", help="original, force-inhibit, force-cap or regrasp")
    ] = "original",
    inhibit_gain: Annotated[
        float | None,
        typer.Option("--inhibit-gain", help="force-inhibit: brake gain, 0.25..4", show_default="2"),
    ] = None,
    closing_speed: Annotated[
        float | None,
        typer.Option(
            "--closing-speed",
            help="force-cap, regrasp: jaw closing, mm/s, 0.5..50",
            show_default="2",
        ),
    ] = None,
    squeeze_speed: Annotated[
        float | None,
        typer.Option(
            "--squeeze-speed",
            help="regrasp: closing after the touch, mm/s, 0.05..5",
            show_default="0.5",
        ),
    ] = None,
    max_attempts: Annotated[
        int | None,
        typer.Option("--max-attempts", help="regrasp: attempts, 2..6", show_default="5"),
    ] = None,
    first_grip: Annotated[
        float | None,
        typer.Option("--first-grip", help="regrasp: first grip threshold, N", show_default="3"),
    ] = None,
    grip_step: Annotated[
        float | None,
        typer.Option(
            "--grip-step", help="regrasp: threshold rise per attempt, N", show_default="3"
        ),
    ] = None,
    close_time: Annotated[
        float | None,
        typer.Option("--close-time", help="regrasp: time per grip threshold, s", show_default="10"),
    ] = None,
    centring_gain: Annotated[
        float | None,
        typer.Option(
            "--centring-gain",
            help="regrasp: gantry centring, mm per N s of net jaw push, 0..2 (0: off)",
            show_default="1",
        ),
    ] = None,
    crush_force: Annotated[
        float | None, typer.Option("--crush-force", help="fragile object: breaks above N")
    ] = None,
    fragile: Annotated[
        bool,
        typer.Option(
            "--fragile", help="crush force drawn from 5-20 N, a mass friction holds under it"
        ),
    ] = False,
    yield_force: Annotated[
        float | None,
        typer.Option("--yield-force", help="deformable object: dents above N (4 N/mm)"),
    ] = None,
    replay_seed: Annotated[
        int | None, typer.Option("--replay-seed", help="rerun one sweep episode by its seed")
    ] = None,
    compare_modes: Annotated[
        bool,
        typer.Option("--compare-modes", help="with --sweep: every grasp mode on the same tasks"),
    ] = False,
    force_sensing: Annotated[
        str,
        typer.Option(
            "--force-sensing",
            help="jaw forces the controller reads: contact (simulated) or proxy (as the hardware)",
        ),
    ] = "contact",
    controller_version: Annotated[
        str, typer.Option("--controller", help="controller version name or .npz file")
    ] = "grasper",
) -> None:
    """Run the paper's pick-and-place task (or any object/target) in PyBullet with the SNS."""
    from sim.errors import TaskError

    if force_sensing not in ("contact", "proxy"):
        _fail(f"--force-sensing must be contact or proxy, got {force_sensing!r}")
    sensing = cast("ForceSensing", force_sensing)
    mode = _grasp_mode(
        grasp_mode,
        inhibit_gain=inhibit_gain,
        closing_speed_mm_s=closing_speed,
        squeeze_speed_mm_s=squeeze_speed,
        max_attempts=max_attempts,
        first_grip_n=first_grip,
        grip_step_n=grip_step,
        close_time_s=close_time,
        centring_gain_mm_n_s=centring_gain,
    )
    harm = _harm(crush_force, yield_force, fragile)
    if fragile and sweep is None and replay_seed is None:
        _fail("--fragile applies to --sweep N and --replay-seed S")
    if compare_modes and sweep is None:
        _fail("--compare-modes needs --sweep N")
    if sweep is not None:
        from controllers.grasp_modes import GRASP_MODES

        modes = [replace(mode, name=name) for name in GRASP_MODES] if compare_modes else [mode]
        _sweep(sweep, seed, workers, as_json, modes, harm, plot, sensing, controller_version)
        return
    import asyncio

    from controllers import ControllerError, GrasperController
    from sim.episode import run_episode
    from sim.rig import SimRig
    from sim.task import PAPER_OBJECT_POSITION, PAPER_TARGET_POSITION, TaskSpec

    try:
        if replay_seed is not None:
            from sim.sweep import random_task

            task = random_task(replay_seed, harm=harm)
        else:
            task = TaskSpec.from_options(
                object=object,
                mass_kg=mass,
                size=size,
                friction=friction,
                crush_force_n=crush_force,
                yield_force_n=yield_force,
                object_position=object_pos or PAPER_OBJECT_POSITION,
                target_position=target_pos or PAPER_TARGET_POSITION,
                start_position=start_pos,
                seed=seed,
                pneumatics=not no_pneumatics,
            )
    except TaskError as exc:
        _fail(str(exc))
    try:
        controller = GrasperController.load(controller_version, grasp_mode=mode)
    except ControllerError as exc:
        _fail(str(exc))

    async def episode() -> Any:
        rig = SimRig(task, gui=gui, force_sensing=sensing)
        try:
            return await run_episode(rig, controller, task, max_time_s=max_time)
        finally:
            await rig.close()

    result = asyncio.run(episode())
    summary = {**result.summary(), "grasp_mode": mode.to_dict()}
    if log is not None:
        from sim.episode_log import write_csv

        write_csv(result.steps, log)
    if plot is not None:
        from sim.plot import figure_title, plot_episode

        plot_episode(result, plot, title=figure_title(object, task, result))
    if as_json:
        typer.echo(json.dumps(summary))
    else:
        _print_summary(summary)
    sys.stdout.flush()
    if not result.success:
        raise typer.Exit(1)
