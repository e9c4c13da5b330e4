"""The dashboard's static files, and where the browser libraries installed by npm live.

The charting library (uPlot) is not committed: ``make`` runs ``npm ci`` from the
repository's ``package.json`` and ``package-lock.json``, which installs it under
``node_modules/`` beside this package; ``GRASPER_VENDOR_DIR`` points elsewhere.
"""

from __future__ import annotations

import os
from pathlib import Path


def node_modules_dir() -> Path:
    """The ``node_modules`` folder the dashboard's libraries are served from."""
    configured = os.environ.get("GRASPER_VENDOR_DIR")
    if configured:
        return Path(configured)
    return Path(__file__).resolve().parent.parent / "node_modules"


def uplot_dir() -> Path:
    return node_modules_dir() / "uplot" / "dist"
