"""``grasper serve``: the supervisor service (REST, WebSocket, dashboard, 3D view)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Annotated, Any

import typer

RIGS = ("sim", "virtual", "hardware")


def serve(
    rig: Annotated[
        str | None,
        typer.Option(
            help="rig beside the simulated one: sim, virtual (in-process firmwares) or hardware"
        ),
    ] = None,
    host: Annotated[str | None, typer.Option(help="address to bind [default: 127.0.0.1]")] = None,
    port: Annotated[int | None, typer.Option(help="TCP port [default: 8000]")] = None,
    db: Annotated[
        Path | None, typer.Option(help="SQLite trial log [default: data/grasper.sqlite]")
    ] = None,
    token: Annotated[
        str | None,
        typer.Option(help="bearer token required for mutations and streams (needed off loopback)"),
    ] = None,
    gantry: Annotated[str | None, typer.Option(help="serial port of the Marlin gantry")] = None,
    regulator: Annotated[
        str | None, typer.Option(help="serial port of the pressure regulator")
    ] = None,
    config: Annotated[
        Path | None, typer.Option(help="TOML settings file [default: ./grasper.toml if present]")
    ] = None,
    viewer: Annotated[bool | None, typer.Option(help="serve the viser 3D view")] = None,
) -> None:
    """Serve the dashboard and API on http://HOST:PORT (settings: CLI > GRASPER_* env > config)."""
    import uvicorn
    from pydantic import ValidationError

    from server.app import create_app
    from server.settings import CONFIG_ENV, ServerSettings

    if rig is not None and rig not in RIGS:
        raise typer.BadParameter(f"choose one of {', '.join(RIGS)}", param_hint="--rig")
    if config is not None:
        os.environ[CONFIG_ENV] = str(config)
    given: dict[str, Any] = {
        "rig": rig,
        "host": host,
        "port": port,
        "db": db,
        "token": token,
        "gantry_port": gantry,
        "regulator_port": regulator,
        "viewer": viewer,
    }
    try:
        settings = ServerSettings(**{k: v for k, v in given.items() if v is not None})
    except (ValidationError, FileNotFoundError) as exc:
        typer.secho(f"grasper serve: {_explain(exc)}", fg=typer.colors.RED, err=True)
        raise typer.Exit(2) from None
    typer.echo(
        f"grasper: dashboard on http://{settings.host}:{settings.port}  rigs:"
        f" {', '.join(settings.rigs)}  log: {settings.db}"
    )
    uvicorn.run(create_app(settings), host=settings.host, port=settings.port, log_level="info")


def _explain(exc: Exception) -> str:
    from pydantic import ValidationError

    if isinstance(exc, ValidationError):
        return "; ".join(
            str(e["msg"]).removeprefix("Value error, ")
            + (f" ({'.'.join(str(p) for p in e['loc'])})" if e["loc"] else "")
            for e in exc.errors()
        )
    return str(exc)
