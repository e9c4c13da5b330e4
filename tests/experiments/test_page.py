"""The experiments page in a real browser (Debian's chromium) on a real server: start an
experiment, watch it finish, read the bed map, bins and failures, replay a failure."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import httpx
import pytest

from controllers.grasp_modes import GRASP_MODES
from harness.server_process import ServerProcess

pytestmark = pytest.mark.slow
ROOT = Path(__file__).resolve().parents[2]


def test_experiment_page_maps_outcomes_and_replays_a_failure(
    page: object,
    tmp_path: Path,
) -> None:
    from playwright.sync_api import Page, expect

    assert isinstance(page, Page)
    server = ServerProcess(tmp_path / "log.sqlite").start()
    try:
        page.goto(server.url)
        page.click("a[href='/static/experiments.html']")
        page.fill("input[name=episodes]", "-2")
        page.click("#start")
        expect(page.locator("#form-error")).to_contain_text("episodes")
        # seed 0: episodes 2 and 3 place their object within 26 s, 0 and 1 need longer
        page.fill("input[name=episodes]", "4")
        page.fill("input[name=max_time_s]", "26")
        page.fill("input[name=workers]", "2")
        expect(page.locator("#grasp-mode option")).to_have_count(len(GRASP_MODES))
        page.select_option("#force-sensing", "proxy")
        page.fill("input[name=yield_force_n]", "900")
        page.click("#start")
        expect(page.locator("#experiment-status")).to_have_text("finished", timeout=180_000)
        expect(page.locator("#experiment-settings")).to_contain_text(
            "mode original, proxy sensing, controller grasper ("
        )
        expect(page.locator("#experiment-settings")).to_contain_text("yield force 900 N")
        page.select_option("#colour-by", "grasp_attempts")
        expect(page.locator("#bed-map")).to_have_attribute("data-colour-by", "grasp_attempts")
        page.select_option("#mode-filter", "force-cap")
        expect(page.locator("#experiment-rows tr")).to_have_count(0)
        page.select_option("#mode-filter", "")
        expect(page.locator("#experiment-rows tr")).to_have_count(1)
        expect(page.locator("#bed-map")).to_have_attribute("data-points", "4")
        for name in ("mass", "size", "friction", "height"):
            bins = page.get_attribute(f"#bin-{name}", "data-bins")
            assert bins is not None and 1 <= int(bins) <= 4
        expect(page.locator("#progress-text")).to_contain_text("4 / 4, success 50 %")
        expect(page.locator("#failures tbody tr")).to_have_count(1)
        expect(page.locator("#failures tbody tr td").first).to_have_text("2")
        expect(page.locator("#failed-episodes tbody tr")).to_have_count(2)
        shot = tmp_path / "experiments.png"
        page.screenshot(path=str(shot), full_page=True)
        assert shot.stat().st_size > 20_000
        if os.environ.get("GRASPER_UPDATE_SCREENSHOT") == "1":
            shutil.copy(shot, ROOT / "docs" / "experiments.png")
        episode = httpx.get(f"{server.url}/experiments/1/episodes").json()["items"][0]
        page.locator("#failed-episodes tbody tr[data-idx='0']").click()
        page.wait_for_url(f"{server.url}/")
        trial = httpx.get(f"{server.url}/trials").json()["items"][0]
        task = episode["task"]
        assert trial["config"]["task"]["object_position"] == task["object_position"]
        assert trial["config"]["task"]["seed"] == task["seed"]
        assert trial["config"]["task"]["object"]["yield_force_n"] == 900
    finally:
        server.stop()
