"""``grasper experiment`` as a script sees it: JSON, exit codes, a crash, resume, exports."""

from __future__ import annotations

import csv
import json
import os
import signal
import socket
import sqlite3
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pyarrow.parquet as pq
import pytest

from controllers.grasp_modes import GRASP_MODES
from harness.server_process import free_port
from sim.sweep import episode_seeds

ROOT = Path(__file__).resolve().parents[2]
GRASPER = str(Path(sys.executable).parent / "grasper")
MODES = ", ".join(GRASP_MODES)


def _grasper(*args: str, timeout: float = 300) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [GRASPER, "experiment", *args], capture_output=True, text=True, cwd=ROOT, timeout=timeout
    )


def _json(*args: str) -> Any:
    done = _grasper(*args, "--json")
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


@pytest.mark.parametrize(
    ("args", "code", "message"),
    [
        (("--n", "-5"), 2, "episodes: must be within [1, 1000000], got -5"),
        (("--n", "5", "--friction", "0.5", "9"), 2, "ranges.friction: [0.5, 9.0] is outside"),
        (("--n", "5", "--workers", "0"), 2, "workers: must be an integer within [1, 256]"),
        (("--n", "5", "--grasp-mode", "squeeze"), 2, f"grasp_mode: must be one of {MODES}"),
        (
            ("--n", "5", "--grasp-mode", "force-inhibit", "--inhibit-gain", "9"),
            2,
            "grasp_mode: inhibit_gain must lie in",
        ),
        (("--n", "5", "--crush-force", "20", "5"), 2, "crush_force_n: must have low <= high"),
        (("--n", "5", "--controller", "nosuch"), 2, "controller: no controller version named"),
        (("--n", "5", "--force-sensing", "optical"), 2, "force_sensing: must be one of contact"),
        (
            ("--n", "5", "--engine", "ray", "--address", "127.0.0.1:{port}"),
            1,
            "cannot reach the Ray cluster at 127.0.0.1:",
        ),
    ],
)
def test_bad_input_is_refused_and_nothing_is_stored(
    tmp_path: Path, args: tuple[str, ...], code: int, message: str
) -> None:
    db = tmp_path / "log.sqlite"
    args = tuple(a.format(port=free_port()) for a in args)
    done = _grasper("run", *args, "--db", str(db), timeout=60)
    assert done.returncode == code, done.stderr
    assert message in done.stderr
    assert _json("list", "--db", str(db))["total"] == 0


def test_unknown_experiment_is_a_clear_error(tmp_path: Path) -> None:
    done = _grasper("show", "7", "--db", str(tmp_path / "log.sqlite"))
    assert done.returncode == 2 and "no experiment with id 7" in done.stderr


@pytest.mark.slow
def test_run_json_then_list_show_and_export(tmp_path: Path) -> None:
    db = str(tmp_path / "log.sqlite")
    settings = ("--grasp-mode", "force-inhibit", "--inhibit-gain", "1.5", "--force-sensing",
                "proxy", "--crush-force", "5", "20", "--yield-force", "8")  # fmt: skip
    out = _json("run", "--n", "3", "--seed", "9", "--max-time", "6", "--workers", "2", *settings,
                "--db", db)  # fmt: skip
    summary, episodes = out["summary"], out["episodes"]
    assert summary["status"] == "finished" and summary["episodes_done"] == 3
    config = summary["config"]
    assert config["grasp_mode"] == {"name": "force-inhibit", "inhibit_gain": 1.5}
    assert (config["force_sensing"], config["crush_force_n"], config["yield_force_n"]) == (
        "proxy", [5.0, 20.0], 8.0,
    )  # fmt: skip
    assert config["controller"]["name"] == "grasper" and len(config["controller"]["sha256"]) == 64
    assert _json("list", "--grasp-mode", "original", "--db", db)["total"] == 0
    shown = _grasper("show", str(summary["id"]), "--db", db).stdout
    assert "mode force-inhibit inhibit_gain 1.5, proxy sensing, controller grasper (" in shown
    assert "crush force 5-20 N, yield force 8 N" in shown
    assert [e["seed"] for e in episodes] == episode_seeds(9, 3)
    assert all(e["success"] is False and e["failure_cause"] for e in episodes)
    assert sum(summary["failures"].values()) == 3
    assert _json("list", "--db", db)["items"][0]["id"] == summary["id"]
    assert _json("show", str(summary["id"]), "--db", db)["episodes"] == episodes
    csv_path, parquet_path = tmp_path / "e.csv", tmp_path / "e.parquet"
    for fmt, path in (("csv", csv_path), ("parquet", parquet_path)):
        done = _grasper("export", str(summary["id"]), "--format", fmt, "-o", str(path), "--db", db)
        assert done.returncode == 0, done.stderr
    with csv_path.open() as f:
        rows = list(csv.DictReader(f))
    assert [int(r["seed"]) for r in rows] == episode_seeds(9, 3)
    assert all(5 <= float(r["crush_force_n"]) <= 20 and r["crushed"] == "0" for r in rows)
    assert pq.read_table(parquet_path).column("seed").to_pylist() == episode_seeds(9, 3)
    done = _grasper("export", str(summary["id"]), "--format", "xlsx", "--db", db)
    assert done.returncode == 2 and "--format must be csv or parquet" in done.stderr


def _stored(db: Path) -> int:
    try:
        with sqlite3.connect(db) as conn:
            return int(conn.execute("SELECT COUNT(*) FROM experiment_episodes").fetchone()[0])
    except sqlite3.OperationalError:
        return 0


@pytest.mark.slow
def test_a_killed_run_keeps_its_episodes_and_resumes(tmp_path: Path) -> None:
    db = tmp_path / "log.sqlite"
    args = ("run", "--n", "4", "--seed", "3", "--max-time", "20", "--workers", "1")
    proc = subprocess.Popen(
        [GRASPER, "experiment", *args, "--db", str(db)], cwd=ROOT, start_new_session=True,
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    deadline = time.monotonic() + 240
    while _stored(db) < 1 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.1)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    kept = _json("show", "1", "--db", str(db))
    assert kept["summary"]["status"] == "interrupted"
    done = kept["summary"]["episodes_done"]
    assert 1 <= done < 4
    assert f"the {done} episodes it finished are kept" in kept["summary"]["reason"]
    resumed = _json("resume", "1", "--db", str(db))
    assert resumed["summary"]["status"] == "finished"
    assert [e["seed"] for e in resumed["episodes"]] == episode_seeds(3, 4)
    assert resumed["episodes"][:done] == kept["episodes"]
    again = _grasper("resume", "1", "--db", str(db))
    assert again.returncode == 2 and "nothing to resume" in again.stderr


@pytest.mark.slow
def test_an_address_that_is_not_ray_fails_the_experiment_clearly(tmp_path: Path) -> None:
    db = str(tmp_path / "log.sqlite")
    with socket.create_server(("127.0.0.1", 0)) as listener:  # accepts, never speaks Ray
        address = f"127.0.0.1:{listener.getsockname()[1]}"
        done = _grasper("run", "--n", "2", "--engine", "ray", "--address", address, "--db", db)
    assert done.returncode == 1
    assert f"{address} answers but no Ray cluster joined within 30 s" in done.stderr
    shown = _json("show", "1", "--db", db)["summary"]
    assert shown["status"] == "failed" and shown["episodes_done"] == 0
    assert "the 0 of 2 episodes that finished are kept" in shown["reason"]
