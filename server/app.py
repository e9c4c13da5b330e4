"""The FastAPI application factory; its lifespan owns the supervisor (rigs and database).

A supervisor that cannot start (its trial log cannot be written while it marks left-over
trials interrupted, say) is a ``StartupRefused``: the lifespan keeps it in
``app.state.startup_refused`` and hands the server no traceback, and ``grasper serve``
prints the one-line reason and exits 2. A request that meets a corrupt database page
marks the trial log corrupt (``/health`` then says so and new trials get 503).

The API documentation (``/docs``, Swagger UI; ``/redoc``) loads its scripts from the
installed ``fastapi-offline`` package under ``/docs-assets``, so it works without internet.
"""

from __future__ import annotations

import socket
import sqlite3
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from importlib import resources

import fastapi_offline
from fastapi import FastAPI, Request
from fastapi.openapi.docs import get_redoc_html, get_swagger_ui_html
from fastapi.responses import FileResponse, HTMLResponse, JSONResponse
from fastapi.staticfiles import StaticFiles
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from frontend.vendor import uplot_files
from server import http_errors
from server.db import is_corruption
from server.errors import LogUnavailable, StartupRefused
from server.request_guard import WILDCARD_HOSTS, RequestGuard, allowed_host_names
from server.routers import (
    bringup,
    calibrations,
    controller,
    controllers,
    experiments,
    figures,
    health,
    notes,
    rig,
    stream,
    trials,
    viewer,
)
from server.settings import ServerSettings
from server.supervisor import Supervisor, software_version

STATIC_DIR = resources.files("frontend") / "static"
DOCS_ASSETS = resources.files(fastapi_offline) / "static"


def create_app(settings: ServerSettings | None = None) -> FastAPI:
    settings = settings or ServerSettings()  # type: ignore[call-arg]  # from env and file

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        try:
            supervisor = await Supervisor.start(settings)
        except (StartupRefused, LogUnavailable, sqlite3.Error, OSError) as exc:
            refused = exc if isinstance(exc, StartupRefused) else StartupRefused(_cause(exc))
            app.state.startup_refused = refused
            raise refused from None
        app.state.supervisor = supervisor
        try:
            yield
        finally:
            await supervisor.stop()

    app = FastAPI(
        title="SNS grasper supervisor",
        version=software_version(),
        description="Trials of the SNS-controlled soft grasper on simulated, virtual and"
        " hardware rigs; every control step logged. Mutations and streams need"
        " `Authorization: Bearer <token>` when the server runs with a token.",
        lifespan=lifespan,
        docs_url=None,
        redoc_url=None,
    )
    app.state.settings = settings
    app.state.startup_refused = None
    http_errors.install(app)
    app.add_exception_handler(sqlite3.DatabaseError, _database_error)
    for module in (
        notes,
        figures,
        controller,
        controllers,
        viewer,
        trials,
        stream,
        rig,
        bringup,
        health,
        calibrations,
        experiments,
    ):
        app.include_router(module.router)
    app.mount("/static", StaticFiles(directory=str(STATIC_DIR)), name="static")
    app.mount("/vendor/uplot", uplot_files(), name="uplot")
    app.mount("/docs-assets", StaticFiles(directory=str(DOCS_ASSETS)), name="docs-assets")
    app.add_middleware(
        RequestGuard,
        hosts=allowed_host_names(
            settings.host, settings.allowed_hosts, (socket.gethostname(), socket.getfqdn())
        ),
        any_address=settings.host in WILDCARD_HOSTS,
        max_body=settings.max_body_bytes,
        body_timeout_s=settings.body_timeout_s,
    )
    app.add_middleware(QuietRefusal)

    @app.get("/docs", include_in_schema=False)
    def swagger_ui() -> HTMLResponse:
        return get_swagger_ui_html(
            openapi_url="/openapi.json",
            title=f"{app.title} - API",
            swagger_js_url="/docs-assets/swagger-ui-bundle.js",
            swagger_css_url="/docs-assets/swagger-ui.css",
            swagger_favicon_url="/docs-assets/favicon.png",
        )

    @app.get("/redoc", include_in_schema=False)
    def redoc() -> HTMLResponse:
        return get_redoc_html(
            openapi_url="/openapi.json",
            title=f"{app.title} - API",
            redoc_js_url="/docs-assets/redoc.standalone.js",
            redoc_favicon_url="/docs-assets/favicon.png",
            with_google_fonts=False,
        )

    @app.get("/", include_in_schema=False)
    def dashboard() -> FileResponse:
        return FileResponse(str(STATIC_DIR / "index.html"))

    return app


def _cause(exc: BaseException) -> str:
    if isinstance(exc, LogUnavailable):
        return f"cannot start: {exc.message}"
    return f"cannot start: {type(exc).__name__}: {exc}"


def _database_error(request: Request, exc: Exception) -> JSONResponse:
    """503 for any database error; corruption also marks the trial log corrupt."""
    assert isinstance(exc, sqlite3.DatabaseError)
    if is_corruption(exc):
        why = request.app.state.supervisor.store.note_corruption(exc)
        return http_errors.error_response(503, "log_unavailable", why)
    return http_errors._log_error(request, exc)


class QuietRefusal:
    """ASGI middleware: a refused start-up reaches the server without its traceback."""

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "lifespan":
            await self.app(scope, receive, send)
            return

        async def quiet(message: Message) -> None:
            if message["type"] == "lifespan.startup.failed":
                refused = scope["app"].state.startup_refused
                if refused is not None:
                    message = {"type": message["type"], "message": ""}
            await send(message)

        await self.app(scope, receive, quiet)
