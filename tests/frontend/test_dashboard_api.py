"""The endpoints behind the dashboard, on a real server with a token: the served uPlot, the
trial notes (SQLite, migration 0003), the SVG/PDF figures and the controller's network."""

from __future__ import annotations

import sqlite3
import time
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest

from harness.server_process import ServerProcess

TOKEN = "dashboard-token-1"
AUTH = {"Authorization": f"Bearer {TOKEN}"}


@pytest.fixture(scope="module")
def served(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[ServerProcess, int]]:
    server = ServerProcess(tmp_path_factory.mktemp("dash") / "log.sqlite", "--token", TOKEN)
    server.start()
    try:
        with server.client() as c:
            trial = c.post("/trials", json={"realtime": False}, headers=AUTH).json()["id"]
            deadline = time.monotonic() + 120
            while c.get(f"/trials/{trial}").json()["status"] in ("queued", "running"):
                assert time.monotonic() < deadline, "the sim trial did not finish"
                time.sleep(0.2)
        yield server, trial
    finally:
        server.stop()


def test_the_page_loads_uplot_from_the_server_not_the_internet(
    served: tuple[ServerProcess, int],
) -> None:
    server, _ = served
    page = httpx.get(server.url).text
    assert "/vendor/uplot/uPlot.min.css" in page and "https://" not in page
    js = httpx.get(f"{server.url}/vendor/uplot/uPlot.esm.js")
    assert js.status_code == 200 and "javascript" in js.headers["content-type"]
    assert "export { uPlot as default }" in js.text
    assert httpx.get(f"{server.url}/static/plot.js").status_code == 404


def test_notes_need_the_token_and_are_stored_in_sqlite(served: tuple[ServerProcess, int]) -> None:
    server, trial = served
    with server.client() as c:
        assert c.put(f"/trials/{trial}/note", json={"note": "x"}).status_code == 401
        assert c.get(f"/trials/{trial}/note").json()["note"] == ""
        put = c.put(f"/trials/{trial}/note", json={"note": "  good grip, seed 0 "}, headers=AUTH)
        assert put.status_code == 200 and put.json()["note"] == "good grip, seed 0"
        assert put.json()["updated_at"] is not None
        assert c.get("/notes").json() == {str(trial): "good grip, seed 0"}
        with sqlite3.connect(server.db) as db:
            rows = db.execute("SELECT trial_id, note FROM trial_notes").fetchall()
        assert rows == [(trial, "good grip, seed 0")]
        too_long = c.put(f"/trials/{trial}/note", json={"note": "n" * 4001}, headers=AUTH)
        assert too_long.status_code == 422 and too_long.json()["detail"][0]["field"] == "note"
        assert c.get(f"/trials/{trial}/note").json()["note"] == "good grip, seed 0"
        missing = c.put("/trials/9999/note", json={"note": "x"}, headers=AUTH)
        assert missing.status_code == 404 and missing.json()["error"] == "trial_not_found"
        cleared = c.put(f"/trials/{trial}/note", json={"note": ""}, headers=AUTH).json()
        assert cleared["updated_at"] is None and c.get("/notes").json() == {}


def test_figures_render_the_trial_and_a_comparison(served: tuple[ServerProcess, int]) -> None:
    server, trial = served
    with server.client() as c:
        svg = c.get(f"/trials/{trial}/figure.svg")
        assert svg.status_code == 200 and svg.headers["content-type"] == "image/svg+xml"
        assert "<svg" in svg.text and f"trial {trial} (sim, cube, seed 0" in svg.text
        assert "15 N grip" in svg.text and "close_grasper" in svg.text
        pdf = c.get(f"/trials/{trial}/figure.pdf?compare={trial}")
        assert pdf.status_code == 200 and pdf.content.startswith(b"%PDF")
        bad = c.get(f"/trials/{trial}/figure.svg?compare=1,a")
        assert bad.status_code == 422 and bad.json()["detail"][0]["field"] == "compare"
        assert c.get(f"/trials/{trial}/figure.svg?compare=9999").status_code == 404
        assert c.get(f"/trials/{trial}/figure.png").status_code == 422


def test_the_network_matches_what_every_step_logs(served: tuple[ServerProcess, int]) -> None:
    server, trial = served
    with server.client() as c:
        net = c.get("/controller/network").json()
        steps = c.get(f"/trials/{trial}/steps?limit=1").json()
    names = [layer["name"] for layer in net["layers"]]
    assert names == [
        "sensors", "receptor", "detector", "transition", "command", "inter", "gate", "motor",
    ]  # fmt: skip
    recorded = [n for layer in net["layers"] if layer["recorded"] for n in layer["neurons"]]
    assert sorted(recorded) == sorted(steps["neuron_names"])
    neurons = {n for layer in net["layers"] for n in layer["neurons"]}
    assert all(s["pre"] in neurons and s["post"] in neurons for s in net["synapses"])
    kinds = {s["kind"] for s in net["synapses"]}
    assert {"excitatory", "inhibitory"} <= kinds
    assert [p["roman"] for p in net["phases"]][-1] == "IX"
    assert net["phases"][2]["name"] == "close_grasper"


def test_missing_libraries_are_named_with_the_command_that_installs_them(tmp_path: Path) -> None:
    server = ServerProcess(tmp_path / "log.sqlite", env={"GRASPER_VENDOR_DIR": str(tmp_path)})
    server.start()
    try:
        missing = httpx.get(f"{server.url}/vendor/uplot/uPlot.esm.js")
        assert missing.status_code == 503 and "npm ci" in missing.json()["message"]
        assert httpx.get(f"{server.url}/health").status_code == 200
    finally:
        server.stop()
