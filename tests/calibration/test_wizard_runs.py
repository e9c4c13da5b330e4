"""The wizard's jaw indentation runs in headless Chromium on a real server with the virtual
rig: the simulated load tester with pause, redo and resume, then the operator-guided run
on the virtual rig, its force readings typed into the page (Eq. 7 at the pressure the page
shows), paused, a point redone, through to the stored profile and its plots."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import httpx
import pytest

from devices.calibration import JawCalibration
from harness.server_process import ServerProcess

pytestmark = pytest.mark.slow
PAPER = JawCalibration()
STATUS = "#jaw-run-status"


def _start(page: Any, rig: str, pressures: str, depth: str, step: str, settle: str = "") -> None:
    page.select_option("#jaw-run-rig", rig)
    page.fill("#jaw-run-pressures", pressures)
    page.fill("#jaw-run-depth", depth)
    page.fill("#jaw-run-step-size", step)
    page.fill("#jaw-run-settle", settle)
    page.click("#jaw-run")


def _sim_run_with_controls(page: Any) -> None:
    from playwright.sync_api import expect

    _start(page, "sim", "0, 1, 2.5", "5", "0.5")
    expect(page.locator(STATUS)).to_contain_text("measuring", timeout=30_000)
    page.click("#jaw-run-pause")
    expect(page.locator(STATUS)).to_contain_text("paused · point", timeout=30_000)
    page.fill("#jaw-run-redo-pressure-value", "0")
    page.click("#jaw-run-redo-pressure")
    expect(page.locator("#jaw-run-table tr:nth-child(2) td:nth-child(4)")).to_have_text("")
    page.click("#jaw-run-resume")
    expect(page.locator(STATUS)).to_contain_text("stored as jaw-1", timeout=120_000)
    expect(page.locator("#jaw-run-controls")).to_be_hidden()
    expect(page.locator("#profiles tr[data-id=jaw-1]")).to_have_count(1)


def _asked(page: Any, point: int, of: int) -> None:
    """Wait until the page asks for the force at ``point``."""
    from playwright.sync_api import expect

    step = page.locator("#jaw-step-text")
    expect(step).to_contain_text(f"Point {point + 1} of {of}:", timeout=30_000)
    expect(step).to_contain_text("enter the force", timeout=30_000)


def _type_force(page: Any) -> None:
    """Type Eq. 7 at the pressure and the indentation the page shows."""
    box = page.locator("#jaw-step")
    held = float(box.get_attribute("data-held") or "nan")
    depth = float(box.get_attribute("data-depth") or "nan")
    page.fill("#jaw-operator-inputs input", f"{PAPER.force(held, depth):.6f}")
    page.click("#jaw-run-submit")


def _enter_force(page: Any, point: int, of: int) -> None:
    _asked(page, point, of)
    _type_force(page)


def test_jaw_runs_from_the_wizard(page: Any, tmp_path: Path) -> None:
    from playwright.sync_api import expect

    server = ServerProcess(tmp_path / "log.sqlite", "--rig", "virtual").start()
    try:
        page.goto(f"{server.url}/static/calibration.html")
        expect(page.locator("#jaw-run-rig option")).to_have_count(2)
        _sim_run_with_controls(page)

        _start(page, "virtual", "0, 0.5, 1, 1.8, 2.5", "4", "1", settle="0.5")
        expect(page.locator("#jaw-step")).to_be_visible(timeout=30_000)
        for point in range(5):
            _enter_force(page, point, 20)
        _asked(page, 5, 20)
        page.click("#jaw-run-pause")
        _type_force(page)  # the point under way is taken, then the run holds
        expect(page.locator(STATUS)).to_contain_text("paused · point 6 of 20")
        expect(page.locator(STATUS)).to_contain_text("live 0.5")
        page.click("#jaw-run-resume")
        _enter_force(page, 6, 20)
        page.fill("#jaw-run-redo-point-index", "2")
        page.click("#jaw-run-redo-point")
        _enter_force(page, 2, 20)  # back at 0 psig for point 2, then on from point 7
        for point in range(7, 20):
            _enter_force(page, point, 20)
        expect(page.locator(STATUS)).to_contain_text("stored as jaw-2", timeout=60_000)
        expect(page.locator("#figures .uplot")).to_have_count(4, timeout=30_000)
        profile = httpx.get(f"{server.url}/calibrations/jaw-2").json()
        assert len(profile["data"]) == 20
        coefficients = profile["fit"]["coefficients"]
        fitted = JawCalibration(*(coefficients[f"c{k}"] for k in range(1, 7)))
        for p in (0.0, 0.5, 1.0, 1.8, 2.5):
            for depth in (1.0, 2.5, 4.0):
                assert fitted.force(p, depth) == pytest.approx(PAPER.force(p, depth), rel=0.01)
    finally:
        server.stop()
