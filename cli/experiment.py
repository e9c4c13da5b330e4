"""``grasper experiment run|resume|list|show|export``: stored sweeps, locally or on Ray.

Every command takes ``--db`` (default ``GRASPER_DB`` or ``data/grasper.sqlite``, the
database of ``grasper serve``). Exit status: 0 when the experiment finished, 1 when it was
aborted or its engine failed (what finished is kept), 2 for bad input (the message names
the option).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from controllers.grasp_modes import GRASP_MODES

if TYPE_CHECKING:
    from experiments import ExperimentStore, Progress

app = typer.Typer(help="Stored randomised sweeps: run, resume, browse and export.")
Span = tuple[float, float]
DbOption = Annotated[
    Path,
    typer.Option(
        "--db", envvar="GRASPER_DB", help="SQLite database (the one `grasper serve` uses)"
    ),
]
DEFAULT_DB = Path("data/grasper.sqlite")
JsonOption = Annotated[bool, typer.Option("--json", help="print JSON instead of text")]
EngineOption = Annotated[str, typer.Option("--engine", help="local (processes) or ray")]
AddressOption = Annotated[
    str | None,
    typer.Option(
        "--address", help="Ray cluster head HOST:PORT [default: RAY_ADDRESS, or a local instance]"
    ),
]


def _mode_options(name: str, inhibit_gain: float | None, closing_speed: float | None) -> Any:
    """``--grasp-mode`` with the parameters given (the others keep the mode's defaults)."""
    given = {"inhibit_gain": inhibit_gain, "closing_speed_mm_s": closing_speed}
    return {"name": name, **{k: v for k, v in given.items() if v is not None}}


def _fail(message: str, code: int = 2) -> None:
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(code)


def _store(db: Path) -> ExperimentStore:
    from experiments import ExperimentStore

    return ExperimentStore(db)


def _summary(store: ExperimentStore, experiment_id: int) -> dict[str, Any]:
    row = store.get(experiment_id)
    return {**row.to_dict(), "failures": store.failures(experiment_id)}


def _print(summary: dict[str, Any]) -> None:
    rate = summary["success_rate"]
    rate_text = "-" if rate is None else f"{100 * rate:.0f} %"
    config = summary["config"]
    typer.echo(
        f"experiment {summary['id']}: {summary['status']}, {summary['episodes_done']} of"
        f" {config['episodes']} episodes, success {rate_text}  (seed {config['seed']},"
        f" {summary['engine']} x {summary['workers']}, retried {summary['retried']})"
    )
    typer.echo(f"  {_settings(config)}")
    if summary["crushed"]:
        typer.echo(f"  {summary['crushed']} episodes crushed their object")
    if summary["reason"]:
        typer.echo(f"  {summary['reason']}")
    for cause, count in summary["failures"].items():
        typer.echo(f"  {count} x {cause}")


def _settings(config: dict[str, Any]) -> str:
    """Grasp mode, force sensing, controller and harm of a stored configuration, one line."""
    mode = config["grasp_mode"]
    params = "".join(f" {k} {v:g}" for k, v in mode.items() if k != "name")
    controller = config["controller"]
    text = (
        f"mode {mode['name']}{params}, {config['force_sensing']} sensing, controller"
        f" {controller['name']} ({(controller['sha256'] or '?')[:12]})"
    )
    if config["crush_force_n"] is not None:
        lo, hi = config["crush_force_n"]
        text += f", crush force {lo:g}-{hi:g} N"
    if config["yield_force_n"] is not None:
        text += f", yield force {config['yield_force_n']:g} N"
    return text


def _execute(store: ExperimentStore, experiment_id: int, engine: Any, as_json: bool) -> None:
    from rich.progress import BarColumn, MofNCompleteColumn, TextColumn
    from rich.progress import Progress as RichProgress

    from experiments import ExperimentError, run_experiment

    bar = RichProgress(
        TextColumn(f"experiment {experiment_id}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[stats]}"),
        disable=as_json,
        transient=False,
    )
    row = store.get(experiment_id)
    task = bar.add_task("episodes", total=row.config.episodes, completed=row.done, stats="")

    def update(p: Progress) -> None:
        eta = p.eta_s
        stats = (
            f"success {100 * p.successes / max(p.done, 1):.0f} %  {p.rate:.2f} ep/s"
            f"  left {'-' if eta is None else f'{eta:.0f} s'}"
        )
        bar.update(task, completed=p.done, stats=stats)

    code = 0
    try:
        with bar:
            run_experiment(store, experiment_id, engine, on_progress=update)
    except ExperimentError as exc:
        typer.echo(f"error: {exc}", err=True)
        code = 1
    except KeyboardInterrupt:
        code = 1
    summary = _summary(store, experiment_id)
    if as_json:
        typer.echo(json.dumps({"summary": summary, "episodes": store.outcomes(experiment_id)}))
    else:
        _print(summary)
    if code or summary["status"] != "finished":
        raise typer.Exit(1)


@app.command()
def run(
    n: Annotated[int, typer.Option("--n", help="number of episodes")] = 100,
    seed: Annotated[int, typer.Option("--seed", help="seed of the episodes' tasks")] = 0,
    engine: EngineOption = "local",
    address: AddressOption = None,
    workers: Annotated[int, typer.Option("--workers", help="worker processes / Ray CPUs")] = 2,
    mass: Annotated[Span | None, typer.Option("--mass", help="LOW HIGH kg [0.05 1.0]")] = None,
    friction: Annotated[Span | None, typer.Option("--friction", help="LOW HIGH [0.5 1.0]")] = None,
    platform_z: Annotated[
        Span | None, typer.Option("--platform-z", help="LOW HIGH m [-0.40 -0.30]")
    ] = None,
    pedestal: Annotated[
        Span | None, typer.Option("--pedestal", help="LOW HIGH m [0 0.025]")
    ] = None,
    no_pneumatics: Annotated[
        bool, typer.Option("--no-pneumatics", help="the paper's instantaneous muscle")
    ] = False,
    max_time: Annotated[float, typer.Option("--max-time", help="episode limit, s")] = 120.0,
    grasp_mode: Annotated[
        str, typer.Option("--grasp-mode", help=f"one of {', '.join(GRASP_MODES)}")
    ] = "original",
    inhibit_gain: Annotated[
        float | None, typer.Option("--inhibit-gain", help="force-inhibit: brake gain [2]")
    ] = None,
    closing_speed: Annotated[
        float | None, typer.Option("--closing-speed", help="force-cap: jaw closing, mm/s [2]")
    ] = None,
    force_sensing: Annotated[
        str,
        typer.Option("--force-sensing", help="jaw force the controller reads: contact or proxy"),
    ] = "contact",
    controller: Annotated[
        str, typer.Option("--controller", help="controller version name or .npz file")
    ] = "grasper",
    crush_force: Annotated[
        Span | None,
        typer.Option("--crush-force", help="LOW HIGH N: fragile objects, drawn per episode"),
    ] = None,
    yield_force: Annotated[
        float | None, typer.Option("--yield-force", help="N: objects dent above it (4 N/mm)")
    ] = None,
    as_json: JsonOption = False,
    db: DbOption = DEFAULT_DB,
) -> None:
    """Run a new experiment of N random episodes and store it."""
    from experiments import (
        EngineUnavailable,
        ExperimentConfig,
        InvalidExperiment,
        create_experiment,
        make_engine,
    )

    given = {
        "mass_kg": mass,
        "friction": friction,
        "platform_z_m": platform_z,
        "pedestal_m": pedestal,
    }
    try:
        config = ExperimentConfig.from_dict(
            {
                "episodes": n,
                "seed": seed,
                "ranges": {k: v for k, v in given.items() if v is not None},
                "pneumatics": not no_pneumatics,
                "max_time_s": max_time,
                "grasp_mode": _mode_options(grasp_mode, inhibit_gain, closing_speed),
                "force_sensing": force_sensing,
                "controller": controller,
                "crush_force_n": None if crush_force is None else list(crush_force),
                "yield_force_n": yield_force,
            }
        )
        chosen = make_engine(engine, workers, address)
        chosen.preflight()
    except InvalidExperiment as exc:
        _fail(str(exc))
    except EngineUnavailable as exc:
        _fail(str(exc), code=1)
    store = _store(db)
    try:
        experiment_id = create_experiment(store, config, chosen)
    except InvalidExperiment as exc:
        _fail(str(exc))
    _execute(store, experiment_id, chosen, as_json)


@app.command()
def resume(
    experiment_id: Annotated[int, typer.Argument(help="experiment id")],
    engine: Annotated[str | None, typer.Option("--engine", help="[default: as stored]")] = None,
    address: AddressOption = None,
    workers: Annotated[int | None, typer.Option("--workers", help="[default: as stored]")] = None,
    as_json: JsonOption = False,
    db: DbOption = DEFAULT_DB,
) -> None:
    """Run the episodes an aborted or interrupted experiment did not finish."""
    from experiments import ExperimentError, make_engine, reopen_experiment

    store = _store(db)
    try:
        row = store.get(experiment_id)
        chosen = make_engine(
            engine or row.engine, workers or row.workers, address if address else row.address
        )
        reopen_experiment(store, experiment_id)
    except ExperimentError as exc:
        _fail(str(exc))
    _execute(store, experiment_id, chosen, as_json)


@app.command("list")
def list_experiments(
    limit: Annotated[int, typer.Option("--limit", min=1, max=10000)] = 50,
    grasp_mode: Annotated[
        str | None, typer.Option("--grasp-mode", help="only experiments in this mode")
    ] = None,
    as_json: JsonOption = False,
    db: DbOption = DEFAULT_DB,
) -> None:
    """Experiments, newest first."""
    if grasp_mode is not None and grasp_mode not in GRASP_MODES:
        _fail(f"--grasp-mode must be one of {', '.join(GRASP_MODES)}, got {grasp_mode!r}")
    rows, total = _store(db).list_experiments(limit=limit, grasp_mode=grasp_mode)
    if as_json:
        typer.echo(json.dumps({"items": [r.to_dict() for r in rows], "total": total}))
        return
    for r in rows:
        rate = "-" if r.done == 0 else f"{100 * r.successes / r.done:.0f} %"
        typer.echo(
            f"{r.id:>5}  {r.status:<11} {r.done:>6}/{r.config.episodes:<6} success {rate:>5}"
            f"  seed {r.config.seed}  {r.config.grasp.mode.name}  {r.engine} x {r.workers}"
            f"  {r.created_at}"
        )
    typer.echo(f"{len(rows)} of {total} experiments")


@app.command()
def show(
    experiment_id: Annotated[int, typer.Argument(help="experiment id")],
    as_json: JsonOption = False,
    db: DbOption = DEFAULT_DB,
) -> None:
    """An experiment's configuration, status, success rate and failures by cause."""
    from experiments import ExperimentError

    store = _store(db)
    try:
        summary = _summary(store, experiment_id)
    except ExperimentError as exc:
        _fail(str(exc))
    if as_json:
        typer.echo(json.dumps({"summary": summary, "episodes": store.outcomes(experiment_id)}))
    else:
        _print(summary)
        typer.echo(f"  config {json.dumps(summary['config'])}")
        typer.echo(f"  provenance {json.dumps(summary['provenance'])}")


@app.command()
def export(
    experiment_id: Annotated[int, typer.Argument(help="experiment id")],
    fmt: Annotated[str, typer.Option("--format", help="csv or parquet")] = "csv",
    output: Annotated[
        Path | None, typer.Option("--output", "-o", help="[default: experiment-ID.FORMAT]")
    ] = None,
    db: DbOption = DEFAULT_DB,
) -> None:
    """Every episode of an experiment as one CSV or Parquet file."""
    from experiments import ExperimentError
    from experiments.export import csv_chunks, write_parquet

    if fmt not in ("csv", "parquet"):
        _fail(f"--format must be csv or parquet, got {fmt!r}")
    path = output or Path(f"experiment-{experiment_id}.{fmt}")
    store = _store(db)
    try:
        if fmt == "csv":
            with path.open("w", newline="") as f:
                for chunk in csv_chunks(store, experiment_id):
                    f.write(chunk)
        else:
            write_parquet(store, experiment_id, path)
    except ExperimentError as exc:
        path.unlink(missing_ok=True)
        _fail(str(exc))
    typer.echo(str(path))
