"""``grasper serve``: the supervisor service (REST, WebSocket, dashboard, 3D view).

Before anything starts, it binds the HTTP port, takes the database's lock and checks (and
migrates) the database; any failure there, or in the supervisor's own start-up (marking
left-over trials interrupted on a full disk, say), prints one line naming the cause and
exits 2.
"""

from __future__ import annotations

import os
import socket
import tomllib
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from server.settings import ServerSettings

if TYPE_CHECKING:
    from server.db_lock import DatabaseLock

RIGS = ("sim", "virtual", "hardware")
KEEP_ALIVE_S = 5
MAX_CONNECTIONS = 200
MAX_HEADER_BYTES = 16 * 1024
"""h11 (not httptools, which has no bound) refuses a request line and headers above this."""


def _default(name: str) -> str:
    """The setting's default as ``--help`` shows it (the settings are the one source)."""
    field = ServerSettings.model_fields[name]
    value = field.default_factory() if field.default_factory else field.default  # type: ignore[call-arg]
    return "none" if value is None or value == [] else str(value).lower()


def serve(
    rig: Annotated[
        str | None,
        typer.Option(
            help="rig beside the simulated one: sim, virtual (in-process firmwares) or hardware",
            show_default=_default("rig"),
        ),
    ] = None,
    host: Annotated[
        str | None, typer.Option(help="address to bind", show_default=_default("host"))
    ] = None,
    port: Annotated[
        int | None, typer.Option(help="TCP port (0: any free one)", show_default=_default("port"))
    ] = None,
    db: Annotated[
        Path | None, typer.Option(help="SQLite trial log", show_default=_default("db"))
    ] = None,
    token: Annotated[
        str | None,
        typer.Option(
            help="bearer token for mutations and streams (needed off loopback); visible in"
            " ps: prefer GRASPER_TOKEN or --token-file",
            show_default=_default("token"),
        ),
    ] = None,
    token_file: Annotated[
        Path | None,
        typer.Option(help="file holding the bearer token", show_default=_default("token_file")),
    ] = None,
    allowed_host: Annotated[
        list[str] | None,
        typer.Option(
            help="another Host name clients use to reach this server (repeatable); loopback"
            " names and the bound host are always allowed",
            show_default=_default("allowed_hosts"),
        ),
    ] = None,
    gantry: Annotated[
        str | None,
        typer.Option(help="serial port of the Marlin gantry", show_default=_default("gantry_port")),
    ] = None,
    regulator: Annotated[
        str | None,
        typer.Option(
            help="serial port of the pressure regulator", show_default=_default("regulator_port")
        ),
    ] = None,
    config: Annotated[
        Path | None,
        typer.Option(help="TOML settings file", show_default="./grasper.toml if present"),
    ] = None,
    viewer: Annotated[
        bool | None,
        typer.Option(help="serve the viser 3D view (loopback only)", show_default="on"),
    ] = None,
    viewer_port: Annotated[
        int | None,
        typer.Option(
            help="first port tried by the 3D view (the next free one if taken)",
            show_default=_default("viewer_port"),
        ),
    ] = None,
) -> None:
    """Serve the dashboard and API on http://HOST:PORT (settings: CLI > GRASPER_* env > config)."""
    import uvicorn
    from pydantic import ValidationError

    from server.app import create_app
    from server.errors import StartupRefused
    from server.settings import CONFIG_ENV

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
        "token_file": token_file,
        "allowed_hosts": allowed_host or None,
        "gantry_port": gantry,
        "regulator_port": regulator,
        "viewer": viewer,
        "viewer_port": viewer_port,
    }
    try:
        settings = ServerSettings(**{k: v for k, v in given.items() if v is not None})
        sock, lock = _prepare(settings)
    except (ValidationError, OSError, tomllib.TOMLDecodeError, StartupRefused) as exc:
        typer.secho(f"grasper serve: {_explain(exc)}", fg=typer.colors.RED, err=True)
        raise typer.Exit(2) from None
    bound_port = sock.getsockname()[1]
    typer.echo(
        f"grasper: dashboard on http://{settings.host}:{bound_port}  rigs:"
        f" {', '.join(settings.rigs)}  log: {settings.db}"
    )
    app = create_app(settings)
    server = uvicorn.Server(
        uvicorn.Config(
            app,
            log_level="info",
            http="h11",
            h11_max_incomplete_event_size=MAX_HEADER_BYTES,
            timeout_keep_alive=KEEP_ALIVE_S,
            limit_concurrency=MAX_CONNECTIONS,
        )
    )
    try:
        server.run(sockets=[sock])
    except KeyboardInterrupt:
        pass  # uvicorn re-raises the SIGINT it handled; the shutdown has completed
    except SystemExit:
        pass  # uvicorn exits 3 when the start-up failed: the check below says why, exit 2
    finally:
        lock.release()
    if not server.started:
        if app.state.startup_refused is not None:  # the supervisor's own start-up failed
            typer.secho(
                f"grasper serve: {app.state.startup_refused}", fg=typer.colors.RED, err=True
            )
        raise typer.Exit(2)


def _prepare(settings: ServerSettings) -> tuple[socket.socket, DatabaseLock]:
    """Bind the port, check the database (read-only), take its lock, migrate it.

    A refused database is left exactly as it was (not even a lock file beside it); every
    step is undone when a later one fails.
    """
    from server.db import check, connect
    from server.db_lock import DatabaseLock
    from server.listen import bind_listener

    sock = bind_listener(settings.host, settings.port)
    try:
        check(settings.db)
        lock = DatabaseLock.acquire(settings.db)
        try:
            connect(settings.db, migrate=True).close()
        except BaseException:
            lock.release()
            raise
    except BaseException:
        sock.close()
        raise
    return sock, lock


def _explain(exc: Exception) -> str:
    from pydantic import ValidationError

    if isinstance(exc, ValidationError):
        return "; ".join(
            str(e["msg"]).removeprefix("Value error, ")
            + (f" ({'.'.join(str(p) for p in e['loc'])})" if e["loc"] else "")
            for e in exc.errors()
        )
    if isinstance(exc, tomllib.TOMLDecodeError):
        return f"the config file {_config_file()} is not valid TOML: {exc}"
    return str(exc)


def _config_file() -> str:
    from server.settings import CONFIG_ENV, DEFAULT_CONFIG_FILE

    return os.environ.get(CONFIG_ENV) or str(DEFAULT_CONFIG_FILE)
