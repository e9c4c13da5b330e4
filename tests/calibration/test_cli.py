"""``grasper calibrate`` on the database a server would use."""

from __future__ import annotations

import json
from pathlib import Path

from typer.testing import CliRunner

from cli.main import app
from tests.calibration.synthetic import jaw_csv, jaw_rows, muscle_rows

runner = CliRunner()


def test_fit_save_activate_list_show(tmp_path: Path) -> None:
    data = tmp_path / "jaw.csv"
    data.write_text(jaw_csv(jaw_rows()))
    db = str(tmp_path / "log.sqlite")
    out = runner.invoke(app, ["calibrate", "jaw", "--data", str(data), "--json"])
    assert out.exit_code == 0, out.output
    report = json.loads(out.output)
    assert report["profile"] is None
    assert {"rmse", "r_squared", "adj_r_squared", "dof", "correlation"} <= report.keys()
    coef = report["coefficients"][0]
    assert list(coef) == ["name", "estimate", "std_error", "t", "p_value", "ci_low", "ci_high"]
    saved = runner.invoke(app, ["calibrate", "jaw", "--data", str(data), "--activate", "--db", db])
    assert saved.exit_code == 0, saved.output
    assert "stored as profile jaw-1 (active)" in saved.output
    assert "c6" in saved.output and "AIC" in saved.output
    listed = runner.invoke(app, ["calibrate", "list", "--db", db, "--json"])
    flags = {p["id"]: p["active"] for p in json.loads(listed.output)}
    assert flags == {"paper-eq7": False, "jaw-1": True, "paper-eq9": True}
    assert runner.invoke(app, ["calibrate", "activate", "paper-eq7", "--db", db]).exit_code == 0
    shown = json.loads(
        runner.invoke(app, ["calibrate", "show", "jaw-1", "--db", db, "--json"]).output
    )
    assert not shown["active"] and len(shown["data"]) == len(jaw_rows())


def test_json_data_and_a_muscle_fit(tmp_path: Path) -> None:
    data = tmp_path / "sweep.json"
    data.write_text(json.dumps(muscle_rows(noise_mm=0.3)))
    out = runner.invoke(app, ["calibrate", "muscle", "--data", str(data)])
    assert out.exit_code == 0, out.output
    assert "valid range 0.." in out.output


def test_bad_data_and_unknown_profiles_exit_2_with_the_reason(tmp_path: Path) -> None:
    data = tmp_path / "bad.csv"
    data.write_text("pressure_psig,indentation_mm,force_n\n1,1,-2\n")
    db = str(tmp_path / "log.sqlite")
    out = runner.invoke(app, ["calibrate", "jaw", "--data", str(data), "--save", "--db", db])
    assert out.exit_code == 2
    assert "force_n is negative" in out.output
    out = runner.invoke(app, ["calibrate", "activate", "jaw-9", "--db", db])
    assert out.exit_code == 2 and "no calibration profile 'jaw-9'" in out.output
    listed = runner.invoke(app, ["calibrate", "list", "--db", db, "--json"])
    assert [p["id"] for p in json.loads(listed.output)] == ["paper-eq7", "paper-eq9"]
