"""``grasper controllers list``: the controller versions (shipped and trained) and their figures."""

from __future__ import annotations

import json
from typing import Annotated

import typer

app = typer.Typer(help="Controller versions: named weight sets with their records.")


@app.command("list")
def list_controllers(
    as_json: Annotated[bool, typer.Option("--json", help="Print JSON instead of a table.")] = False,
) -> None:
    """List every controller version with its checksum, origin, evaluation figures and
    status: ``ok``, or why loading it is refused (corrupt, fails specification, no record)."""
    from controllers.versions import list_versions, user_dir

    versions = [v.summary() for v in list_versions()]
    if as_json:
        typer.echo(json.dumps(versions, indent=2))
        return
    from rich.console import Console
    from rich.table import Table

    table = Table(title=f"Controller versions (yours in {user_dir()})")
    for col in ("name", "where", "origin", "sha256", "phase acc.", "motor max mm", "status"):
        table.add_column(col)
    for v in versions:
        e2e = v["end_to_end"]
        where = "shipped" + (", default" if v["default"] else "") if v["shipped"] else "user"
        table.add_row(
            v["name"],
            where,
            str(v["origin"]),
            str(v["sha256"] or "")[:12],
            f"{e2e.get('phase_accuracy', float('nan')):.5f}",
            f"{e2e.get('motor_max_error_mm', float('nan')):.3g}",
            v["status"] if v["status"] == "ok" else f"[red]{v['status']}[/red]",
        )
    Console().print(table)


def register(root: typer.Typer) -> None:
    root.add_typer(app, name="controllers")
