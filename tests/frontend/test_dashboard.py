"""The dashboard in a real browser (Debian's chromium through Playwright) on a real server."""

from __future__ import annotations

import os
import shutil
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest

from harness.server_process import ServerProcess

pytestmark = pytest.mark.slow
CHROMIUM = Path("/usr/bin/chromium")
ROOT = Path(__file__).resolve().parents[2]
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
def page(tmp_path: Path) -> Iterator[object]:
    if not CHROMIUM.exists():
        pytest.fail("Debian's chromium is missing: run `make system-deps`")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        page = browser.new_page(viewport={"width": 1400, "height": 950})
        yield page
        browser.close()


def draws(page: object, plot: str) -> int:
    return int(page.get_attribute(f"#plot-{plot}", "data-draws") or 0)  # type: ignore[attr-defined]


def test_dashboard_runs_watches_aborts_and_compares_trials(page: object, tmp_path: Path) -> None:
    from playwright.sync_api import Page, expect

    assert isinstance(page, Page)
    server = ServerProcess(tmp_path / "log.sqlite", viewer=True).start()
    try:
        page.goto(server.url)
        expect(page.locator("#rig-status .chip")).to_have_text("sim: idle")
        expect(page.locator("#object-select option")).not_to_have_count(0)

        page.fill("input[name=ox]", "0.6")
        page.click("#start")
        expect(page.locator("#form-error")).to_contain_text("object_position")
        page.fill("input[name=ox]", "0")

        page.click("#start")  # real time: watch it live, then abort it
        expect(page.locator("#trial-status")).to_contain_text("running")
        page.wait_for_function(
            "Number(document.querySelector('#plot-command').dataset.points) > 160"
        )
        before = draws(page, "forces")
        page.wait_for_timeout(600)
        assert draws(page, "forces") > before, "plots stopped updating during the live trial"
        page.click("#abort")
        expect(page.locator("#trial-status")).to_contain_text("aborted")
        aborted_id = page.locator("#trial-rows tr").first.get_attribute("data-id")

        page.uncheck("input[name=realtime]")
        page.click("#start")
        expect(page.locator("#trial-status")).to_contain_text("succeeded", timeout=60_000)
        expect(page.locator("#phase-table tr")).to_have_count(10)
        done_id = page.locator("#trial-rows tr").first.get_attribute("data-id")
        stored = httpx.get(f"{server.url}/trials/{done_id}").json()["steps"]
        expect(page.locator("#trial-status")).to_have_text(f"succeeded · {stored} steps")

        page.locator(f"#trial-rows tr[data-id='{aborted_id}'] td").first.click()  # replay
        stored = httpx.get(f"{server.url}/trials/{aborted_id}").json()["steps"]
        expect(page.locator("#trial-status")).to_have_text(f"aborted · {stored} steps")
        page.locator(f"#trial-rows tr[data-id='{done_id}'] td").first.click()
        expect(page.locator("#trial-status")).to_contain_text("succeeded")
        page.locator(f"#trial-rows tr[data-id='{aborted_id}'] input.cmp").click()
        expect(page.locator("#compare-note")).to_contain_text(f"trial {aborted_id}")
        page.wait_for_timeout(500)
        csv = page.get_attribute("#csv-link", "href")
        assert csv is not None and httpx.get(server.url + csv).status_code == 200
        viewer = page.get_attribute("#viewer-link", "href")
        assert viewer is not None and httpx.get(viewer).status_code == 200
        shot = tmp_path / "dashboard.png"
        page.screenshot(path=str(shot), full_page=True)
        assert shot.stat().st_size > 20_000
        if os.environ.get("GRASPER_UPDATE_SCREENSHOT") == "1":
            shutil.copy(shot, ROOT / "docs" / "dashboard.png")

        page.click("#estop")
        expect(page.locator("#form-error")).to_contain_text("e-stop: stopped sim")
    finally:
        server.stop()
