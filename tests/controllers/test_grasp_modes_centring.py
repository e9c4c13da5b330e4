"""The centring circuit (regrasp) checked neuron by neuron against its plain-number statement.

Statement (docs/controller.md, "Centring"): with P = sum_k F_k u_k (u_k at 0, 120, 240
degrees), ``push_a+`` = clip((P_a - 0.25 N) / 10 N) and ``push_a-`` = clip((-P_a - 0.25 N)
/ 10 N) while close_grasper was on at the previous step, else 0; each offset neuron adds
gain * 10 N * push * dt mm per step (units of 6 mm), holds without a push and is cleared
by obj_off; x_c and y_c settle at their paper value plus 6 mm * (a_ctr+ - a_ctr-).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers import ParameterError
from controllers.centring import OFFSETS, PUSHES
from controllers.encoding import POSITION_SPAN_M, encode
from controllers.grasp_modes import GraspMode
from tests.controllers.mode_circuits import encoded_forces, evaluate, mode_layers

GAIN = 0.4
LAYERS = mode_layers(GraspMode("regrasp", centring_gain_mm_n_s=GAIN))
ANGLES = np.radians([0.0, 120.0, 240.0])


def _push(forces: np.ndarray) -> dict[str, float]:
    px, py = float(forces @ np.cos(ANGLES)), float(forces @ np.sin(ANGLES))
    return {"x": px, "y": py}


def test_push_halves_grade_the_net_jaw_push_only_while_closing() -> None:
    rng = np.random.default_rng(7)
    for forces in rng.uniform(0.0, 40.0, (400, 3)) * rng.random((400, 1)):
        net = _push(forces)
        for close in (0.0, 1.0):
            inputs = encoded_forces(tuple(forces)) | {"close_grasper": close}
            rec = evaluate(LAYERS["receptor"], inputs)
            for axis, (plus, minus) in PUSHES.items():
                for name, part in ((plus, net[axis]), (minus, -net[axis])):
                    expected = close * float(np.clip((part - 0.25) / 10.0, 0.0, 1.0))
                    assert rec[name] == pytest.approx(expected, abs=1e-9), (forces, close, name)


def test_equal_jaw_forces_push_nowhere() -> None:
    for f in (0.0, 3.0, 15.0, 40.0):
        rec = evaluate(LAYERS["receptor"], encoded_forces((f, f, f)) | {"close_grasper": 1.0})
        assert all(rec[name] == 0.0 for pair in PUSHES.values() for name in pair), f


def test_offset_neurons_integrate_their_push_hold_and_clear() -> None:
    motor = LAYERS["motor"]
    for plus, minus in OFFSETS.values():
        row = motor.neurons.index(plus)
        push = PUSHES[plus[0]][0]
        u = np.zeros(motor.n)
        for k in range(1, 21):
            y = min(max(u[row], 0.0), 1.0)
            u = evaluate(motor, {push: 0.5, plus: y}, u)["_u"]
            # 0.5 of the 10 N span at GAIN mm per N s: GAIN * 5 N * 0.1 s per step.
            assert u[row] * 6.0 == pytest.approx(k * GAIN * 5.0 * 0.1, abs=1e-12)
        held = u[row]
        assert evaluate(motor, {plus: held}, u)["_u"][row] == pytest.approx(held, abs=1e-15)
        cleared = evaluate(motor, {plus: held, push: 1.0, "obj_off": 1.0}, u)["_u"][row]
        assert abs(cleared) < 1e-5
        other = evaluate(motor, {push: 1.0}, np.zeros(motor.n))["_u"][motor.neurons.index(minus)]
        assert other == 0.0


@pytest.mark.parametrize("axis", ["x", "y"])
def test_the_gantry_command_settles_at_the_offset(axis: str) -> None:
    """x_c's steady state: the grasper position plus 6 mm * (x_ctr+ - x_ctr-), Obj off."""
    motor = LAYERS["motor"]
    plus, minus = OFFSETS[axis]
    row = motor.neurons.index(f"{axis}_c")
    readings = encode(np.array([0.01, -0.02, -0.3] + [0.0] * 9))
    inputs = {"x_g": readings[0], "y_g": readings[1], "z_g": readings[2]}
    inputs |= {f"{a}_{s}{sign}_bar": 1.0 for a in "xyz" for s in ("obj", "tar") for sign in "+-"}
    inputs |= {"dz_off": 1.0, "jaw_off": 1.0}
    g = readings["xy".index(axis)]
    for y_plus, y_minus in ((0.0, 0.0), (0.25, 0.0), (0.0, 0.5), (0.3, 0.1)):
        steady = g + 6.0e-3 / POSITION_SPAN_M * (y_plus - y_minus)
        u = np.zeros(motor.n)
        u[row] = steady
        out = evaluate(motor, inputs | {plus: y_plus, minus: y_minus}, u)
        assert out["_u"][row] == pytest.approx(steady, abs=1e-12), (y_plus, y_minus)
        assert (steady - g) * POSITION_SPAN_M * 1000 == pytest.approx(6.0 * (y_plus - y_minus))


def test_the_other_modes_have_no_centring() -> None:
    for name in ("original", "force-inhibit", "force-cap"):
        names = {n for layer in mode_layers(GraspMode(name)).values() for n in layer.neurons}
        assert not names & {n for pair in (*PUSHES.values(), *OFFSETS.values()) for n in pair}


@pytest.mark.parametrize("gain", [-0.1, 2.5, math.nan])
def test_bad_centring_gains_are_refused(gain: float) -> None:
    with pytest.raises(ParameterError, match=r"centring_gain_mm_n_s must lie in \[0.0, 2.0\]"):
        GraspMode("regrasp", centring_gain_mm_n_s=gain)
