"""SNSNetwork against Eq. 1 of the raw parameters (one step, scipy), torch, and bad input."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from controllers.errors import ParameterError
from controllers.sns import SNSNetwork
from controllers.sns_torch import SNSLayer
from tests.reference.eq1 import random_raw


def random_network(seed: int, dt: float, n: int = 6) -> tuple[SNSNetwork, np.ndarray]:
    raw, current = random_raw(seed, n)
    return raw.network(dt), current


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_one_step_is_eqs_3_to_6_of_the_raw_parameters(seed: int) -> None:
    raw, current = random_raw(seed)
    rng = np.random.default_rng(seed + 100)
    for dt in (0.1, 0.01):
        net, stepper = raw.network(dt), raw.network(dt).stepper()
        u = rng.uniform(-0.6, 1.6, (5, raw.n))
        for row in u:
            expected = raw.semi_implicit_step(row, current, dt)
            np.testing.assert_allclose(net.step(row, current), expected, rtol=1e-12, atol=1e-12)
            stepper.u[:] = row
            np.testing.assert_allclose(stepper.step(current), expected, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(net.step(u, current), [raw.semi_implicit_step(r, current, dt)
                                                          for r in u], rtol=1e-12)  # fmt: skip


@pytest.mark.parametrize("seed", [0, 5])
def test_derivative_is_the_eq1_right_hand_side(seed: int) -> None:
    raw, current = random_raw(seed)
    net = raw.network(0.1)
    for u in np.random.default_rng(seed).uniform(-0.6, 1.6, (6, raw.n)):
        np.testing.assert_allclose(net.derivative(u, current), raw.rhs(u, current), rtol=1e-10)


def test_stepper_resets_to_rest_and_runs_in_float32() -> None:
    raw, current = random_raw(7)
    net = raw.network(0.05)
    stepper = net.stepper(np.float32)
    for _ in range(30):
        stepper.step(current)
    np.testing.assert_allclose(stepper.u, net.simulate(np.tile(current, (30, 1)))[-1], atol=1e-5)
    stepper.reset()
    np.testing.assert_array_equal(stepper.u, raw.E_r.astype(np.float32))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_semi_implicit_steps_converge_to_eq1(seed: int) -> None:
    errors = []
    for dt in (0.02, 0.01, 0.005):
        raw, current = random_raw(seed)
        steps = round(1.0 / dt)
        u = raw.network(dt).simulate(np.tile(current, (steps, 1)))
        ref = raw.integrate(current, 1.0, dt * np.arange(1, steps + 1))
        errors.append(np.abs(u - ref).max())
    assert errors[0] > errors[1] > errors[2]
    assert errors[1] / errors[2] > 1.7  # first order in dt: halving dt halves the error
    assert errors[2] < 0.02


@pytest.mark.parametrize("seed", [3, 4])
def test_steady_state_is_exact_for_any_dt(seed: int) -> None:
    raw, current = random_raw(seed)
    u = raw.network(dt=0.5).simulate(np.tile(current, (400, 1)))[-1]
    assert np.abs(raw.rhs(u, current) * raw.C_m).max() < 1e-12
    ref = raw.integrate(current, 60.0, np.array([60.0]))[-1]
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
