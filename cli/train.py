"""``grasper train``: layer-wise BPTT training of the grasper SNS (Table 1 defaults).

A new set is written to a new, named file (default: the user's controller directory,
named by init, seed and time) and never over the shipped default; a set that fails its
specification check is refused unless ``--force``.
"""

from __future__ import annotations

from datetime import UTC, datetime
from pathlib import Path
from typing import Annotated

import typer

_LAYERS = "receptor,detector,transition,command,inter,gate,motor"


def _output_path(output: Path | None, init: str, seed: int, force: bool) -> Path:
    from controllers.versions import user_dir
    from controllers.weights_io import DEFAULT_WEIGHTS

    if output is None:
        stamp = datetime.now(UTC).strftime("%Y%m%d-%H%M%S")
        return user_dir() / f"grasper-{init}-s{seed}-{stamp}.npz"
    if output.suffix != ".npz":
        raise typer.BadParameter("the weights file must end in .npz", param_hint="--output")
    if output.resolve() == DEFAULT_WEIGHTS.resolve():
        raise typer.BadParameter(
            f"{output} is the shipped default controller; write a new file instead",
            param_hint="--output",
        )
    if output.exists() and not force:
        raise typer.BadParameter(
            f"{output} exists; add --force to replace it", param_hint="--output"
        )
    return output


def train(
    output: Annotated[
        Path | None,
        typer.Option(
            help="Weights file to write (.npz; a .json record goes next to it). "
            "Default: a new file in the user's controller directory."
        ),
    ] = None,
    force: Annotated[
        bool,
        typer.Option(
            help="Write even if the set fails its specification check or --output exists."
        ),
    ] = False,
    plot: Annotated[
        Path | None, typer.Option(help="Write the loss curves of every layer to this image.")
    ] = None,
    epochs: Annotated[int, typer.Option(min=0, help="Training epochs per layer.")] = 50,
    examples: Annotated[int, typer.Option(min=10, help="Training examples per layer.")] = 10000,
    window: Annotated[int, typer.Option(min=1, help="Time steps per constant input series.")] = 50,
    batch: Annotated[int, typer.Option(min=1, help="Mini-batch size.")] = 200,
    lr: Annotated[float, typer.Option(min=0.0, help="Adam's initial step size.")] = 0.2,
    seed: Annotated[int, typer.Option(help="Random seed (data, initialisation).")] = 0,
    init: Annotated[
        str,
        typer.Option(help="'random' (conductances drawn at random) or 'analytic' (hand-derived)."),
    ] = "random",
    layers: Annotated[str, typer.Option(help="Comma-separated layers to train.")] = _LAYERS,
    grip_force: Annotated[
        float, typer.Option(min=0.0, help="Contact established: every jaw force above (N).")
    ] = 15.0,
    release_force: Annotated[
        float, typer.Option(min=0.0, help="Contact released: total jaw force below (N).")
    ] = 0.5,
    eval_examples: Annotated[int, typer.Option(min=100, help="End-to-end test examples.")] = 20000,
) -> None:
    """Train every layer of the grasper controller and write a new controller version."""
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
    from rich.table import Table

    from controllers.encoding import Thresholds
    from controllers.errors import ControllerError
    from controllers.training import TrainingConfig
    from controllers.weight_records import train_and_save

    console = Console()
    if init not in ("analytic", "random"):
        raise typer.BadParameter("init must be 'analytic' or 'random'", param_hint="--init")
    chosen = tuple(name.strip() for name in layers.split(",") if name.strip())
    unknown = set(chosen) - set(_LAYERS.split(","))
    if unknown:
        raise typer.BadParameter(f"unknown layers {sorted(unknown)}", param_hint="--layers")
    try:
        thresholds = Thresholds(grip_n=grip_force, release_n=release_force)
    except ControllerError as exc:
        raise typer.BadParameter(str(exc)) from None
    target = _output_path(output, init, seed, force)
    cfg = TrainingConfig(
        examples=examples,
        window=window,
        batch=batch,
        epochs=epochs,
        lr=lr,
        seed=seed,
        init=init,  # type: ignore[arg-type]
        layers=chosen,
        thresholds=thresholds,
    )
    with Progress(
        TextColumn("{task.description:<11}"),
        BarColumn(),
        TextColumn("epoch {task.completed:>3.0f}/{task.total:.0f}"),
        TextColumn("val error {task.fields[error]:.3e}"),
        TimeElapsedColumn(),
        console=console,
    ) as bar:
        tasks = {
            name: bar.add_task(name, total=max(epochs, 1), error=float("nan")) for name in chosen
        }

        def progress(layer: str, epoch: int, error: float) -> None:
            bar.update(tasks[layer], completed=epoch, error=error)

        record = train_and_save(cfg, target, progress, eval_examples, write_failing=force)
    table = Table(title="Held-out figures per layer")
    for col in ("layer", "seconds", "held-out"):
        table.add_column(col)
    for name, info in record["layers"].items():
        figures = ", ".join(f"{k} {v:.4g}" for k, v in info["held_out"].items())
        table.add_row(name, str(info["seconds"]), figures)
    console.print(table)
    console.print(
        "End to end: " + ", ".join(f"{k} {v:.4g}" for k, v in record["end_to_end"].items())
    )
    if plot is not None:
        from controllers.training_plot import plot_training

        plot_training(record, plot)
        console.print(f"Wrote the loss curves to {plot}")
    failures = record["specification"]["failures"]
    if failures and not force:
        console.print("[red]The trained set fails its specification check; not written:[/red]")
        for line in failures:
            console.print(f"  - {line}")
        console.print("Rerun with --force to keep it anyway (loading it then needs strict=False).")
        raise typer.Exit(1)
    if failures:
        console.print("[yellow]Warning: the set fails its specification check:[/yellow]")
        for line in failures:
            console.print(f"  - {line}")
    console.print(
        f"Wrote {target} (sha256 {record['sha256']}) in {record['training_wall_s']} s of training"
    )
