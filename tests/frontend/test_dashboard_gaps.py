"""The dashboard's rig readings, compare bands, neuron addresses and grasp-mode form, in a
real browser (Debian's chromium through Playwright) on a real server."""

from __future__ import annotations

import re
import shutil
from pathlib import Path
from typing import Any
from urllib.parse import quote

import httpx
import pytest

from controllers.weights_io import WEIGHTS_DIR
from harness.server_process import ServerProcess, wait_status
from tests.frontend.test_bringup import position

pytestmark = pytest.mark.slow
READING = re.compile(r"muscle (-?[\d.]+),\s+jaws (-?[\d.]+), (-?[\d.]+), (-?[\d.]+) psig")


def test_the_idle_virtual_rig_shows_its_pressures_and_jogs_accumulate(
    virtual_rig_panel: tuple[Any, Any],
) -> None:
    from playwright.sync_api import expect

    _, virtual = virtual_rig_panel
    reading = virtual.locator(".reading")
    expect(reading).to_contain_text("idle reading at", timeout=60_000)
    jaws = [float(v) for v in READING.search(reading.inner_text()).groups()[1:]]  # type: ignore[union-attr]
    assert all(0.5 < p < 1.5 for p in jaws), jaws  # prepared to 1 psig and held
    x0, y0, z0 = position(reading.inner_text())

    out = virtual.locator(".bringup-out")
    virtual.locator("select[name=step]").select_option("1")
    for k in (1, 2):  # the kept rig: the second jog starts where the first ended
        virtual.get_by_role("button", name="jog y +").click()
        expect(out).to_contain_text("sent: G1 X", timeout=60_000)
        assert position(out.inner_text()) == pytest.approx((x0, y0 + k, z0), abs=0.01)
        expect(virtual.locator("button[data-action=home]")).to_be_enabled()
    expect(reading).to_contain_text(f"{y0 + 2:.3f}", timeout=10_000)  # polled again


def test_compare_shows_every_trials_bands_and_neurons_live_in_the_address(
    page: Any, tmp_path: Path
) -> None:
    from playwright.sync_api import expect

    server = ServerProcess(tmp_path / "log.sqlite").start()
    try:
        with server.client() as c:
            for seed in (0, 1):
                trial = c.post("/trials", json={"realtime": False, "seed": seed}).json()
                wait_status(c, trial["id"], {"succeeded", "failed"}, timeout=120)
        page.goto(f"{server.url}/?compare=1,2")
        expect(page.locator("#phase-table thead th")).to_contain_text(["#1 (s)", "#2 (s)"])
        page.wait_for_function("document.querySelector('#plot-command').dataset.bands")
        drawn = dict(
            b.split(":") for b in page.get_attribute("#plot-command", "data-bands").split(",")
        )
        assert set(drawn) == {"1", "2"} and all(int(n) >= 9 for n in drawn.values()), drawn
        expect(page.locator("#phase-table tbody tr").last).to_contain_text("total")

        page.goto(f"{server.url}/?trial=1")
        page.click("#explorer-box summary")
        boxes = page.locator("#explorer input[type=checkbox]")
        names = [boxes.nth(k).get_attribute("value") for k in (0, 3)]
        boxes.nth(0).check()
        boxes.nth(3).check()
        neurons = ",".join(quote(str(n), safe="") for n in names)  # obj_x+_far: %2B
        expect(page).to_have_url(f"{server.url}/?trial=1&neurons={neurons}")
        page.reload()
        expect(page.locator("#plot-neurons")).to_be_visible()
        checked = page.locator("#explorer input:checked")
        expect(checked).to_have_count(2)
        assert [checked.nth(k).get_attribute("value") for k in (0, 1)] == names
        expect(page.locator("#plot-neurons .u-legend .u-series")).to_have_count(3)  # t + 2
    finally:
        server.stop()


def test_a_trial_from_the_form_records_its_grasp_mode_and_controller_version(
    page: Any, tmp_path: Path
) -> None:
    from playwright.sync_api import expect

    mine = tmp_path / "controllers"
    mine.mkdir()
    for suffix in (".npz", ".json"):
        shutil.copy(WEIGHTS_DIR / f"grasper{suffix}", mine / f"mine{suffix}")
    env = {"GRASPER_CONTROLLERS_DIR": str(mine)}
    server = ServerProcess(tmp_path / "log.sqlite", env=env).start()
    try:
        page.goto(server.url)
        shipped = len(list(WEIGHTS_DIR.glob("*.npz")))  # and the user's "mine"
        expect(page.locator("select[name=controller] option")).to_have_count(shipped + 1)
        expect(page.locator("select[name=controller]")).to_have_value("grasper")
        speed = page.locator("input[name=closing_speed_mm_s]")
        expect(speed).to_be_hidden()
        page.select_option("select[name=grasp_mode]", "force-cap")
        expect(speed).to_be_visible()
        expect(page.locator("input[name=inhibit_gain]")).to_be_hidden()
        assert (speed.get_attribute("min"), speed.get_attribute("max")) == ("0.5", "50")
        speed.fill("3.5")
        page.select_option("select[name=controller]", "mine")
        page.uncheck("input[name=realtime]")
        page.click("#start")
        expect(page).to_have_url(f"{server.url}/?trial=1")
        trial = httpx.get(f"{server.url}/trials/1").json()
        assert trial["config"]["request"]["controller"] == "mine"
        assert trial["config"]["grasp_mode"] == {"name": "force-cap", "closing_speed_mm_s": 3.5}
        page.click("#settings-box summary")
        settings = page.locator("#settings-table")
        expect(settings).to_contain_text("controllermine")
        expect(settings).to_contain_text("grasp modeforce-cap (closing speed mm s 3.5)")

        speed.fill("80")  # outside the API's range: the browser holds the form back
        page.click("#start")
        assert speed.evaluate("e => e.validity.rangeOverflow")
        page.wait_for_timeout(500)
        assert httpx.get(f"{server.url}/trials").json()["total"] == 1
    finally:
        server.stop()
