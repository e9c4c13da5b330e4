"""Training: the design meets the reference labels; a small retrain from scratch learns."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from controllers import GrasperController, WeightsError
from controllers.encoding import Thresholds
from controllers.grasper_design import analytic_layers
from controllers.scripted import phase_order, run_pick_and_place
from controllers.training import TrainingConfig, train_all, train_and_save
from controllers.weights_io import DEFAULT_WEIGHTS, sha256_of


def test_small_retrain_from_random_conductances_learns_the_logic_layers() -> None:
    cfg = TrainingConfig(
        examples=2000,
        epochs=15,
        batch=50,
        lr=0.05,
        init="random",
        seed=4,
        layers=("detector", "transition", "command", "inter"),
        held_out=1000,
    )
    _, reports = train_all(cfg)
    for report in reports:
        assert report.losses[0] > 100 * min(report.losses), report.name
        assert report.metrics["accuracy"] > 0.99, (report.name, report.metrics)


def test_retrained_weights_load_and_drive_a_pick_and_place(tmp_path: Path) -> None:
    cfg = TrainingConfig(
        examples=400,
        epochs=2,
        window=10,
        held_out=400,
        thresholds=Thresholds(grip_n=12.0),
    )
    out = tmp_path / "w.npz"
    record = train_and_save(cfg, out, eval_examples=2000)
    meta = json.loads(out.with_suffix(".json").read_text())
    assert meta["sha256"] == sha256_of(out) == record["sha256"]
    assert meta["training"]["thresholds"]["grip_n"] == 12.0
    assert meta["end_to_end"]["motor_max_error_mm"] < 2.0
    ctl = GrasperController.load(out)
    trace = run_pick_and_place(ctl, (0.1, -0.2, -0.05), (0.0, 0.0, -0.315), (0.15, 0.15, -0.335))
    assert phase_order(trace.phases) == list(range(1, 10))
    # The grip threshold travelled into the weights: contact at 12-15 N now counts.
    grip_step = trace.phases.index(4)
    assert 12.0 < trace.forces[grip_step] < 15.0


def test_shipped_weights_record_meets_the_accuracy_targets() -> None:
    meta = json.loads(DEFAULT_WEIGHTS.with_suffix(".json").read_text())
    assert meta["sha256"] == sha256_of(DEFAULT_WEIGHTS)
    e2e = meta["end_to_end"]
    assert e2e["motor_max_error_mm"] < 2.0 and e2e["motor_p99_error_mm"] < 2.0
    assert e2e["detector_switching_error_mm"] < 2.0
    assert e2e["phase_accuracy"] > 0.999
    for name, info in meta["layers"].items():
        if "accuracy" in info["held_out"]:
            assert info["held_out"]["accuracy"] > 0.999, name
    assert meta["training"]["examples"] == 10000 and meta["training"]["epochs"] == 50


def test_analytic_design_reproduces_every_layer_label() -> None:
    from controllers.evaluation import evaluate

    figures = evaluate(analytic_layers(), Thresholds(), n=5000, seed=11)
    assert figures["motor_max_error_mm"] < 1e-6
    assert figures["detector_switching_error_mm"] <= 0.25  # half the 0.5 mm receptor ramp


@pytest.mark.parametrize(
    ("damage", "message"),
    [
        ("missing", "does not exist"),
        ("garbage", "corrupt"),
        ("garbage-no-record", "not a readable"),
        ("foreign", "lacks layer"),
    ],
)
def test_bad_weight_files_raise_typed_errors(tmp_path: Path, damage: str, message: str) -> None:
    path = tmp_path / "grasper.npz"
    shutil.copy(DEFAULT_WEIGHTS, path)
    shutil.copy(DEFAULT_WEIGHTS.with_suffix(".json"), path.with_suffix(".json"))
    if damage == "missing":
        path.unlink()
    elif damage.startswith("garbage"):
        path.write_bytes(b"PK\x03\x04 not really a zip")
        if damage == "garbage-no-record":
            path.with_suffix(".json").unlink()
    elif damage == "foreign":
        np.savez(path, other=np.zeros(3))
        path.with_suffix(".json").unlink()
    with pytest.raises(WeightsError, match=message):
        GrasperController.load(path)
