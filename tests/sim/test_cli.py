"""``grasper sim`` as a script sees it: JSON on stdout, files, exit codes."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

from controllers import PHASE_NAMES
from sim.phases import ROMAN

ROOT = Path(__file__).resolve().parents[2]


def _grasper(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [str(Path(sys.executable).parent / "grasper"), *args],
        capture_output=True, text=True, cwd=ROOT, timeout=120,
    )  # fmt: skip


def test_json_summary_log_and_plot(tmp_path: Path) -> None:
    log, plot = tmp_path / "run.csv", tmp_path / "run.png"
    done = _grasper("sim", "--json", "--seed", "1", "--log", str(log), "--plot", str(plot))
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout)
    assert summary["success"] is True
    for key in ("sim_time_s", "wall_time_s", "phases", "final_object_position",
                "max_jaw_force_n"):  # fmt: skip
        assert key in summary
    assert [(p["phase"], p["roman"], p["name"]) for p in summary["phases"]] == [
        (k, roman, name)
        for k, (roman, name) in enumerate(zip(ROMAN, PHASE_NAMES, strict=True), start=1)
    ]
    with log.open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == summary["steps"]
    assert {"t_s", "f1_n", "p_muscle_psig", "sent_jaw_mm", "a.close_grasper"} <= set(rows[0])
    assert (rows[0]["phase"], rows[0]["phase_roman"], rows[0]["phase_name"]) == (
        "1", "I", "move_to_object"
    )  # fmt: skip
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--object", "teapot"], "unknown object preset"),
        (["--mass", "-1"], "mass must be positive"),
        (["--friction", "3"], "friction"),
        (["--size", "0.1", "0.1", "0.03"], "too wide"),
        (["--object-pos", "0.3", "0", "-0.315"], "off the bed"),
        (["--target-pos", "0.15", "0.15", "-0.30"], "below the platform"),
        (["--start-pos", "-0.1", "-0.1", "-0.30"], "start_position z = -0.300 m is below"),
    ],
)
def test_bad_input_exits_2_with_the_reason(args: list[str], message: str) -> None:
    done = _grasper("sim", "--json", *args)
    assert done.returncode == 2
    assert message in done.stderr
    assert done.stdout == ""


@pytest.mark.slow
def test_sweep_reports_rate_and_failures_as_json() -> None:
    done = _grasper("sim", "--sweep", "4", "--seed", "5", "--json")
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout)
    assert summary["episodes"] == 4 and summary["workers"] == 2
    assert 0.0 <= summary["success_rate"] <= 1.0
    assert isinstance(summary["failures"], dict)


@pytest.mark.slow
def test_a_sweep_runs_the_controller_version_it_is_given_and_records_it() -> None:
    from controllers.versions import resolve
    from controllers.weights_io import sha256_of

    done = _grasper("sim", "--sweep", "2", "--seed", "5", "--workers", "1", "--json",
                    "--controller", "grasper-trained")  # fmt: skip
    assert done.returncode == 0, done.stderr
    controller = json.loads(done.stdout)["controller"]
    shipped = sha256_of(resolve("grasper-trained"))
    assert controller == {"name": "grasper-trained", "sha256": shipped}
    unknown = _grasper("sim", "--sweep", "2", "--controller", "no-such-version")
    assert unknown.returncode == 2 and "no-such-version" in unknown.stderr
