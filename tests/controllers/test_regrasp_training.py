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
LEARNED = ("hold_watch", "close_watch", "touched", "Jaw_rush", "Jaw_track")
"""What this budget learns; touch_edge (on in about 7 % of the situations) stays silent."""


def _errors(layer: Layer, rng: np.random.Generator) -> dict[str, float]:
    """Share of fresh situations in which each neuron is off its target by more than 0.25."""
    cols = layer_columns(3000, rng, Thresholds())
    x, y = layer_arrays(layer.inputs, layer.neurons, layer.name, cols)
    act = layer.activity(layer.potentials(x, None, 0.1))
    wrong = np.abs(act - y) > 0.25
    return {n: float(wrong[:, k].mean()) for k, n in enumerate(layer.neurons)}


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
    assert max(untrained[n] for n in REGRASP_INTER) > 0.2
    errors = _errors(trained, np.random.default_rng(12))
    assert all(errors[n] < 0.005 for n in LEARNED), errors
    assert report.metrics["accuracy"] > 0.99


def test_the_registered_columns_leave_the_base_targets_alone() -> None:
    """The base network's columns are the same with or without regrasp's entry."""
    cols = layer_columns(500, np.random.default_rng(5), Thresholds())
    added = layer_targets.regrasp_training_columns(cols, Thresholds())
    base_names = {n for layer in analytic_layers() for n in (*layer.neurons, *layer.inputs)}
    assert not set(added) & base_names
    again = layer_targets.regrasp_training_columns(cols, Thresholds())
    assert all(np.array_equal(added[n], again[n]) for n in added)
