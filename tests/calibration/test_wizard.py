"""The calibration wizard in headless Chromium on a real server, through to a trial."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import httpx
import pytest

from harness.server_process import ServerProcess, follow
from tests.calibration.synthetic import PAPER_JAW_PRESSURES, jaw_csv, jaw_rows
from tests.calibration.test_e2e_trials import STIFF, _contraction_at_grip
from tests.frontend.test_dashboard import legend_value

pytestmark = pytest.mark.slow


def _series(page: Any, plot: str) -> Any:
    return page.locator(f"#plot-{plot} .u-legend .u-series")


def _hover(page: Any, plot: str, fraction: float) -> tuple[float, str]:
    """Hover a plot at a fraction of its width: the x read-out and the chart's legend."""
    page.locator(f"#plot-{plot}").scroll_into_view_if_needed()
    over = page.locator(f"#plot-{plot} .u-over").bounding_box()
    page.mouse.move(over["x"] + over["width"] * fraction, over["y"] + over["height"] / 2)
    return float(legend_value(page, plot, 0)), plot


def _assert_uplot_plots(page: Any, series: dict[str, int]) -> None:
    """The wizard's plots are uPlot charts (not server SVG), with these series counts + x."""
    from playwright.sync_api import expect

    expect(page.locator("#figures .uplot")).to_have_count(len(series))
    expect(page.locator("#figures svg, #figures img")).to_have_count(0)
    for plot, count in series.items():
        expect(_series(page, plot)).to_have_count(count + 1)


def _trial(server: ServerProcess) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    created = httpx.post(f"{server.url}/trials", json={"realtime": False, "seed": 3}).json()
    _, steps, end = follow(server, created["id"])
    return end["trial"], steps


def _hover_reads_the_stored_fit(page: Any, server: ServerProcess) -> None:
    """Hover read-outs are the API's fit: k = dF/dl per pressure, the force curves, PNG."""
    plots = httpx.get(f"{server.url}/calibrations/jaw-1").json()["statistics"]["plots"]
    grid = plots["indentation_mm"]
    l_, plot = _hover(page, "stiffness", 0.6)
    at = min(range(len(grid)), key=lambda i: abs(grid[i] - l_))
    assert abs(grid[at] - l_) < 1e-3
    for k, curve in enumerate(plots["curves"]):
        shown = float(legend_value(page, plot, k + 1))
        assert shown == pytest.approx(curve["stiffness_n_per_mm"][at], rel=0.01, abs=0.01)
    # Repeats at the largest indentation are drawn: the x scale runs past them.
    assert float(page.get_attribute("#plot-residuals-indentation", "data-xmax") or 0) > grid[-1]
    over = page.locator("#plot-stiffness .u-over").bounding_box()
    y = over["y"] + over["height"] / 2
    full = float(page.get_attribute("#plot-stiffness", "data-xmax") or 0)
    page.mouse.move(over["x"] + over["width"] * 0.2, y)
    page.mouse.down()
    page.mouse.move(over["x"] + over["width"] * 0.5, y, steps=5)
    page.mouse.up()  # drag: zoom in
    assert float(page.get_attribute("#plot-stiffness", "data-xmax") or 0) < 0.7 * full
    page.mouse.dblclick(over["x"] + over["width"] * 0.5, y)  # double-click: reset
    assert float(page.get_attribute("#plot-stiffness", "data-xmax") or 0) == pytest.approx(full)
    with page.expect_download() as png:
        page.click("#plot-stiffness .png")
    assert Path(png.value.path()).read_bytes()[:4] == b"\x89PNG"


def test_upload_fit_activate_then_a_trial_uses_it(page: Any, tmp_path: Path) -> None:
    from playwright.sync_api import expect

    data = tmp_path / "stiff-jaw.csv"
    data.write_text(jaw_csv(jaw_rows(STIFF, noise_n=0.02)))
    server = ServerProcess(tmp_path / "log.sqlite").start()
    try:
        before, before_steps = _trial(server)
        page.goto(server.url)
        page.click("#calibration-link")
        expect(page.locator("#active-profiles [data-kind=jaw]")).to_have_text("jaw: paper-eq7")

        page.fill("#data-table tbody tr:first-child input[data-col=pressure_psig]", "1")
        page.click("#fit")  # typed data: refused, naming what is missing
        expect(page.locator("#data-error")).to_contain_text(
            "missing column(s) indentation, force", timeout=30_000
        )
        for row in (1, 2, 3):
            cells = f"#data-table tbody tr:nth-child({row})"
            page.fill(f"{cells} input[data-col=pressure_psig]", "1")
            page.fill(f"{cells} input[data-col=indentation_mm]", str(row))
            page.fill(f"{cells} input[data-col=force_n]", str(2 * row))
        page.click("#fit")
        expect(page.locator("#data-error")).to_contain_text(
            "1 pressure(s) (1 psig)", timeout=30_000
        )

        page.set_input_files("#file", str(data))
        # The fit and its figures take a few seconds on a loaded machine.
        expect(page.locator("#preview")).to_contain_text("Read 396 rows", timeout=60_000)
        expect(page.locator("#coefficients tr")).to_have_count(7)
        expect(page.locator("#comparison tr")).to_have_count(4)
        pressures = len(PAPER_JAW_PRESSURES)
        _assert_uplot_plots(
            page,
            {
                "fit": 2 * pressures,  # data points and fitted curve per pressure
                "residuals-indentation": 1,
                "residuals-pressure": 1,
                "stiffness": pressures,
            },
        )
        expect(page.locator("#fit-summary")).to_contain_text("R² = 0.99")
        expect(page.locator("#data-table tbody tr")).to_have_count(396)

        page.fill("#note", "stiff jaws")
        page.click("#save-activate")
        expect(page.locator("#save-result")).to_contain_text(
            "Stored as profile jaw-1 (active", timeout=30_000
        )
        expect(page.locator("#active-profiles [data-kind=jaw]")).to_have_text("jaw: jaw-1")
        expect(page.locator("#profiles tr.active[data-id=jaw-1]")).to_have_count(1)
        _hover_reads_the_stored_fit(page, server)

        after, after_steps = _trial(server)
        assert after["config"]["calibration_profiles"]["jaw"] == "jaw-1"
        assert before["config"]["calibration_profiles"]["jaw"] == "paper-eq7"
        assert _contraction_at_grip(after_steps) < _contraction_at_grip(before_steps) - 0.5

        page.click("#jaw-run")  # the simulated load tester measures the active (stiff) jaw
        expect(page.locator("#jaw-run-status")).to_contain_text("jaw jaw-1")
        expect(page.locator("#jaw-run-status")).to_contain_text("stored as jaw-2", timeout=120_000)
        expect(page.locator("#profiles tr[data-id=jaw-2]")).to_have_count(1)
        run_fit = httpx.get(f"{server.url}/calibrations/jaw-2").json()["fit"]["coefficients"]
        assert run_fit["c1"] == pytest.approx(STIFF.a, rel=0.05)

        page.click("#profiles tr[data-id=paper-eq7] button.activate")
        expect(page.locator("#active-profiles [data-kind=jaw]")).to_have_text("jaw: paper-eq7")
    finally:
        server.stop()


def test_a_muscle_sweep_from_the_wizard(page: Any, tmp_path: Path) -> None:
    from playwright.sync_api import expect

    server = ServerProcess(tmp_path / "log.sqlite").start()
    try:
        page.goto(f"{server.url}/static/calibration.html")
        expect(page.locator("#sweep-rig option")).to_have_count(1)
        page.select_option("#sweep-source", "operator")
        page.fill("#sweep-stop", "3.5")
        page.fill("#sweep-settle", "0.2")
        page.fill("#sweep-readings", "1")
        page.click("#sweep-start-button")
        for step, diameter in enumerate((93.0, 92.0, 90.0, 88.0, 87.0, 86.5, 86.0, 85.0)):
            expect(page.locator("#sweep-status")).to_contain_text(
                f"waiting_for_readings · step {step + 1} of 8"
            )
            page.fill("#operator-inputs input", str(diameter))
            page.click("#sweep-submit")
        expect(page.locator("#sweep-status")).to_contain_text("finished", timeout=20_000)
        expect(page.locator("#sweep-status")).to_contain_text("stored as muscle-1")
        expect(page.locator("#profiles tr[data-id=muscle-1]")).to_have_count(1)
        expect(page.locator("#figures .uplot")).to_have_count(2, timeout=30_000)
        _assert_uplot_plots(page, {"fit": 3, "residuals": 1})  # step means, Eq. 9, monotone
        means = httpx.get(f"{server.url}/calibrations/muscle-1").json()["statistics"]["plots"]
        dr, plot = _hover(page, "residuals", 0.5)
        at = min(range(8), key=lambda i: abs(means["steps"]["contraction_mm"][i] - dr))
        assert means["steps"]["contraction_mm"][at] == pytest.approx(dr, abs=1e-3)
        shown = float(legend_value(page, plot, 1))
        assert shown == pytest.approx(means["steps"]["residuals_psig"][at], abs=0.01)
    finally:
        server.stop()
