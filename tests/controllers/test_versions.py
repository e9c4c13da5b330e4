"""Controller versions and safe training output: names resolve, bad sets are refused,
``grasper train`` never writes over the shipped default and refuses a failing set."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from controllers import GrasperController, WeightsError
from controllers.versions import DEFAULT_VERSION, list_versions, resolve
from controllers.weights_io import DEFAULT_WEIGHTS, sha256_of

GRASPER = str(Path(sys.executable).with_name("grasper"))


def _grasper(tmp_path: Path, *args: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "GRASPER_CONTROLLERS_DIR": str(tmp_path / "mine")}
    return subprocess.run(
        [GRASPER, *args], capture_output=True, text=True, timeout=300, env=env, cwd=tmp_path
    )


def _copy_default(tmp_path: Path, name: str = "grasper.npz") -> Path:
    path = tmp_path / name
    shutil.copy(DEFAULT_WEIGHTS, path)
    shutil.copy(DEFAULT_WEIGHTS.with_suffix(".json"), path.with_suffix(".json"))
    return path


def test_versions_resolve_by_name_and_by_path(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    monkeypatch.setenv("GRASPER_CONTROLLERS_DIR", str(tmp_path))
    assert resolve(None) == resolve(DEFAULT_VERSION) == DEFAULT_WEIGHTS
    mine = _copy_default(tmp_path, "lab-set.npz")
    assert resolve("lab-set") == mine
    ctl = GrasperController.load("lab-set")
    assert ctl.weights_sha256 == sha256_of(mine)
    names = [(v.name, v.shipped) for v in list_versions()]
    assert names[0] == (DEFAULT_VERSION, True) and ("lab-set", False) in names
    with pytest.raises(WeightsError, match=r"no controller version named .nope..*lab-set"):
        GrasperController.load("nope")


@pytest.mark.parametrize(
    ("damage", "message"),
    [
        ("missing", "does not exist"),
        ("garbage", "corrupt"),
        ("garbage-no-record", "not a readable"),
        ("foreign", "lacks layer"),
        ("no-record", "has no record"),
        ("checksum", "corrupt: sha256"),
        ("failing", "fails its specification check: phase_accuracy is 0.5"),
    ],
)
def test_bad_weight_files_are_refused_clearly(tmp_path: Path, damage: str, message: str) -> None:
    path = _copy_default(tmp_path)
    record_file = path.with_suffix(".json")
    record = json.loads(record_file.read_text())
    if damage == "missing":
        path.unlink()
    elif damage.startswith("garbage"):
        path.write_bytes(b"PK\x03\x04 not really a zip")
        if damage == "garbage-no-record":
            record_file.unlink()
    elif damage == "foreign":
        np.savez(path, other=np.zeros(3))
        record_file.unlink()
    elif damage == "no-record":
        record_file.unlink()
    elif damage == "checksum":
        record["sha256"] = "0" * 64
        record_file.write_text(json.dumps(record))
    elif damage == "failing":
        record["end_to_end"]["phase_accuracy"] = 0.5
        record_file.write_text(json.dumps(record))
    with pytest.raises(WeightsError, match=message):
        GrasperController.load(path)
    if damage == "failing":
        assert GrasperController.load(path, strict=False).weights_sha256 == sha256_of(path)


def test_controllers_list_json_names_every_version(tmp_path: Path) -> None:
    (tmp_path / "mine").mkdir()
    _copy_default(tmp_path / "mine", "lab-set.npz")
    out = _grasper(tmp_path, "controllers", "list", "--json")
    assert out.returncode == 0, out.stderr
    listed = {v["name"]: v for v in json.loads(out.stdout)}
    default = listed[DEFAULT_VERSION]
    assert default["shipped"] and default["default"] and default["specification_passed"]
    assert default["sha256"] == sha256_of(DEFAULT_WEIGHTS)
    assert default["origin"].startswith("hand-derived")
    assert not listed["lab-set"]["shipped"]
    table = _grasper(tmp_path, "controllers", "list")
    assert "lab-set" in table.stdout and DEFAULT_VERSION in table.stdout


@pytest.mark.slow
def test_train_refuses_the_shipped_file_and_a_failing_set(tmp_path: Path) -> None:
    shipped = sha256_of(DEFAULT_WEIGHTS)
    short = ["--epochs", "1", "--examples", "200", "--window", "5", "--eval-examples", "500"]
    over = _grasper(tmp_path, "train", *short, "--output", str(DEFAULT_WEIGHTS), "--force")
    assert over.returncode == 2 and "shipped default" in over.stderr
    # One epoch from random conductances misses the specification: refused, nothing written.
    failed = _grasper(tmp_path, "train", *short)
    assert failed.returncode == 1, failed.stdout + failed.stderr
    assert "fails its specification check" in failed.stdout
    assert not (tmp_path / "mine").exists() or not list((tmp_path / "mine").glob("*.npz"))
    kept = _grasper(tmp_path, "train", *short, "--force", "--plot", "curves.png")
    assert kept.returncode == 0, kept.stdout + kept.stderr
    assert "Warning" in kept.stdout and (tmp_path / "curves.png").stat().st_size > 10000
    (written,) = (tmp_path / "mine").glob("grasper-random-s0-*.npz")
    with pytest.raises(WeightsError, match="fails its specification check"):
        GrasperController.load(written)
    assert sha256_of(DEFAULT_WEIGHTS) == shipped


@pytest.mark.slow
def test_train_writes_a_passing_set_to_a_new_named_version(tmp_path: Path) -> None:
    args = ["--layers", "receptor,detector", "--seed", "5", "--eval-examples", "4000"]
    done = _grasper(tmp_path, "train", *args)
    assert done.returncode == 0, done.stdout + done.stderr
    (written,) = (tmp_path / "mine").glob("grasper-random-s5-*.npz")
    record = json.loads(written.with_suffix(".json").read_text())
    assert record["specification"]["passed"] and record["sha256"] == sha256_of(written)
    assert GrasperController.load(written).metadata["origin"] == "trained (init random, seed 5)"


def test_sim_refuses_an_unknown_controller_version(tmp_path: Path) -> None:
    out = _grasper(tmp_path, "sim", "--controller", "nope")
    assert out.returncode == 2
    assert "no controller version named 'nope'" in out.stderr
