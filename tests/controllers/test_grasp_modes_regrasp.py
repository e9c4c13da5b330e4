"""The ``regrasp`` circuit checked neuron by neuron against its plain-number statement.

Statement (docs/controller.md, "regrasp"): attempt a = 1 + (latched retries) grips at
T_a = first + (a - 1) step on every jaw, counts the grip lost when two jaws fall below
T_a / 2 and opens the command while a jaw is above T_a + 1.5 N in III (fast) and above
T_a + 3 N once it is held (IV on, slowly), but in the last attempt;
phase III closes at the closing speed until the first touch, steps back by the lead, then
squeezes slowly; a loss in IV-V re-enters phase I (done only once no jaw touches) and
latches one more retry; phase III beyond its time limit hands over to lift if two jaws
grip (a pinch), and otherwise latches one more retry and squeezes on.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from controllers import GrasperController, ParameterError
from controllers.encoding import Thresholds
from controllers.grasp_modes import GraspMode
from controllers.grasper_design import COMMANDS, PHASES
from controllers.layer_targets import regrasp_targets
from controllers.regrasp import CAP_MARGIN_N, HOLD_MARGIN_N
from controllers.scripted import run_pick_and_place
from tests.controllers.mode_circuits import encoded_forces, evaluate, mode_layers

MODE = GraspMode("regrasp", max_attempts=4, first_grip_n=3.0, grip_step_n=4.0,
                 close_time_s=20.0, closing_speed_mm_s=1.5, squeeze_speed_mm_s=0.3)  # fmt: skip
LAYERS = mode_layers(MODE)
RETRIES = ["retry_1", "retry_2", "retry_3"]
EDGE = (0.0, 0.1, 0.9, 1.0)
"""Logic inputs within 0.1 of off or on."""


def _retries(count: int) -> dict[str, float]:
    return {name: float(j < count) for j, name in enumerate(RETRIES)}


@pytest.mark.parametrize("count", [0, 1, 2, 3])
def test_grip_and_loss_receptors_follow_the_attempt(count: int) -> None:
    grip = 3.0 + 4.0 * count
    for f in np.linspace(0.0, 20.0, 801):
        forces = (f, f + 0.05, max(f - 0.05, 0.0))
        rec = evaluate(LAYERS["receptor"], encoded_forces(forces) | _retries(count))
        for k, fk in enumerate(forces, start=1):
            if fk >= grip + 0.1:
                assert rec[f"F{k}_grip"] > 1 - 1e-9, (count, fk)
            if fk <= grip - 0.1:
                assert rec[f"F{k}_grip"] < 1e-9, (count, fk)
            if fk <= grip / 2 - 0.1:
                assert rec[f"F{k}_lost"] > 1 - 1e-9, (count, fk)
            if fk >= grip / 2 + 0.1:
                assert rec[f"F{k}_lost"] < 1e-9, (count, fk)


def test_loss_detector_needs_two_of_the_three_jaws() -> None:
    for values in itertools.product(EDGE, repeat=3):
        inputs = {f"F{k}_lost": v for k, v in enumerate(values, start=1)}
        out = evaluate(LAYERS["detector"], inputs)
        assert out["lost"] == float(sum(v > 0.5 for v in values) >= 2), values


def test_timer_receptor() -> None:
    for y in np.linspace(0.0, 1.0, 1001):
        rec = evaluate(LAYERS["receptor"], {"close_timer": y})
        if y >= 0.97:
            assert rec["stalled"] == 1.0
        if y <= 0.95:
            assert rec["stalled"] == 0.0


@pytest.mark.parametrize("closing", [0.0, 1.0])
def test_cap_receptors_grade_the_force_above_the_cap_until_the_last_attempt(
    closing: float,
) -> None:
    """F_k_over while close_grasper was on (III), F_k_hold once it is off (the held grip)."""
    acting, silent = ("F1_over", "F1_hold") if closing else ("F1_hold", "F1_over")
    for count in (0, 1, 2, 3):
        cap = 3.0 + 4.0 * count + (1.5 if closing else 3.0)
        for f in np.linspace(0.0, 25.0, 501):
            inputs = encoded_forces((f, 0.0, 0.0)) | _retries(count)
            rec = evaluate(LAYERS["receptor"], inputs | {"close_grasper": closing})
            expected = 0.0 if count == 3 else float(np.clip((f - cap) / 2.0, 0.0, 1.0))
            assert rec[acting] == pytest.approx(expected, abs=1e-9), (count, f)
            assert rec[silent] == 0.0, (count, f)


def test_caps_open_the_command_fast_while_closing_and_slowly_once_held() -> None:
    """A jaw fully over its cap opens Jaw_c at 3 mm/s in III and at 0.5 mm/s from IV on."""
    motor = LAYERS["motor"]
    row = motor.neurons.index("Jaw_c")
    for cap, speed in (("F2_over", 3.0), ("F2_hold", 0.5)):
        u = np.zeros(motor.n)
        u[row] = 0.8
        out = evaluate(motor, {cap: 1.0, "Jaw_c": 0.8}, u)["_u"]
        assert (out[row] - 0.8) * 19.0 == pytest.approx(-0.1 * speed, abs=1e-12), cap


def test_touch_latch_and_its_first_step() -> None:
    """touched = close_grasper AND (touched OR F_contact); touch_edge = close_grasper AND
    F_contact AND NOT touched; Jaw_rush = close_grasper AND NOT touched (touched: previous
    step's)."""
    inter = LAYERS["inter"]
    for touched, close, contact in itertools.product(EDGE, repeat=3):
        out = evaluate(inter, {"touched": touched, "close_grasper": close, "F_contact": contact})
        t, c, x = touched > 0.5, close > 0.5, contact > 0.5
        assert out["touched"] == float(c and (t or x)), (touched, close, contact)
        assert out["touch_edge"] == float(c and x and not t), (touched, close, contact)
        assert out["Jaw_rush"] == float(c and not t), (touched, close, contact)


def test_watch_rush_and_failure_events_are_their_logic() -> None:
    inter, trans = LAYERS["inter"], LAYERS["transition"]
    for phase in PHASES:
        for last in (0.0, 0.005, 0.4, 0.9, 1.0):  # the Obj design: yields from 0.4 on
            out = evaluate(inter, {phase: 1.0, "retry_3": last})
            holding = phase in ("lift_object", "move_to_target")
            assert out["hold_watch"] == float(holding and last < 0.1), (phase, last)
            closing = phase == "close_grasper"
            assert out["close_watch"] == float(closing and last < 0.1), (phase, last)
    for watch, det, grip in itertools.product(EDGE, EDGE, EDGE):
        out = evaluate(trans, {"hold_watch": watch, "lost": det, "grip": grip,
                               "close_watch": watch, "stalled": det})  # fmt: skip
        expected = float(watch > 0.5 and det > 0.5)
        assert out["slip_done"] == expected, (watch, det, grip)
        assert out["stall_done"] == float(expected and grip < 0.5), (watch, det, grip)


def test_grip_detector_takes_a_pinch_once_phase_three_has_stalled() -> None:
    """grip = all three F_k_grip, or two of them with ``stalled``; a stall that finds a
    grip hands over to lift and is no failure (no close_grasper_done at half a grip)."""
    detector, trans = LAYERS["detector"], LAYERS["transition"]
    for *grips, stalled in itertools.product(EDGE, repeat=4):
        inputs = {f"F{k}_grip": v for k, v in enumerate(grips, start=1)} | {"stalled": stalled}
        jaws = sum(v > 0.5 for v in grips)
        expected = float(jaws == 3 or (jaws == 2 and stalled > 0.5))
        assert evaluate(detector, inputs)["grip"] == expected, (grips, stalled)
    for grip in np.linspace(0.0, 1.0, 101):
        out = evaluate(trans, {"close_grasper": 1.0, "close_watch": 1.0, "stalled": 1.0,
                               "grip": grip})  # fmt: skip
        assert out["stall_done"] * out["close_grasper_done"] == 0.0, grip


def test_a_slip_re_enters_phase_one_and_silences_the_grasp_phases() -> None:
    command = LAYERS["command"]
    for phase in ("close_grasper", "lift_object", "move_to_target", "reach_target"):
        entered = evaluate(command, {phase: 1.0, "slip_done": 1.0})
        assert entered["move_to_object"] == 1.0 and entered[phase] == 1.0
        after = evaluate(command, {phase: 1.0, "move_to_object": 1.0, "slip_done": 1.0})
        assert after[phase] == 0.0 and after["move_to_object"] == 1.0
    stalled = evaluate(command, {"close_grasper": 1.0, "stall_done": 1.0})
    assert stalled["close_grasper"] == 1.0 and stalled["move_to_object"] == 0.0
    for k, cmd in enumerate(COMMANDS):  # without an event every phase keeps itself
        out = evaluate(command, {cmd: 1.0})
        assert [out[c] for c in COMMANDS] == [float(j == k) for j in range(len(COMMANDS))]


def test_phase_one_is_done_only_once_no_jaw_touches() -> None:
    trans = LAYERS["transition"]
    for far, contact in itertools.product(EDGE, EDGE):
        out = evaluate(trans, {"move_to_object": 1.0, "obj_far": far, "F_contact": contact})
        assert out["move_to_object_done"] == float(far < 0.5 and contact < 0.5), (far, contact)


def test_retry_latches_count_each_failure_once() -> None:
    """retry_j = previous retry_j OR (event AND retry_{j-1} AND NOT move_to_object(prev))."""
    command = LAYERS["command"]
    for values in itertools.product(EDGE, repeat=6):
        slip, r1, r2, r3, move, stall = values
        inputs = {"slip_done": slip, "stall_done": 0.0 if slip > 0 else stall,
                  "retry_1": r1, "retry_2": r2, "retry_3": r3, "move_to_object": move}  # fmt: skip
        out = evaluate(command, inputs)
        event = slip > 0.5 or inputs["stall_done"] > 0.5
        fresh = event and move < 0.5
        prev = [True, r1 > 0.5, r2 > 0.5]
        for j, name in enumerate(RETRIES):
            expected = inputs[name] > 0.5 or (fresh and prev[j])
            assert out[name] == float(expected), (inputs, name)


def test_timer_counts_phase_three_at_half_speed_until_the_touch_and_resets() -> None:
    motor = LAYERS["motor"]
    row = motor.neurons.index("close_timer")

    def step(u: np.ndarray, **inputs: float) -> np.ndarray:
        y = min(max(u[row], 0.0), 1.0)
        return evaluate(motor, {**inputs, "close_timer": y}, u)["_u"]

    u = np.zeros(motor.n)
    for k in range(1, 41):
        u = step(u, close_grasper=1.0)
        assert u[row] == pytest.approx(k * 0.1 / 40.0, abs=1e-12)
    for k in range(1, 41):
        u = step(u, close_grasper=1.0, touched=1.0)
        assert u[row] == pytest.approx(0.1 + k * 0.1 / 20.0, abs=1e-12)
    held = u[row]
    assert step(u)[row] == pytest.approx(held, abs=1e-15)
    assert step(u, jaw_off=1.0)[row] == pytest.approx(0.75 * held, abs=1e-12)
    for clear in ("move_to_object", "stall_done"):
        assert abs(step(u, close_grasper=1.0, touched=1.0, **{clear: 1.0})[row]) < 1e-5


def test_jaw_command_closes_steps_back_at_the_touch_then_squeezes_slowly() -> None:
    """Closing speed v until the touch, one step back of v * 2.5 s at it, squeeze speed after."""
    motor = LAYERS["motor"]
    row = motor.neurons.index("Jaw_c")
    u = np.zeros(motor.n)
    u[row] = 0.5
    steps = {
        "rush": ({"Jaw_track": 1.0, "Jaw_rush": 1.0}, 0.1 * 1.5),
        "touch": ({"Jaw_track": 1.0, "Jaw_rush": 1.0, "touch_edge": 1.0}, 0.1 * 1.5 - 1.5 * 2.5),
        "squeeze": ({"Jaw_track": 1.0}, 0.1 * 0.3),
        "hold": ({}, 0.0),
    }
    for inputs, change_mm in steps.values():
        before = u[row]
        u = evaluate(motor, {**inputs, "Jaw_c": before}, u)["_u"]
        assert (u[row] - before) * 19.0 == pytest.approx(change_mm, abs=1e-12)


def test_scripted_cube_finishes_and_the_attempts_are_the_latched_retries() -> None:
    ctl = GrasperController.load(grasp_mode=MODE)
    trace = run_pick_and_place(ctl, (-0.1, -0.1, -0.285), (0.0, 0.0, -0.315),
                               (0.15, 0.15, -0.335), keep_activities=True)  # fmt: skip
    assert trace.phases[-1] == 9
    latched = [1 + sum(a[r] > 0.5 for r in RETRIES) for a in trace.activities]
    assert latched == sorted(latched) and ctl.attempts == latched[-1]


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"max_attempts": 1}, "max_attempts must lie in [2, 6]"),
        ({"max_attempts": 2.5}, "max_attempts must be a whole number"),
        ({"first_grip_n": 0.0}, "first_grip_n must lie in [1.0, 15.0] N"),
        ({"grip_step_n": 20.0}, "grip_step_n must lie in [0.5, 10.0] N"),
        ({"close_time_s": float("inf")}, "close_time_s must lie in [5.0, 100.0] s"),
        ({"squeeze_speed_mm_s": 0.0}, "squeeze_speed_mm_s must lie in [0.05, 5.0] mm/s"),
    ],
)
def test_bad_regrasp_parameters_are_refused(kwargs: dict, message: str) -> None:
    with pytest.raises(ParameterError, match=message.replace("[", r"\[").replace("]", r"\]")):
        GraspMode("regrasp", **kwargs)


def test_regrasp_records_its_parameters_and_thresholds() -> None:
    assert MODE.to_dict() == {"name": "regrasp", "closing_speed_mm_s": 1.5,
                              "squeeze_speed_mm_s": 0.3, "max_attempts": 4, "first_grip_n": 3.0,
                              "grip_step_n": 4.0, "close_time_s": 20.0,
                              "centring_gain_mm_n_s": 1.0}  # fmt: skip
    assert MODE.grip_thresholds_n(15.0) == [3.0, 7.0, 11.0, 15.0]
    assert GraspMode().grip_thresholds_n(15.0) == [15.0]


def test_circuit_meets_the_training_targets_of_layer_targets() -> None:
    """``controllers.layer_targets.regrasp_targets`` (what ``grasper train`` fits) and the
    derived circuit agree on random situations (forces kept off the switching ramps)."""
    rng = np.random.default_rng(3)
    logic = ["close_grasper", "lift_object", "move_to_target", "reach_target", "touched",
             "F_contact", "hold_watch", "close_watch", "lost", "stalled", "move_to_object",
             "slip_done", "stall_done", "grip"]  # fmt: skip
    checked = 0
    for _ in range(600):
        cols = {n: float(rng.random() < 0.5) for n in logic}
        cols["stall_done"] *= 1.0 - cols["slip_done"]
        cols["close_timer"] = cols["stalled"]  # the receptor layer reads stalled from it
        count = int(rng.integers(0, 4))
        cols |= _retries(count)
        grip = 3.0 + 4.0 * count
        forces = rng.uniform(0.0, 25.0, 3)
        if np.any(np.abs(np.subtract.outer(forces, [grip, grip / 2])) < 0.15):
            continue
        cols |= {f"F{k}": float(forces[k - 1]) for k in (1, 2, 3)}
        arrays = {k: np.array(v) for k, v in cols.items()}
        targets = regrasp_targets(arrays, Thresholds(), 3.0, 4.0, CAP_MARGIN_N, HOLD_MARGIN_N)
        values = cols | encoded_forces(tuple(forces))
        receptors = evaluate(LAYERS["receptor"], values)
        for layer in ("receptor", "detector", "inter", "transition", "command"):
            out = evaluate(LAYERS[layer], values | receptors if layer == "detector" else values)
            for name in set(targets) & set(LAYERS[layer].neurons):
                assert out[name] == pytest.approx(float(targets[name]), abs=1e-9), (name, cols)
                checked += 1
    assert checked > 6000
