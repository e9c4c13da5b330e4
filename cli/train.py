"""``grasper train``: layer-wise BPTT training of the grasper SNS (Table 1 defaults)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

_LAYERS = "receptor,detector,transition,command,inter,gate,motor"


def train(
    output: Annotated[
        Path | None,
        typer.Option(help="Weights file to write (.npz; a .json record goes next to it)."),
    ] = None,
    epochs: Annotated[int, typer.Option(min=0, help="Training epochs per layer.")] = 50,
    examples: Annotated[int, typer.Option(min=10, help="Training examples per layer.")] = 10000,
    window: Annotated[int, typer.Option(min=1, help="Time steps per constant input series.")] = 50,
    batch: Annotated[int, typer.Option(min=1, help="Mini-batch size.")] = 200,
    lr: Annotated[float, typer.Option(min=0.0, help="Adam learning rate.")] = 1e-4,
    seed: Annotated[int, typer.Option(help="Random seed (data, initialisation).")] = 0,
    init: Annotated[
        str, typer.Option(help="'analytic' (hand-derived conductances, fine-tuned) or 'random'.")
    ] = "analytic",
    layers: Annotated[str, typer.Option(help="Comma-separated layers to train.")] = _LAYERS,
    grip_force: Annotated[
        float, typer.Option(min=0.0, help="Contact established: every jaw force above (N).")
    ] = 15.0,
    release_force: Annotated[
        float, typer.Option(min=0.0, help="Contact released: total jaw force below (N).")
    ] = 0.5,
    eval_examples: Annotated[int, typer.Option(min=100, help="End-to-end test examples.")] = 20000,
) -> None:
    """Train every layer of the grasper controller and write its weights."""
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
    from rich.table import Table

    from controllers.encoding import Thresholds
    from controllers.errors import ControllerError
    from controllers.training import TrainingConfig, train_and_save
    from controllers.weights_io import DEFAULT_WEIGHTS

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
    target = output if output is not None else DEFAULT_WEIGHTS
    with Progress(
        TextColumn("{task.description:<11}"),
        BarColumn(),
        TextColumn("epoch {task.completed:>3.0f}/{task.total:.0f}"),
        TextColumn("val loss {task.fields[loss]:.3e}"),
        TimeElapsedColumn(),
        console=console,
    ) as bar:
        tasks = {
            name: bar.add_task(name, total=max(epochs, 1), loss=float("nan")) for name in chosen
        }

        def progress(layer: str, epoch: int, loss: float) -> None:
            bar.update(tasks[layer], completed=epoch, loss=loss)

        record = train_and_save(cfg, target, progress, eval_examples=eval_examples)
    table = Table(title="Held-out accuracy per layer")
    for col in ("layer", "best epoch", "held-out"):
        table.add_column(col)
    layer_info = record["layers"]
    assert isinstance(layer_info, dict)
    for name, info in layer_info.items():
        figures = ", ".join(f"{k} {v:.4g}" for k, v in info["held_out"].items())
        table.add_row(name, str(info["best_epoch"]), figures)
    console.print(table)
    e2e = record["end_to_end"]
    assert isinstance(e2e, dict)
    console.print("End to end: " + ", ".join(f"{k} {v:.4g}" for k, v in e2e.items()))
    console.print(
        f"Wrote {target} (sha256 {record['sha256']}) in {record['training_wall_s']} s of training"
    )
