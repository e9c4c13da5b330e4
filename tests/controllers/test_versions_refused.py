"""Broken controller versions are refused everywhere a version is chosen, with the reason:
``grasper sim`` (one run and sweeps), ``POST /trials`` and ``POST /experiments`` (422
naming the controller, nothing stored) on a real server, and ``grasper controllers list``
shows why; a good copy beside them still runs and is recorded with its trial."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from controllers.weights_io import sha256_of
from harness.server_process import ServerProcess, wait_status
from tests.controllers import broken_versions

GRASPER = str(Path(sys.executable).with_name("grasper"))


@pytest.fixture
def mine(tmp_path: Path) -> dict[str, Path]:
    return broken_versions.install(tmp_path / "mine")


def _grasper(mine: dict[str, Path], *args: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "GRASPER_CONTROLLERS_DIR": str(mine["lab-copy"].parent)}
    return subprocess.run([GRASPER, *args], capture_output=True, text=True, timeout=300, env=env)


def test_list_shows_why_a_version_would_be_refused(mine: dict[str, Path]) -> None:
    out = _grasper(mine, "controllers", "list", "--json")
    assert out.returncode == 0, out.stderr
    status = {v["name"]: (v["status"], v["specification_passed"]) for v in json.loads(out.stdout)}
    assert status["lab-copy"] == status["grasper"] == ("ok", True)
    assert status["tampered"] == ("corrupt", False)
    assert status["failing"] == ("fails specification", False)


@pytest.mark.parametrize("name", list(broken_versions.REFUSALS))
def test_sim_refuses_a_broken_version_by_name_path_and_in_sweeps(
    mine: dict[str, Path], name: str
) -> None:
    message = broken_versions.REFUSALS[name]
    for args in (
        ["--controller", name],
        ["--controller", str(mine[name])],
        ["--sweep", "2", "--workers", "1", "--controller", name],
    ):
        done = _grasper(mine, "sim", "--json", *args)
        assert done.returncode == 2, (args, done.stdout, done.stderr)
        assert re.search(message, done.stderr), (args, done.stderr)
        assert done.stdout == ""


@pytest.mark.parametrize("name", list(broken_versions.REFUSALS))
def test_experiment_run_refuses_a_broken_version_and_stores_nothing(
    mine: dict[str, Path], name: str, tmp_path: Path
) -> None:
    db = tmp_path / "log.sqlite"
    done = _grasper(
        mine,
        "experiment",
        "run",
        "--n",
        "2",
        "--workers",
        "1",
        "--controller",
        name,
        "--db",
        str(db),
    )
    assert done.returncode == 2, (done.stdout, done.stderr)
    assert re.search(broken_versions.REFUSALS[name], done.stderr), done.stderr
    listed = _grasper(mine, "experiment", "list", "--db", str(db), "--json")
    assert json.loads(listed.stdout)["total"] == 0, listed.stderr
    good = _grasper(
        mine,
        "experiment",
        "run",
        "--n",
        "1",
        "--workers",
        "1",
        "--max-time",
        "3",
        "--controller",
        "lab-copy",
        "--db",
        str(db),
        "--json",
    )
    assert good.returncode in (0, 1), good.stderr
    listed = _grasper(mine, "experiment", "list", "--db", str(db), "--json")
    (row,) = json.loads(listed.stdout)["items"]
    assert row["config"]["controller"]["name"] == "lab-copy", row["config"]


@pytest.mark.slow
def test_the_api_refuses_broken_versions_and_records_a_good_one(
    mine: dict[str, Path], tmp_path: Path
) -> None:
    env = {"GRASPER_CONTROLLERS_DIR": str(mine["lab-copy"].parent)}
    server = ServerProcess(tmp_path / "log.sqlite", env=env).start()
    try:
        with server.client() as c:
            listed = c.get("/controller/versions").json()["versions"]
            passed = {v["name"]: v["specification_passed"] for v in listed}
            assert passed["lab-copy"] and not passed["tampered"] and not passed["failing"]
            for name, message in broken_versions.REFUSALS.items():
                for path, body in (
                    ("/trials", {"controller": name, "realtime": False}),
                    ("/experiments", {"episodes": 2, "controller": name}),
                ):
                    answer = c.post(path, json=body)
                    assert answer.status_code == 422, (path, name, answer.text)
                    (detail,) = answer.json()["detail"]
                    assert detail["field"] == "controller", detail
                    assert re.search(message, detail["reason"]), detail
            assert c.get("/trials").json()["total"] == 0
            assert c.get("/experiments").json()["total"] == 0
            created = c.post("/trials", json={"controller": "lab-copy", "realtime": False})
            assert created.status_code == 201, created.text
            trial = wait_status(c, created.json()["id"], {"succeeded", "failed"})
            assert trial["config"]["controller"]["version"] == "lab-copy"
            assert trial["config"]["controller"]["weights_sha256"] == sha256_of(mine["lab-copy"])
    finally:
        server.stop()
