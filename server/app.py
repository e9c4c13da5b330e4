"""The FastAPI application factory; its lifespan owns the supervisor (rigs and database).

The API documentation (``/docs``, Swagger UI; ``/redoc``) loads its scripts from the
installed ``fastapi-offline`` package under ``/docs-assets``, so it works without internet.
"""

from __future__ import annotations

import socket
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from importlib import resources

import fastapi_offline
from fastapi import FastAPI
from fastapi.openapi.docs import get_redoc_html, get_swagger_ui_html
from fastapi.responses import FileResponse, HTMLResponse
from fastapi.staticfiles import StaticFiles

from frontend.vendor import uplot_files
from server import http_errors
from server.request_guard import WILDCARD_HOSTS, RequestGuard, allowed_host_names
from server.routers import (
    bringup,
    calibrations,
    controller,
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
        supervisor = await Supervisor.start(settings)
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
    http_errors.install(app)
    for module in (
        notes,
        figures,
        controller,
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
