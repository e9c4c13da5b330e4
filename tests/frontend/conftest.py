"""Fixtures of the dashboard's browser tests (the browser itself: harness/browser.py)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from harness.server_process import ServerProcess


@pytest.fixture
def virtual_rig_panel(browser: Any, tmp_path: Path) -> Iterator[tuple[Any, Any]]:
    """A server with the virtual rig, a 1280x800 page on it with the rig panel open, and
    that panel's virtual-rig box: ``(page, box)``."""
    server = ServerProcess(tmp_path / "log.sqlite", "--rig", "virtual").start()
    page = browser.new_page(viewport={"width": 1280, "height": 800})
    try:
        page.goto(server.url)
        page.click("#rig-box summary")
        yield page, page.locator("#rig-panel .rig[data-rig=virtual]")
    finally:
        page.close()
        server.stop()
