"""``grasper sim`` and ``POST /trials`` run the same task the same way and log it alike.

Same default start (``sim.task.default_start``), the same start when one is given, the
same steps, and one CSV layout: the CLI's ``--log`` and the server's ``steps.csv`` share
their header exactly and every column but the server-only wall time and overrun and the
CLI-only contact and proxy forces.
"""

from __future__ import annotations

import csv
import io
import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from harness.server_process import ServerProcess, follow
from sim.episode_log import SENSING_COLUMNS
from sim.task import default_start

pytestmark = pytest.mark.slow
ROOT = Path(__file__).resolve().parents[2]
OBJECT = (0.05, -0.04, -0.315)
SERVER_ONLY = ("wall_s", "overrun")
CLI_ONLY = SENSING_COLUMNS
"""The contact and proxy forces beside the controller's input: the trial log stores neither."""


def _cli(log: Path, *args: str) -> dict[str, Any]:
    done = subprocess.run(
        [str(Path(sys.executable).parent / "grasper"), "sim", "--json", "--seed", "2",
         "--object-pos", *map(str, OBJECT), "--log", str(log), *args],
        capture_output=True, text=True, cwd=ROOT, timeout=180,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    summary: dict[str, Any] = json.loads(done.stdout)
    return summary


def _api(server: ServerProcess, options: dict[str, Any]) -> tuple[dict[str, Any], str]:
    with server.client() as c:
        body = {"realtime": False, "seed": 2, "object_position": list(OBJECT), "options": options}
        created = c.post("/trials", json=body)
        assert created.status_code == 201, created.text
        trial_id = created.json()["id"]
        _, _, end = follow(server, trial_id)
        return end["trial"], c.get(f"/trials/{trial_id}/steps.csv").text


def _rows(text: str) -> tuple[list[str], list[dict[str, str]]]:
    reader = csv.DictReader(io.StringIO(text))
    rows = list(reader)
    return list(reader.fieldnames or []), rows


@pytest.mark.parametrize("start", [None, (0.12, -0.1, -0.27)])
def test_cli_and_api_give_the_same_run_and_the_same_csv(
    sim_server: ServerProcess, tmp_path: Path, start: tuple[float, float, float] | None
) -> None:
    log = tmp_path / "cli.csv"
    extra = () if start is None else ("--start-pos", *map(str, start))
    summary = _cli(log, *extra)
    trial, server_csv = _api(sim_server, {} if start is None else {"start_position": start})
    expected_start = list(default_start(OBJECT) if start is None else start)
    assert trial["config"]["task"]["start_position"] == expected_start
    assert trial["status"] == "succeeded" and summary["success"], trial["reason"]

    cli_header, cli_rows = _rows(log.read_text())
    api_header, api_rows = _rows(server_csv)
    assert cli_header == api_header
    first = [float(cli_rows[0][k]) for k in ("x_g_m", "y_g_m", "z_g_m")]
    assert first == pytest.approx(expected_start, abs=1e-9)
    assert len(cli_rows) == len(api_rows) == summary["steps"]
    for cli_row, api_row in zip(cli_rows, api_rows, strict=True):
        assert all(cli_row[k] == "" for k in SERVER_ONLY)
        assert all(api_row[k] == "" for k in CLI_ONLY)
        assert all(cli_row[k] != "" for k in CLI_ONLY[:3])  # the sim knows its contact force
        for key in (*SERVER_ONLY, *CLI_ONLY):
            del cli_row[key], api_row[key]
        assert cli_row == api_row
    assert [(p["phase"], p["name"]) for p in summary["phases"]] == [
        (p["phase"], p["name"]) for p in trial["summary"]["phases"]
    ]
    assert float(cli_rows[-1]["t_s"]) == float(api_rows[-1]["t_s"])
