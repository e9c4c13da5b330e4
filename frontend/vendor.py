"""The dashboard's browser libraries as installed by npm, served by the app.

The charting library (uPlot) is not committed: ``make`` runs ``npm ci`` from the
repository's ``package.json`` and ``package-lock.json``, which installs it under
``node_modules/`` beside this package (``GRASPER_VENDOR_DIR`` names another
``node_modules``). When it is missing the server still runs, and every request for it is
answered 503 with the command that installs it, which the page shows.
"""

from __future__ import annotations

import os
from pathlib import Path

from starlette.responses import JSONResponse
from starlette.staticfiles import StaticFiles
from starlette.types import ASGIApp, Receive, Scope, Send

MISSING = "the dashboard's libraries are not installed: run `make` (it runs `npm ci`)"


def node_modules_dir() -> Path:
    configured = os.environ.get("GRASPER_VENDOR_DIR")
    if configured:
        return Path(configured)
    return Path(__file__).resolve().parent.parent / "node_modules"


def uplot_dir() -> Path:
    return node_modules_dir() / "uplot" / "dist"


async def _missing(scope: Scope, receive: Receive, send: Send) -> None:
    response = JSONResponse(
        {"error": "not_installed", "message": f"{MISSING}; looked in {uplot_dir()}"},
        status_code=503,
    )
    await response(scope, receive, send)


def uplot_files() -> ASGIApp:
    """The app to mount at ``/vendor/uplot``: the installed files, or the 503 above."""
    folder = uplot_dir()
    return StaticFiles(directory=folder) if folder.is_dir() else _missing
