"""Grasp-mode circuits checked neuron by neuron against their specification (docs/controller.md).

The specification is restated here in plain numbers, independent of the conductances that
``controllers.grasp_modes`` derives: what each added neuron must output for chosen inputs.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from controllers import GrasperController, ParameterError
from controllers.grasp_modes import GraspMode, mode_from_options
from controllers.mode_layers import extend
from controllers.network import LayerBuilder
from controllers.scripted import run_pick_and_place
from controllers.weights_io import DEFAULT_WEIGHTS, load_layers
from tests.controllers.mode_circuits import encoded_forces, evaluate, mode_layers

F_GRIP = 15.0
CUBE_START, CUBE, TARGET = (-0.1, -0.1, -0.285), (0.0, 0.0, -0.315), (0.15, 0.15, -0.335)


def test_original_mode_is_the_shipped_network_bit_for_bit() -> None:
    shipped, _ = load_layers(DEFAULT_WEIGHTS)
    for loaded in (GrasperController.load().layers, mode_layers(GraspMode("original")).values()):
        for a, b in zip(shipped, loaded, strict=True):
            assert a.neurons == b.neurons and a.inputs == b.inputs
            for f in ("tau", "b", "W", "V", "E_lo", "E_hi", "mask"):
                assert np.array_equal(getattr(a, f), getattr(b, f)), (a.name, f)


def test_extending_a_layer_with_an_input_it_reads_keeps_one_column() -> None:
    """The runtime places inputs by name (the last column of a name would win), so a mode
    that adds an input the layer already reads must write into that input's column."""
    motor = {layer.name: layer for layer in load_layers(DEFAULT_WEIGHTS)[0]}["motor"]
    reads = motor.inputs[0]
    lb = extend(motor, ["extra"], [reads, "new_input", "new_input"])
    assert lb.inputs == (*motor.inputs, "new_input")
    lb.synapse("extra", reads, 2.0, -1.0)
    built = lb.build()
    assert built.V[-1, 0] == 2.0 and built.W[-1, 0] == -2.0
    assert np.array_equal(built.W[: motor.n, : len(motor.inputs)], motor.W)


def test_a_layer_that_names_an_input_or_a_neuron_twice_is_refused() -> None:
    motor = {layer.name: layer for layer in load_layers(DEFAULT_WEIGHTS)[0]}["motor"]
    twice = LayerBuilder("twice", ["a"], ["x", "y", "x"])
    with pytest.raises(ParameterError, match=r"layer twice: input names listed twice: \['x'\]"):
        twice.build()
    with pytest.raises(ParameterError, match="neuron names listed twice"):
        replace(motor, neurons=(motor.neurons[0],) * motor.n)


@pytest.mark.parametrize("gain", [0.25, 1.0, 4.0])
def test_force_inhibit_circuit_neuron_by_neuron(gain: float) -> None:
    """F_squeeze = clip((mean force - F_grip) / 10 N); squeeze_brake = F_squeeze unless
    close_grasper was on (then below 2e-5 of it); with a jaw phase on, Jaw is fully on while
    gain * brake * 10 N <= 3.11 N, silent from 4.26 N, non-increasing between; jaw_off is
    its exact complement; without a jaw phase Jaw stays silent whatever the force."""
    layers = mode_layers(GraspMode("force-inhibit", inhibit_gain=gain))
    plain = mode_layers(GraspMode())
    jaw_prev = 1.0
    for e in np.linspace(-5.0, 12.0, 341):
        forces = (F_GRIP + e + 2.0, F_GRIP + e, F_GRIP + e - 2.0)
        rec = evaluate(layers["receptor"], encoded_forces(forces))
        squeeze = rec["F_squeeze"]
        assert squeeze == pytest.approx(np.clip(e / 10.0, 0, 1), abs=1e-12)
        ref = evaluate(plain["receptor"], encoded_forces(forces))
        assert all(rec[n] == ref[n] for n in plain["receptor"].neurons)
        for phase in ("lift_object", "move_to_target", "reach_target"):
            brake = evaluate(layers["transition"], {phase: 1.0, "F_squeeze": squeeze})
            assert brake["squeeze_brake"] == pytest.approx(squeeze, abs=1e-12)
            for close in (0.55, 1.0):
                closing = evaluate(
                    layers["transition"], {"close_grasper": close, "F_squeeze": squeeze}
                )
                assert closing["squeeze_brake"] <= 2e-5 * squeeze
        for phase in ("close_grasper", "lift_object", "move_to_target", "reach_target"):
            inter = evaluate(layers["inter"], {phase: 1.0, "squeeze_brake": squeeze})
            jaw = inter["Jaw"]
            if gain * e <= 3.11:
                assert jaw == 1.0
            if gain * e >= 4.27:
                assert jaw == 0.0
            assert inter["jaw_off"] == pytest.approx(1.0 - jaw, abs=1e-12)
            others = evaluate(plain["inter"], {phase: 1.0})
            for n in ("Obj", "Tar", "dz", "dz_off", "obj_off", "tar_off"):
                assert inter[n] == others[n]
        assert jaw <= jaw_prev + 1e-12
        jaw_prev = jaw
        for phase in ("move_to_object", "reach_object", "release_object", "retract_grasper"):
            inter = evaluate(layers["inter"], {phase: 1.0, "squeeze_brake": squeeze})
            assert inter["Jaw"] == 0.0 and inter["jaw_off"] == 1.0


def test_force_cap_track_neuron_is_close_and_not_yet_lifting() -> None:
    """Jaw_track is close_grasper AND NOT lift_object: on once close_grasper - lift_object
    >= 0.55, off while it is <= 0.5 (so off in the hand-over step, when both are on)."""
    inter = mode_layers(GraspMode("force-cap"))["inter"]
    grid = np.linspace(0.0, 1.0, 41)
    for close in grid:
        for lift in grid:
            track = evaluate(inter, {"close_grasper": close, "lift_object": lift})["Jaw_track"]
            if close - lift >= 0.55:
                assert track == 1.0, (close, lift, track)
            if close - lift <= 0.5:
                assert track == 0.0, (close, lift, track)


@pytest.mark.parametrize("speed", [0.5, 2.0, 50.0])
def test_force_cap_jaw_command_ramps_holds_and_opens(speed: float) -> None:
    """Jaw_c (activity = command / 19 mm): tracking adds speed * dt / 19 mm per step (capped
    at fully closed), with neither drive it keeps its value exactly, jaw_off opens it with
    the paper's 0.3 s time constant (factor 0.75 per 0.1 s step)."""
    motor = mode_layers(GraspMode("force-cap", closing_speed_mm_s=speed))["motor"]
    row = motor.neurons.index("Jaw_c")
    u = np.zeros(motor.n)
    u[row] = 0.0
    for _ in range(400):
        prev = u[row]
        out = evaluate(motor, {"Jaw_track": 1.0, "Jaw_c": min(prev, 1.0)}, u)
        u = out["_u"]
        if prev + speed * 0.1 / 19.0 <= 1.0:
            assert u[row] == pytest.approx(prev + speed * 0.1 / 19.0, abs=1e-12)
        assert 0.0 <= out["Jaw_c"] <= 1.0
    assert out["Jaw_c"] == 1.0
    for held in (0.0, 0.37, 0.8123, 1.0):
        u[row] = held
        out = evaluate(motor, {"Jaw_c": held}, u)
        assert out["_u"][row] == pytest.approx(held, abs=1e-15)
        out = evaluate(motor, {"Jaw_c": held, "jaw_off": 1.0}, u)
        assert out["_u"][row] == pytest.approx(0.75 * held, abs=1e-12)


@pytest.mark.parametrize(
    "mode", [GraspMode(), GraspMode("force-inhibit"), GraspMode("force-cap", closing_speed_mm_s=5)]
)
def test_each_mode_finishes_the_scripted_cube_task(mode: GraspMode) -> None:
    ctl = GrasperController.load(grasp_mode=mode)
    trace = run_pick_and_place(ctl, CUBE_START, CUBE, TARGET)
    assert trace.phases[-1] == 9
    assert sorted(set(trace.phases)) == list(range(1, 10))


def test_force_cap_holds_the_command_from_the_hand_over_to_release() -> None:
    ctl = GrasperController.load(grasp_mode=GraspMode("force-cap", closing_speed_mm_s=3.0))
    trace = run_pick_and_place(ctl, CUBE_START, CUBE, TARGET)
    jaw = np.array([c[3] for c in trace.commands])
    phases = np.array(trace.phases)
    held = jaw[(phases >= 4) & (phases <= 6)]
    assert held.size > 10 and np.all(held == held[0])
    assert 0 < held[0] < 19.0
    assert np.all(np.diff(jaw[phases == 3]) >= 0)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"name": "squeeze"}, "unknown grasp mode 'squeeze'"),
        ({"name": "force-inhibit", "inhibit_gain": 9.0}, "inhibit_gain must lie in [0.25, 4.0]"),
        ({"name": "force-cap", "closing_speed_mm_s": 0.0}, "closing_speed_mm_s must lie in"),
        ({"name": "force-cap", "closing_speed_mm_s": float("nan")}, "closing_speed_mm_s"),
    ],
)
def test_bad_modes_and_parameters_are_refused(kwargs: dict, message: str) -> None:
    with pytest.raises(ParameterError, match=message.replace("[", r"\[").replace("]", r"\]")):
        GraspMode(**kwargs)


def test_options_default_and_record_only_what_the_mode_uses() -> None:
    assert mode_from_options("force-cap").to_dict() == {
        "name": "force-cap",
        "closing_speed_mm_s": 2.0,
    }
    assert mode_from_options(
        "force-inhibit", inhibit_gain=3.0, closing_speed_mm_s=None
    ).to_dict() == {
        "name": "force-inhibit",
        "inhibit_gain": 3.0,
    }
    assert mode_from_options("original").to_dict() == {"name": "original"}
