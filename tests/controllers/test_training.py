"""Training trains: short runs from random conductances reach what an untrained layer
cannot, and the records' figures are recomputed from the weights they describe."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from controllers import GrasperController
from controllers.encoding import Thresholds
from controllers.evaluation import evaluate
from controllers.grasper_design import analytic_layers
from controllers.sampling import layer_arrays, layer_columns
from controllers.scripted import phase_order, run_pick_and_place
from controllers.training import TrainingConfig, layer_metrics, randomise, train_all
from controllers.versions import list_versions
from controllers.weight_records import train_and_save
from controllers.weights_io import load_layers, sha256_of

PAPER_TASK = ((0.1, -0.2, -0.05), (0.0, 0.0, -0.315), (0.15, 0.15, -0.335))


@pytest.mark.parametrize(
    ("layer", "untrained_above", "trained_below"),
    [("detector", 0.1, 0.001), ("gate", 300.0, 40.0), ("motor", 200.0, 5.0)],
)
def test_a_short_run_from_random_conductances_learns_a_layer(
    layer: str, untrained_above: float, trained_below: float
) -> None:
    """A no-op optimiser, a zero step size or a frozen layer fails this test. Validation
    errors are the fraction wrong (detector) or the RMS error in mm (gate, motor: over the
    50-step window from random initial states)."""
    cfg = TrainingConfig(examples=2000, epochs=12, batch=100, seed=3, layers=(layer,))
    _, (report,) = train_all(cfg)
    assert report.errors[0] > untrained_above, report.errors
    assert report.errors[-1] < trained_below, report.errors
    if layer == "detector":
        assert report.metrics["accuracy"] >= 0.999, report.metrics
    if layer == "motor":
        assert report.metrics["max_error_mm"] < 10.0, report.metrics


def test_training_moves_every_kind_of_parameter() -> None:
    """tau, the conductances, E_lo and E_hi are trained too, and stay physical."""
    cfg = TrainingConfig(examples=400, epochs=2, batch=100, window=10, layers=("motor",))
    layers, _ = train_all(cfg)
    motor = next(lay for lay in layers if lay.name == "motor")
    start = randomise(analytic_layers()[-1], np.random.default_rng(0), cfg.analog_conductance)
    for name in ("tau", "V", "E_lo", "E_hi", "b", "W"):
        assert not np.allclose(getattr(motor, name), getattr(start, name)), name
    assert np.all(motor.tau > 0) and np.all(motor.V >= 0) and np.all(motor.E_hi > motor.E_lo)
    assert np.all(motor.tau <= cfg.tau_max)


@pytest.mark.slow
def test_trained_layers_drive_a_pick_and_place_with_its_thresholds(tmp_path: Path) -> None:
    cfg = TrainingConfig(
        seed=5, layers=("receptor", "detector"), thresholds=Thresholds(grip_n=12.0)
    )
    out = tmp_path / "w.npz"
    record = train_and_save(cfg, out, eval_examples=4000)
    assert record["specification"]["passed"], record["specification"]
    meta = json.loads(out.with_suffix(".json").read_text())
    assert meta["sha256"] == sha256_of(out) == record["sha256"]
    assert meta["training"]["thresholds"]["grip_n"] == 12.0
    assert len(meta["layers"]["receptor"]["train_loss"]) == 50
    assert len(meta["layers"]["detector"]["val_error"]) == 51
    ctl = GrasperController.load(out)
    trace = run_pick_and_place(ctl, *PAPER_TASK)
    assert phase_order(trace.phases) == list(range(1, 10))
    # The grip threshold travelled into the weights: contact at 12-15 N now counts.
    assert 12.0 < trace.forces[trace.phases.index(4)] < 15.0


@pytest.mark.parametrize("version", [v for v in list_versions() if v.shipped], ids=lambda v: v.name)
def test_shipped_records_figures_are_recomputed_from_their_weights(version: object) -> None:
    path = version.path  # type: ignore[attr-defined]
    record = version.record  # type: ignore[attr-defined]
    layers, digest = load_layers(path)
    assert digest == record["sha256"]
    th = Thresholds(**(record["training"] or {}).get("thresholds", record.get("thresholds", {})))
    figures = evaluate(layers, th, **record["evaluation"])
    assert figures == pytest.approx(record["end_to_end"], rel=1e-9, abs=1e-9)
    assert record["specification"]["passed"] and not record["specification"]["failures"]


def test_layer_metrics_see_a_broken_layer() -> None:
    """The held-out figures come from the weights: a layer with its bias shifted fails."""
    layer = analytic_layers()[1]
    rng = np.random.default_rng(2)
    x, y = layer_arrays(
        layer.inputs, layer.neurons, layer.name, layer_columns(2000, rng, Thresholds())
    )
    cfg = TrainingConfig()
    assert layer_metrics(layer, x, y, cfg)["accuracy"] == 1.0
    broken = layer.copy()
    broken.b = broken.b + 50.0
    assert layer_metrics(broken, x, y, cfg)["accuracy"] < 0.9


@pytest.mark.parametrize("version", [v for v in list_versions() if v.shipped], ids=lambda v: v.name)
def test_every_shipped_version_drives_a_pick_and_place(version: object) -> None:
    ctl = GrasperController.load(version.name)  # type: ignore[attr-defined]
    trace = run_pick_and_place(ctl, *PAPER_TASK)
    assert phase_order(trace.phases) == list(range(1, 10))


def test_the_shipped_trained_set_was_learned_from_random_conductances() -> None:
    version = next(v for v in list_versions() if v.name == "grasper-trained")
    training = version.record["training"]
    assert training["init"] == "random"
    budget = {k: training[k] for k in ("examples", "window", "batch", "epochs")}
    assert budget == {"examples": 10000, "window": 50, "batch": 200, "epochs": 50}
    layers, _ = load_layers(version.path)
    for trained, design in zip(layers, analytic_layers(), strict=True):
        assert trained.neurons == design.neurons
        assert not np.allclose(trained.W, design.W), trained.name
        info = version.record["layers"][trained.name]
        assert len(info["train_loss"]) == 50 and info["val_error"][-1] < info["val_error"][0]
