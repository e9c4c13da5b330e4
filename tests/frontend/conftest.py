"""Browser-test fixtures: Debian's chromium through Playwright (never a downloaded browser)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]


@pytest.fixture
def browser() -> Iterator[Any]:
    if not CHROMIUM.exists():
        pytest.fail("Debian's chromium is missing: run `make system-deps`")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        yield browser
        browser.close()


@pytest.fixture
def virtual_rig_panel(browser: Any, tmp_path: Path) -> Iterator[tuple[Any, Any]]:
    """A server with the virtual rig, a 1280x800 page on it with the rig panel open, and
    that panel's virtual-rig box: ``(page, box)``."""
    from harness.server_process import ServerProcess

    server = ServerProcess(tmp_path / "log.sqlite", "--rig", "virtual").start()
    page = browser.new_page(viewport={"width": 1280, "height": 800})
    try:
        page.goto(server.url)
        page.click("#rig-box summary")
        yield page, page.locator("#rig-panel .rig[data-rig=virtual]")
    finally:
        page.close()
        server.stop()
