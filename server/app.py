"""The FastAPI application factory; its lifespan owns the supervisor (rigs and database)."""

from __future__ import annotations

from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from importlib import resources

from fastapi import FastAPI
from fastapi.responses import FileResponse
from fastapi.staticfiles import StaticFiles

from frontend.vendor import uplot_files
from server import http_errors
from server.routers import controller, figures, health, notes, rig, stream, trials, viewer
from server.settings import ServerSettings
from server.supervisor import Supervisor, software_version

STATIC_DIR = resources.files("frontend") / "static"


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
    )
    app.state.settings = settings
    http_errors.install(app)
    for module in (notes, figures, controller, viewer, trials, stream, rig, health):
        app.include_router(module.router)
    app.mount("/static", StaticFiles(directory=str(STATIC_DIR)), name="static")
    app.mount("/vendor/uplot", uplot_files(), name="uplot")

    @app.get("/", include_in_schema=False)
    def dashboard() -> FileResponse:
        return FileResponse(str(STATIC_DIR / "index.html"))

    return app
