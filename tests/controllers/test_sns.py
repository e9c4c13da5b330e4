"""SNSNetwork against Eq. 1 integrated by scipy, its exact steady state, torch and bad input."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from scipy.integrate import solve_ivp

from controllers.errors import ParameterError
from controllers.sns import SNSNetwork
from controllers.sns_torch import SNSLayer


def random_network(seed: int, dt: float, n: int = 6) -> tuple[SNSNetwork, np.ndarray]:
    rng = np.random.default_rng(seed)
    c_m = rng.uniform(0.05, 0.5, n)
    g_m = rng.uniform(0.5, 2.0, n)
    e_r = rng.uniform(-0.2, 0.2, n)
    e_lo = rng.uniform(-0.5, 0.0, n)
    e_hi = e_lo + rng.uniform(0.5, 1.5, n)
    g = rng.uniform(0.0, 1.0, (n, n)) * (rng.random((n, n)) < 0.5)
    e_syn = rng.uniform(-2.0, 3.0, (n, n))
    current = rng.uniform(-0.5, 1.5, n) * g_m
    return SNSNetwork.from_conductances(c_m, g_m, e_r, e_lo, e_hi, g, e_syn, dt), current


def reference(net: SNSNetwork, current: np.ndarray, t_end: float, times: np.ndarray) -> np.ndarray:
    sol = solve_ivp(
        lambda _t, u: net.derivative(u, current),
        (0.0, t_end),
        net.E_r,
        t_eval=times,
        rtol=1e-10,
        atol=1e-12,
        method="LSODA",
    )
    assert sol.success
    return sol.y.T


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_semi_implicit_steps_converge_to_eq1(seed: int) -> None:
    errors = []
    for dt in (0.02, 0.01, 0.005):
        net, current = random_network(seed, dt)
        steps = round(1.0 / dt)
        u = net.simulate(np.tile(current, (steps, 1)))
        ref = reference(net, current, 1.0, dt * np.arange(1, steps + 1))
        errors.append(np.abs(u - ref).max())
    assert errors[0] > errors[1] > errors[2]
    assert errors[1] / errors[2] > 1.7  # first order in dt: halving dt halves the error
    assert errors[2] < 0.02


@pytest.mark.parametrize("seed", [3, 4])
def test_steady_state_is_exact_for_any_dt(seed: int) -> None:
    net, current = random_network(seed, dt=0.5)
    u = net.simulate(np.tile(current, (400, 1)))[-1]
    assert np.abs(net.derivative(u, current) * net.tau).max() < 1e-12
    ref = reference(net, current, 60.0, np.array([60.0]))[-1]
    np.testing.assert_allclose(u, ref, atol=1e-8)


def test_algebraic_neurons_settle_in_one_step() -> None:
    net = SNSNetwork.from_conductances(
        [0.0, 0.0],
        [1.0, 2.0],
        [0.0, 0.0],
        [0.0, 0.0],
        [1.0, 1.0],
        [[0.0, 0.0], [1.0, 0.0]],
        [[0.0, 0.0], [2.0, 0.0]],
        dt=0.1,
    )
    u = net.simulate(np.array([[0.5, 0.0], [0.5, 0.0], [0.5, 0.0]]))
    assert u[0, 0] == pytest.approx(0.5)
    # Neuron 1 reads neuron 0's previous activity: (0 + 1 * 2 * 0.5) / (2 + 1 * 0.5) / 1.
    assert u[1, 1] == pytest.approx(1.0 / 2.5)
    assert u[2, 1] == pytest.approx(u[1, 1])


def test_torch_module_matches_numpy_batched() -> None:
    net, current = random_network(5, dt=0.05)
    rng = np.random.default_rng(9)
    currents = current + rng.normal(0, 0.3, (40, 3, net.n))
    u_np = net.simulate(currents)
    module = SNSLayer.from_network(net)
    with torch.no_grad():
        u_t = module(torch.as_tensor(currents.transpose(1, 0, 2))).numpy().transpose(1, 0, 2)
    np.testing.assert_allclose(u_t, u_np, atol=1e-12)


def _params(n: int = 3) -> dict[str, object]:
    return {
        "C_m": np.ones(n),
        "g_m": np.ones(n),
        "E_r": np.zeros(n),
        "E_lo": np.zeros(n),
        "E_hi": np.ones(n),
        "G": np.zeros((n, n)),
        "E_syn": np.zeros((n, n)),
        "dt": 0.1,
    }


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"E_hi": np.array([1.0, 0.0, 1.0])}, "E_hi must exceed E_lo"),
        ({"C_m": np.array([1.0, -0.1, 1.0])}, "capacitance"),
        ({"g_m": np.array([1.0, 0.0, 1.0])}, "leak conductance"),
        ({"G": -np.eye(3)}, "conductances G must be >= 0"),
        ({"G": np.zeros((3, 2))}, "square"),
        ({"E_r": np.zeros(4)}, "E_r must have shape (3,)"),
        ({"E_syn": np.full((3, 3), np.nan)}, "NaN"),
        ({"dt": 0.0}, "time step"),
        ({"C_m": "fast"}, "numeric"),
    ],
)
def test_inconsistent_parameters_raise(change: dict[str, object], message: str) -> None:
    with pytest.raises(ParameterError, match=message.replace("(", r"\(").replace(")", r"\)")):
        SNSNetwork.from_conductances(**{**_params(), **change})  # type: ignore[arg-type]


def test_bad_currents_raise() -> None:
    net = SNSNetwork.from_conductances(**_params())  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="shape"):
        net.simulate(np.zeros((5, 4)))
    with pytest.raises(ParameterError, match="NaN"):
        net.simulate(np.full((5, 3), np.inf))
