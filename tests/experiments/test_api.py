"""The experiments API of a real server: create (201), one at a time, progress on a
WebSocket, paged and filtered episodes, CSV, abort mid-run, resume, errors, the token."""

from __future__ import annotations

import csv
import io
import json
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest
from websockets.sync.client import connect

from controllers.grasp_modes import GRASP_MODES
from experiments import ExperimentStore
from harness.server_process import ServerProcess
from sim.sweep import episode_seeds

pytestmark = pytest.mark.slow
TOKEN = "experiment-token-42"
AUTH = {"Authorization": f"Bearer {TOKEN}"}


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[ServerProcess]:
    server = ServerProcess(tmp_path_factory.mktemp("exp") / "log.sqlite", "--token", TOKEN)
    server.start()
    yield server
    server.stop()
    assert "Traceback" not in server.log.read_text()


def _progress(server: ServerProcess, experiment_id: int) -> list[dict[str, Any]]:
    messages = []
    with connect(
        f"{server.ws_url}/experiments/{experiment_id}/progress",
        additional_headers=AUTH,
        open_timeout=10,
    ) as ws:
        while True:
            messages.append(json.loads(ws.recv(timeout=240)))
            if messages[-1]["type"] == "end":
                return messages


def _wait_done(c: httpx.Client, experiment_id: int, at_least: int) -> dict[str, Any]:
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline:
        body = c.get(f"/experiments/{experiment_id}").json()
        if body["episodes_done"] >= at_least or body["status"] != "running":
            return body
        time.sleep(0.2)
    raise TimeoutError(body)


def test_an_experiment_runs_in_the_background_and_reports_progress(server: ServerProcess) -> None:
    with server.client() as c:
        body = {"episodes": 3, "seed": 5, "max_time_s": 8.0, "workers": 1}
        assert c.post("/experiments", json=body).status_code == 401
        created = c.post("/experiments", json=body, headers=AUTH)
        assert created.status_code == 201, created.text
        experiment = created.json()
        assert experiment["status"] == "running" and experiment["config"]["episodes"] == 3
        busy = c.post("/experiments", json=body, headers=AUTH)
        assert busy.status_code == 409 and busy.json()["error"] == "experiment_busy"
        messages = _progress(server, experiment["id"])
        assert messages[-1]["experiment"]["status"] == "finished"
        assert {m["type"] for m in messages[:-1]} <= {"progress"}
        counts = [m["experiment"]["episodes_done"] for m in messages[:-1]]
        assert counts == sorted(counts) and messages[-1]["experiment"]["episodes_done"] == 3
        page = c.get(f"/experiments/{experiment['id']}/episodes", params={"limit": 2}).json()
        assert page["total"] == 3 and [e["seed"] for e in page["items"]] == episode_seeds(5, 3)[:2]
        assert (
            c.get(
                f"/experiments/{experiment['id']}/episodes", params={"outcome": "success"}
            ).json()["total"]
            == 0
        )  # 8 s is too short to place anything
        rows = list(
            csv.DictReader(io.StringIO(c.get(f"/experiments/{experiment['id']}/episodes.csv").text))
        )
        assert [int(r["seed"]) for r in rows] == episode_seeds(5, 3)
        listed = c.get("/experiments").json()
        assert listed["items"][0]["id"] == experiment["id"] and listed["total"] >= 1


def test_abort_mid_run_keeps_what_finished_and_resume_completes(server: ServerProcess) -> None:
    with server.client() as c:
        body = {"episodes": 40, "seed": 6, "max_time_s": 4.0, "workers": 1}
        experiment = c.post("/experiments", json=body, headers=AUTH).json()
        _wait_done(c, experiment["id"], 1)
        aborted = c.post(f"/experiments/{experiment['id']}/abort", headers=AUTH).json()
        assert aborted["status"] == "aborted", aborted
        assert 1 <= aborted["episodes_done"] < 40
        assert (
            f"the {aborted['episodes_done']} of 40 episodes that finished are kept"
            in aborted["reason"]
        )
        again = c.post(f"/experiments/{experiment['id']}/abort", headers=AUTH).json()
        assert again["status"] == "aborted"
        resumed = c.post(f"/experiments/{experiment['id']}/resume", headers=AUTH)
        assert resumed.status_code == 200 and resumed.json()["status"] == "running"
        final = _wait_done(c, experiment["id"], 40)
        if final["status"] == "running":
            final = _progress(server, experiment["id"])[-1]["experiment"]
        assert final["status"] == "finished" and final["episodes_done"] == 40, final["reason"]


@pytest.mark.parametrize(
    ("body", "field"),
    [
        ({"episodes": -1}, "episodes"),
        ({"episodes": 5, "seed": 1.5}, "seed"),
        ({"episodes": 5, "ranges": {"mass_kg": [0.1, 80]}}, "ranges.mass_kg"),
        ({"episodes": 5, "workers": 64}, "workers"),
        ({"episodes": 5, "engine": "local", "address": "10.0.0.1:6379"}, "address"),
        ({"episodes": 5, "grasp_mode": "squeeze"}, "grasp_mode"),
        (
            {"episodes": 5, "grasp_mode": {"name": "force-cap", "closing_speed_mm_s": 0}},
            "grasp_mode",
        ),
        ({"episodes": 5, "force_sensing": "optical"}, "force_sensing"),
        ({"episodes": 5, "controller": "nosuch"}, "controller"),
        ({"episodes": 5, "controller": "/etc/passwd"}, "controller"),
        ({"episodes": 5, "controller": {"name": "a\u0000b"}}, "controller"),
        ({"episodes": 5, "crush_force_n": [20, 5]}, "crush_force_n"),
        ({"episodes": 5, "yield_force_n": 0}, "yield_force_n"),
    ],
)
def test_bad_requests_are_422_naming_the_field(
    server: ServerProcess, body: dict[str, Any], field: str
) -> None:
    with server.client() as c:
        answer = c.post("/experiments", json=body, headers=AUTH)
    assert answer.status_code == 422, answer.text
    assert field in [d["field"] for d in answer.json()["detail"]]


def test_unknown_experiment_and_unreachable_ray(server: ServerProcess) -> None:
    with server.client() as c:
        missing = c.get("/experiments/999")
        assert missing.status_code == 404 and missing.json()["error"] == "experiment_not_found"
        assert c.post("/experiments/999/abort", headers=AUTH).status_code == 404
        started = time.monotonic()
        ray = c.post(
            "/experiments",
            json={"episodes": 2, "engine": "ray", "address": "127.0.0.1:9"},
            headers=AUTH,
        )
        assert time.monotonic() - started < 10
        assert ray.status_code == 409 and "cannot reach the Ray cluster" in ray.json()["message"]


def test_stopping_the_server_aborts_its_experiment_and_keeps_the_episodes(tmp_path: Path) -> None:
    server = ServerProcess(tmp_path / "log.sqlite").start()
    try:
        with server.client() as c:
            body = {"episodes": 50, "seed": 8, "max_time_s": 4.0, "workers": 1}
            experiment = c.post("/experiments", json=body).json()
            _wait_done(c, experiment["id"], 1)
    finally:
        server.stop()
    store = ExperimentStore(tmp_path / "log.sqlite")
    deadline = time.monotonic() + 60
    while store.get(experiment["id"]).status == "running" and time.monotonic() < deadline:
        time.sleep(0.2)
    row = store.get(experiment["id"])
    assert row.status == "aborted"
    assert (row.reason or "").startswith("the server that started it stopped; the ")
    assert row.done == len(store.done_indices(experiment["id"])) >= 1


def test_options_list_the_controllers_modes_and_settings_are_stored(
    server: ServerProcess,
) -> None:
    with server.client() as c:
        options = c.get("/experiments/options").json()
        assert options["grasp_modes"] == list(GRASP_MODES)
        assert options["force_sensing"] == ["contact", "proxy"]
        assert "grasper" in options["controllers"] and options["engines"] == ["local", "ray"]
        bad = c.get("/experiments", params={"grasp_mode": "squeeze"})
        assert bad.status_code == 422 and bad.json()["detail"][0]["field"] == "grasp_mode"
        body = {"episodes": 2, "seed": 3, "max_time_s": 3.0, "workers": 1,
                "grasp_mode": {"name": "force-cap", "closing_speed_mm_s": 4},
                "force_sensing": "proxy", "crush_force_n": [5, 20]}  # fmt: skip
        created = c.post("/experiments", json=body, headers=AUTH)
        assert created.status_code == 201, created.text
        experiment = _progress(server, created.json()["id"])[-1]["experiment"]
        config = experiment["config"]
        assert config["grasp_mode"] == {"name": "force-cap", "closing_speed_mm_s": 4.0}
        assert config["force_sensing"] == "proxy" and config["crush_force_n"] == [5.0, 20.0]
        assert experiment["crushed"] == 0 and experiment["crushed_rate"] == 0.0
        capped = c.get("/experiments", params={"grasp_mode": "force-cap"}).json()["items"]
        assert [e["id"] for e in capped] == [experiment["id"]]
        episodes = c.get(
            f"/experiments/{experiment['id']}/episodes", params={"crushed": "false"}
        ).json()
        assert episodes["total"] == 2
        assert all(5 <= e["crush_force_n"] <= 20 and e["crushed"] == 0 for e in episodes["items"])
        crushed = c.get(f"/experiments/{experiment['id']}/episodes", params={"crushed": "true"})
        assert crushed.json()["total"] == 0
