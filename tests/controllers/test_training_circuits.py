"""The trainer trains a circuit added to the network from its specification alone: the
force-inhibit mode's graded force neuron, with its target registered as a mode would."""

from __future__ import annotations

import numpy as np
import pytest

from controllers import layer_targets
from controllers.encoding import Thresholds
from controllers.errors import ParameterError
from controllers.grasp_modes import SQUEEZE_SPAN_N, GraspMode
from controllers.grasper_design import analytic_layers
from controllers.layer_targets import Columns
from controllers.network import Layer
from controllers.sampling import layer_arrays, layer_columns
from controllers.training import TrainingConfig, randomise, train_all


def squeeze_targets(cols: Columns, th: Thresholds) -> Columns:
    """F_squeeze = clip((mean jaw force - F_grip) / 10 N, 0, 1)."""
    mean = (cols["F1"] + cols["F2"] + cols["F3"]) / 3.0
    return {"F_squeeze": np.clip((mean - th.grip_n) / SQUEEZE_SPAN_N, 0.0, 1.0)}


def _squeeze_error(layer: Layer, rng: np.random.Generator) -> float:
    cols = layer_columns(3000, rng, Thresholds())
    x, y = layer_arrays(layer.inputs, layer.neurons, layer.name, cols)
    act = layer.activity(layer.potentials(x, None, 0.1))
    k = layer.neurons.index("F_squeeze")
    return float(np.abs(act[:, k] - y[:, k]).max())


def test_an_added_neuron_is_trained_from_its_registered_target(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    network = GraspMode("force-inhibit").apply(analytic_layers(), Thresholds())
    cfg = TrainingConfig(examples=2000, epochs=12, batch=100, seed=2, layers=("receptor",))
    with pytest.raises(ParameterError, match="layer receptor: no specification for F_squeeze"):
        train_all(cfg, network=network)
    monkeypatch.setattr(layer_targets, "ADDED_TARGETS", [squeeze_targets])
    layers, (report,) = train_all(cfg, network=network)
    receptor = layers[0]
    assert "F_squeeze" in receptor.neurons
    untrained = randomise(network[0], np.random.default_rng(2))
    rng = np.random.default_rng(7)
    assert _squeeze_error(untrained, rng) > 0.3
    assert _squeeze_error(receptor, rng) < 0.02
    # The grasper's own receptors are learned alongside.
    assert report.metrics["accuracy"] > 0.99
