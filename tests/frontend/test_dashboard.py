"""The dashboard in a real browser (Debian's chromium through Playwright) on a real server."""

from __future__ import annotations

import os
import re
import shutil
from pathlib import Path
from typing import Any

import httpx
import pytest

from harness.server_process import ServerProcess

pytestmark = pytest.mark.slow
ROOT = Path(__file__).resolve().parents[2]


def num(page: Any, selector: str, attr: str) -> float:
    return float(page.get_attribute(selector, attr) or 0)


def legend_value(page: Any, plot: str, series: int) -> str:
    """The hover read-out of series ``series`` (0 = time) in a plot's legend."""
    return str(
        page.locator(f"#plot-{plot} .u-legend .u-series")
        .nth(series)
        .locator(".u-value")
        .inner_text()
    )


def test_live_trial_from_the_form_then_zoom_hover_links_notes_and_estop(
    browser: Any, tmp_path: Path
) -> None:
    from playwright.sync_api import expect

    server = ServerProcess(tmp_path / "log.sqlite", viewer=True).start()
    page = browser.new_page(viewport={"width": 1280, "height": 800}, accept_downloads=True)
    try:
        page.goto(server.url)
        expect(page.locator("#rig-status .chip")).to_have_text("sim: idle")
        expect(page.locator("select[name=object] option")).not_to_have_count(1)

        page.fill("input[name=ox]", "0.6")  # refused: the form names the field
        page.click("#start")
        expect(page.locator("#form-error")).to_contain_text("object_position")
        page.fill("input[name=ox]", "0")

        page.click("#start")  # real time: watch it live, then abort it
        expect(page.locator("#trial-status")).to_contain_text("running")
        expect(page).to_have_url(f"{server.url}/?trial=1")
        page.wait_for_function("Number(document.querySelector('#plot-forces').dataset.points) > 20")
        points, draws = (
            num(page, "#plot-forces", "data-points"),
            num(page, "#plot-forces", "data-draws"),
        )
        page.wait_for_timeout(800)
        assert num(page, "#plot-forces", "data-points") >= points + 4, "live plot stopped growing"
        assert num(page, "#plot-forces", "data-draws") > draws
        live_t = num(page, "#diagram svg", "data-t")
        page.wait_for_function(
            f"Number(document.querySelector('#diagram svg').dataset.t) > {live_t}"
        )
        page.click("#abort")
        expect(page.locator("#trial-status")).to_contain_text("aborted")

        page.uncheck("input[name=realtime]")  # a custom cylinder, as fast as possible
        page.select_option("select[name=object]", "custom")
        page.select_option("select[name=shape]", "cylinder")
        page.fill("input[name=mass_g]", "120")
        page.fill("input[name=max_duration_s]", "90")
        page.click("#start")
        expect(page.locator("#trial-status")).to_contain_text("succeeded", timeout=90_000)
        expect(page).to_have_url(f"{server.url}/?trial=2")
        trial = httpx.get(f"{server.url}/trials/2").json()
        assert trial["config"]["request"]["object"]["shape"] == "cylinder"
        assert trial["config"]["request"]["options"]["max_duration_s"] == 90
        expect(page.locator("#trial-status")).to_have_text(f"succeeded · {trial['steps']} steps")
        rows = page.locator("#phase-table tbody tr")
        expect(rows).to_have_count(9)
        expect(rows.nth(2)).to_contain_text("3IIIclose_grasper")
        assert page.locator("#phase-table").bounding_box()["y"] < 800  # above the fold
        expect(page.locator("#summary-table tbody tr").nth(2)).to_have_text("reached phase IX✓")

        # zoom by dragging, read a value by hovering, the cursor is shared, dblclick resets
        page.locator("#plot-forces").scroll_into_view_if_needed()
        over = page.locator("#plot-forces .u-over").bounding_box()
        full = num(page, "#plot-forces", "data-xmax")
        y = over["y"] + over["height"] / 2
        page.mouse.move(over["x"] + over["width"] * 0.3, y)
        page.mouse.down()
        page.mouse.move(over["x"] + over["width"] * 0.7, y, steps=5)
        page.mouse.up()
        assert num(page, "#plot-forces", "data-xmax") < 0.8 * full
        page.mouse.move(over["x"] + over["width"] * 0.5, y)
        t = float(legend_value(page, "forces", 0))
        steps = httpx.get(f"{server.url}/trials/2/steps?limit=2000").json()["steps"]
        step = min(steps, key=lambda s: abs(s["t"] - t))
        assert abs(step["t"] - t) < 0.051
        assert abs(float(legend_value(page, "forces", 1)) - step["f1"]) < 0.01
        assert legend_value(page, "command", 0) == legend_value(page, "forces", 0)
        page.mouse.dblclick(over["x"] + over["width"] * 0.5, y)
        assert num(page, "#plot-forces", "data-xmax") == pytest.approx(full)
        entry = page.locator("#plot-forces .u-legend .u-series").nth(1)
        entry.click()
        expect(entry).to_have_class("u-series u-off")

        with page.expect_download() as png:
            page.click("#plot-forces .png")
        assert Path(png.value.path()).read_bytes()[:4] == b"\x89PNG"
        with page.expect_download() as csv:
            page.click("#csv-link")
        assert Path(csv.value.path()).read_text().count("\n") == trial["steps"] + 1
        svg = page.request.get(server.url + str(page.get_attribute("#svg-link", "href")))
        assert svg.ok and "<svg" in svg.text()

        page.fill("#note", "cylinder 120 g, clean lift")
        page.click("#note-form button")
        expect(page.locator("#note-status")).to_contain_text("saved")
        expect(page.locator("#trial-rows tr[data-id='2'] td.note")).to_have_text(
            "cylinder 120 g, clean lift"
        )
        page.fill("#trials-table input[data-key=note]", "clean")
        expect(page.locator("#trial-rows tr")).to_have_count(1)
        page.fill("#trials-table input[data-key=note]", "")
        page.fill("#trials-table input[data-key=sim]", ">20")
        expect(page.locator("#trial-rows tr")).to_have_count(1)
        page.fill("#trials-table input[data-key=sim]", "")
        page.click("#trials-table button[data-key=status]")  # aborted before succeeded
        expect(page.locator("#trial-rows tr").first).to_have_attribute("data-id", "1")

        page.screenshot(path=str(tmp_path / "trial-view-1280.png"))
        viewer = page.get_attribute("#viewer-panel a", "href")
        assert viewer is not None and httpx.get(viewer).status_code == 200

        page.click("#estop")
        expect(page.locator("#notice")).to_contain_text("e-stop: stopped sim")
    finally:
        page.close()
        server.stop()


def test_replay_and_comparison_by_address(browser: Any, tmp_path: Path) -> None:
    from playwright.sync_api import expect

    server = ServerProcess(tmp_path / "log.sqlite", viewer=True).start()
    page = browser.new_page(viewport={"width": 1920, "height": 1080})
    try:
        with server.client() as c:
            for body in ({"realtime": False}, {"realtime": False, "object": "cylinder", "seed": 3}):
                c.post("/trials", json={**body, "queue": True}).raise_for_status()
            for tid in (1, 2):
                deadline_ok = False
                for _ in range(600):
                    if c.get(f"/trials/{tid}").json()["status"] not in ("queued", "running"):
                        deadline_ok = True
                        break
                    page.wait_for_timeout(200)
                assert deadline_ok, f"trial {tid} did not finish"
            durations = {
                tid: {
                    p["phase"]: p["duration_s"]
                    for p in c.get(f"/trials/{tid}").json()["summary"]["phases"]
                }
                for tid in (1, 2)
            }
        page.goto(f"{server.url}/?trial=1")  # a replay: move the cursor from the code's side
        expect(page.locator("#trial-status")).to_contain_text("succeeded")
        page.wait_for_function(
            "Number(document.querySelector('#plot-position').dataset.points) > 200"
        )
        page.click("#viewer-panel button.load")  # the scene loads on request
        page.wait_for_timeout(1500)  # let the embedded 3D view draw its first frames
        shot = tmp_path / "dashboard.png"  # the trial view, as in the README
        page.screenshot(path=str(shot))
        assert shot.stat().st_size > 20_000
        if os.environ.get("GRASPER_UPDATE_SCREENSHOT") == "1":
            shutil.copy(shot, ROOT / "docs" / "dashboard.png")
        over = page.locator("#plot-position .u-over").bounding_box()
        page.mouse.move(over["x"] + over["width"] * 0.25, over["y"] + 20)
        first = float(page.get_attribute("#view", "data-cursor") or "nan")
        page.mouse.move(over["x"] + over["width"] * 0.75, over["y"] + 20)
        cursor = float(page.get_attribute("#view", "data-cursor") or "nan")
        assert cursor > first
        assert num(page, "#diagram svg", "data-t") == pytest.approx(cursor, abs=0.051)
        with server.client() as c:
            replay = c.get("/trials/1/steps?limit=2000").json()
        step = min(replay["steps"], key=lambda s: abs(s["t"] - cursor))
        k = replay["neuron_names"].index("lift_object")
        shown = num(page, "#diagram [data-name=lift_object] circle", "data-activity")
        assert shown == pytest.approx(step["activities"][k], abs=0.001)
        expect(page.locator("#viewer-panel iframe")).to_have_attribute("src", re.compile("http"))
        page.wait_for_function(  # the 3D scene follows the cursor
            "(t) => Math.abs(Number(document.querySelector('#viewer-panel').dataset.t) - t) < 0.01",
            arg=step["t"],
        )
        scene = httpx.get(f"{server.url}/viewer").json()
        assert scene["mode"] == "replay" and scene["trial_id"] == 1
        assert scene["grasper"] == pytest.approx([step["x_g"], step["y_g"], step["z_g"]], abs=1e-6)
        slider = page.frame_locator("#viewer-panel iframe").get_by_role("slider")
        expect(slider).not_to_have_attribute("aria-disabled", "true")
        slider.focus()  # the scene's own slider moves the dashboard's cursor
        slider.press("Home")
        page.wait_for_function("Number(document.querySelector('#view').dataset.cursor) < 0.051")
        for _ in range(3):
            slider.press("ArrowRight")
        page.wait_for_function(
            "Math.abs(Number(document.querySelector('#view').dataset.cursor) - 0.3) < 0.051"
        )

        expect(page.locator("#plot-neurons")).to_be_hidden()  # the explorer plots any neuron
        page.click("#explorer-box summary")
        page.check("#explorer input[value=obj_far]")
        page.locator("#diagram [data-name=Jaw_c]").click()
        expect(page.locator("#plot-neurons .u-legend .u-series")).to_have_count(3)
        expect(page.locator("#plot-neurons .u-legend")).to_contain_text("Jaw c")
        page.screenshot(path=str(tmp_path / "network.png"), full_page=True)

        page.locator("#trial-rows tr[data-id='2'] input.cmp").click()
        picked = "neurons=obj_far,Jaw_c"  # the explorer's selection stays in the address
        expect(page).to_have_url(f"{server.url}/?compare=1,2&{picked}")
        expect(page.locator("#trial-title")).to_have_text("Comparing trials 1, 2")
        row = page.locator("#phase-table tbody tr").nth(2)  # phase III
        cells = row.locator("td")
        expect(cells.nth(1)).to_have_text("close_grasper")
        assert float(cells.nth(2).inner_text()) == pytest.approx(durations[1][3], abs=0.051)
        assert float(cells.nth(3).inner_text()) == pytest.approx(durations[2][3], abs=0.051)
        diff = durations[2][3] - durations[1][3]
        assert float(cells.nth(4).inner_text()) == pytest.approx(diff, abs=0.11)
        page.select_option("#align", "3")
        expect(page).to_have_url(f"{server.url}/?compare=1,2&align=3&{picked}")
        page.wait_for_function("Number(document.querySelector('#plot-forces').dataset.xmin) < 0")
        page.go_back()
        expect(page).to_have_url(f"{server.url}/?compare=1,2&{picked}")
        page.goto(f"{server.url}/?compare=2,1&align=3")
        expect(page.locator("#trial-title")).to_have_text("Comparing trials 2, 1")
        page.screenshot(path=str(tmp_path / "compare.png"))
    finally:
        page.close()
        server.stop()


def test_rig_panel_shows_the_virtual_rigs_devices_pressures_and_estop(
    virtual_rig_panel: tuple[Any, Any], tmp_path: Path
) -> None:
    from playwright.sync_api import expect

    page, virtual = virtual_rig_panel
    expect(virtual).to_contain_text("devices open per trial")
    expect(virtual).to_contain_text("no events")
    page.select_option("select[name=rig]", "virtual")
    page.click("#start")
    expect(virtual).to_contain_text("running trial 1", timeout=30_000)
    expect(virtual.locator(".devices li")).to_have_count(2)
    expect(virtual.locator(".devices")).to_contain_text("gantry")
    expect(virtual.locator(".devices")).to_contain_text("regulator")
    expect(virtual.locator(".devices")).not_to_contain_text("not connected")
    expect(virtual.locator(".pressures")).to_contain_text("psig (t = ", timeout=10_000)
    first = virtual.locator(".pressures").inner_text()
    expect(virtual.locator(".pressures")).not_to_have_text(first, timeout=10_000)
    page.screenshot(path=str(tmp_path / "rig-panel.png"))
    page.click("#estop")
    expect(page.locator("#notice")).to_contain_text("aborted trials: [1]")
    expect(virtual.locator(".events li").first).to_contain_text("estop (trial 1)")
    expect(virtual).to_contain_text("idle")
