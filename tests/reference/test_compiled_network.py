"""The compiled grasper network against the plain layer-by-layer equations, for any parameters.

The shipped weights saturate most neurons (steep logic), which would hide a wrong
denominator or activation range in the compiler; here every layer's parameters are
randomised inside the shipped synapse masks (sensor readings included, as conductance
inputs), with activation ranges off zero, so the activities sit inside their linear
ranges. The motor layer's lag is checked on the
shipped network: one step moves each command by dt / (tau + dt) of its remaining way.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from controllers import GrasperController
from controllers.evaluation import run_layers
from controllers.network import Layer
from controllers.sampling import command_states
from controllers.weights_io import DEFAULT_WEIGHTS, load_layers


def _randomised(layer: Layer, rng: np.random.Generator) -> Layer:
    n, m = layer.W.shape
    e_lo = rng.uniform(-1.0, -0.2, n)
    synapse = (layer.W != 0) | (layer.V != 0)
    return replace(
        layer,
        b=rng.uniform(-0.5, 1.0, n),
        W=rng.uniform(-1.0, 1.5, (n, m)) * synapse,
        V=rng.uniform(0.2, 2.0, (n, m)) * synapse,
        E_lo=e_lo,
        E_hi=e_lo + rng.uniform(1.0, 3.0, n),
    )


@pytest.mark.parametrize("seed", [0, 1])
def test_compiled_step_is_the_layer_equations_for_random_parameters(seed: int) -> None:
    rng = np.random.default_rng(seed)
    shipped, _ = load_layers(DEFAULT_WEIGHTS)
    layers = [_randomised(layer, rng) for layer in shipped[:-1]] + [shipped[-1]]
    ctl = GrasperController(layers, "randomised", {})
    low, high = [-0.25, -0.25, -0.5] * 3 + [0.0] * 3, [0.25, 0.25, 0.0] * 3 + [30.0] * 3
    readings = rng.uniform(low, high, (9, 12))
    ref = run_layers(layers[:-1], readings, command_states(np.arange(9)))
    inside = 0
    for row, phase_readings in enumerate(readings):
        ctl.reset(row + 1)
        ctl.step(phase_readings)
        got = ctl.activities
        expected = {name: float(ref[name][row]) for name in ref if name in got}
        assert {name: got[name] for name in expected} == pytest.approx(expected, abs=1e-9)
        inside += sum(0.0 < value < 1.0 for value in expected.values())
    assert inside > 100, "most activities lie inside their linear range"


def test_one_motor_step_covers_dt_over_tau_plus_dt_of_the_way() -> None:
    ctl = GrasperController.load()
    before = np.array([0.0, 0.0, -0.2, 0.0, 0.0, -0.4, 0.15, 0.15, -0.4, 0.0, 0.0, 0.0])
    after = before.copy()
    after[3:5] = (0.02, -0.03)  # the object moves; phase I aims 3 cm above it
    ctl.reset(1)
    for _ in range(80):
        start = ctl.step(before)
    moved = ctl.step(after)
    assert ctl.phase == 1
    np.testing.assert_allclose(start[:3], (0.0, 0.0, -0.37), atol=1e-6)
    # tau 0.1 s at dt 0.1 s: half of the remaining way in one step.
    np.testing.assert_allclose(moved[:2], (0.01, -0.015), atol=1e-6)
    assert moved[2] == pytest.approx(-0.37, abs=1e-6)
