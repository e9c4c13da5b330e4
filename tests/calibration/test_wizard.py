"""The calibration wizard in headless Chromium on a real server, through to a trial."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import httpx
import pytest

from harness.server_process import ServerProcess, follow
from tests.calibration.synthetic import jaw_csv, jaw_rows
from tests.calibration.test_e2e_trials import STIFF, _contraction_at_grip

pytestmark = pytest.mark.slow


def _trial(server: ServerProcess) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    created = httpx.post(f"{server.url}/trials", json={"realtime": False, "seed": 3}).json()
    _, steps, end = follow(server, created["id"])
    return end["trial"], steps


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
        expect(page.locator("#figures figure svg")).to_have_count(3)
        expect(page.locator("#fit-summary")).to_contain_text("R² = 0.99")
        expect(page.locator("#data-table tbody tr")).to_have_count(396)

        page.fill("#note", "stiff jaws")
        page.click("#save-activate")
        expect(page.locator("#save-result")).to_contain_text(
            "Stored as profile jaw-1 (active", timeout=30_000
        )
        expect(page.locator("#active-profiles [data-kind=jaw]")).to_have_text("jaw: jaw-1")
        expect(page.locator("#profiles tr.active[data-id=jaw-1]")).to_have_count(1)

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
        expect(page.locator("#figures figure img")).to_have_count(2, timeout=30_000)
    finally:
        server.stop()
