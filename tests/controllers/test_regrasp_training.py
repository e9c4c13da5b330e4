"""The trainer trains regrasp's interneurons from random conductances to their specification,
through the target registered in ``controllers.layer_targets.ADDED_TARGETS``."""

from __future__ import annotations

import numpy as np

from controllers import layer_targets
from controllers.encoding import Thresholds
from controllers.grasp_modes import GraspMode
from controllers.grasper_design import analytic_layers
from controllers.network import Layer
from controllers.sampling import layer_arrays, layer_columns
from controllers.training import TrainingConfig, randomise, train_all

REGRASP_INTER = ("hold_watch", "close_watch", "touched", "touch_edge", "Jaw_rush", "Jaw_track")


def _errors(layer: Layer, rng: np.random.Generator) -> dict[str, float]:
    """Largest |activity - target| of each regrasp interneuron on fresh situations."""
    cols = layer_columns(3000, rng, Thresholds())
    x, y = layer_arrays(layer.inputs, layer.neurons, layer.name, cols)
    act = layer.activity(layer.potentials(x, None, 0.1))
    return {n: float(np.abs(act[:, k] - y[:, k]).max()) for k, n in enumerate(layer.neurons)}


def test_regrasp_is_registered_and_its_interneurons_train_from_random() -> None:
    assert layer_targets.regrasp_training_columns in layer_targets.ADDED_TARGETS
    network = GraspMode("regrasp").apply(analytic_layers(), Thresholds())
    inter = next(layer for layer in network if layer.name == "inter")
    assert set(REGRASP_INTER) <= set(inter.neurons)
    cfg = TrainingConfig(examples=3000, epochs=15, batch=100, seed=4, layers=("inter",))
    layers, (report,) = train_all(cfg, network=network)
    trained = next(layer for layer in layers if layer.name == "inter")
    rng = np.random.default_rng(11)
    untrained = _errors(randomise(inter, np.random.default_rng(4)), rng)
    assert max(untrained[n] for n in REGRASP_INTER) > 0.5
    errors = _errors(trained, np.random.default_rng(12))
    assert all(errors[n] < 0.05 for n in REGRASP_INTER), errors
    assert report.metrics["accuracy"] > 0.99


def test_the_registered_columns_leave_the_base_targets_alone() -> None:
    """The base network's columns are the same with or without regrasp's entry."""
    cols = layer_columns(500, np.random.default_rng(5), Thresholds())
    added = layer_targets.regrasp_training_columns(cols, Thresholds())
    base_names = {n for layer in analytic_layers() for n in (*layer.neurons, *layer.inputs)}
    assert not set(added) & base_names
    again = layer_targets.regrasp_training_columns(cols, Thresholds())
    assert all(np.array_equal(added[n], again[n]) for n in added)
