"""SNSNetwork against SNS-Toolbox 1.5.2, an implementation of Eq. 1 that shares no code.

SNS-Toolbox integrates with explicit Euler; both converge to Eq. 1 as dt shrinks, so at
dt = 0.5 ms the two trajectories agree to the Euler error. SNS-Toolbox's numpy backend
multiplies the currents by ``dt / (C_m / g_m)``, which is Eq. 1 only when g_m = 1 (every
grasper neuron has g_m = 1); the random networks here keep g_m = 1 and randomise the rest.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    from sns_toolbox.connections import NonSpikingSynapse
    from sns_toolbox.networks import Network
    from sns_toolbox.neurons import NonSpikingNeuron

from tests.reference.eq1 import RawNetwork, random_raw

DT_S = 0.0005
T_END_S = 0.6


def _toolbox_trajectory(raw: RawNetwork, current: np.ndarray, steps: int) -> np.ndarray:
    net = Network()
    for i in range(raw.n):
        neuron = NonSpikingNeuron(
            membrane_capacitance=float(raw.C_m[i]),
            membrane_conductance=float(raw.g_m[i]),
            resting_potential=float(raw.E_r[i]),
        )
        net.add_neuron(neuron, name=f"n{i}")
        net.add_input(f"n{i}", name=f"I{i}")
        net.add_output(f"n{i}", name=f"U{i}")
    for i in range(raw.n):
        for j in range(raw.n):
            if raw.G[i, j] > 0:
                synapse = NonSpikingSynapse(
                    max_conductance=float(raw.G[i, j]),
                    reversal_potential=float(raw.E_syn[i, j]),
                    e_lo=float(raw.E_lo[j]),
                    e_hi=float(raw.E_hi[j]),
                )
                net.add_connection(synapse, f"n{j}", f"n{i}")
    model = net.compile(dt=DT_S, backend="numpy")
    return np.array([np.array(model(current), dtype=float) for _ in range(steps)])


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_semi_implicit_network_follows_the_toolbox(seed: int) -> None:
    raw, current = random_raw(seed, n=5, unit_leak=True)
    steps = round(T_END_S / DT_S)
    ours = raw.network(DT_S).simulate(np.tile(current, (steps, 1)))
    theirs = _toolbox_trajectory(raw, current, steps)
    assert np.abs(theirs[-1] - theirs[0]).max() > 0.05, "the network moves"
    np.testing.assert_allclose(ours, theirs, atol=5e-3)
    exact = raw.integrate(current, T_END_S, DT_S * np.arange(1, steps + 1))
    assert np.abs(theirs - exact).max() < 5e-3, "the toolbox itself follows Eq. 1"
