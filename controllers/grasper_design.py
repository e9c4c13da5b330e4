"""Hand-derived (functional-subnetwork) conductances of the grasper network of docs/controller.md.

Each layer is built analytically so that it already implements its specification; the
trainer fine-tunes these by BPTT, or learns them from a random start inside the same masks.
All neurons have g_m = 1, E_lo = 0 and E_hi = 1 unless stated (receptors use a narrow
activation range so they act as sharp thresholds). The logic neurons use steep designs
(reversal potentials of tens of units) so that an input above 0.55 or below 0.45 drives
them fully on or off; command neurons latch: a command neuron stays on while its own
previous activity is above about 0.3, and the next phase switches on (done > 0.45) before
the current one lets go (done > 0.65), so a phase change never leaves all neurons silent.
"""

from __future__ import annotations

from controllers.encoding import (
    CONTACT_RAMP_N,
    FORCE_SPAN_N,
    GRIP_RAMP_N,
    POSITION_RAMP_M,
    POSITION_SPAN_M,
    READINGS,
    Thresholds,
)
from controllers.network import Layer, LayerBuilder

DT_S = 0.1
AXES = ("x", "y", "z")
PHASES = (
    "move_to_object",
    "reach_object",
    "close_grasper",
    "lift_object",
    "move_to_target",
    "reach_target",
    "release_object",
    "retract_grasper",
)
"""Command neurons of phases I..VIII (phase IX, done, is all of them silent)."""
DETECTORS = ("obj_far", "obj_away", "lift_away", "tar_far", "tar_away", "ret_away", "grip", "free")
EXIT_LITERAL = (
    ("obj_far", False),
    ("obj_away", False),
    ("grip", True),
    ("lift_away", False),
    ("tar_far", False),
    ("tar_away", False),
    ("free", True),
    ("ret_away", False),
)
"""Exit condition of each phase: (detector, required value)."""
INTER = ("Obj", "Tar", "dz", "Jaw", "dz_off", "jaw_off")
INTER_SOURCES = {
    "Obj": (0, 1, 2, 3),
    "Tar": (4, 5, 6, 7),
    "dz": (0, 3, 4, 7),
    "Jaw": (2, 3, 4, 5),
}
"""Phases (0-based) exciting each interneuron; dz_off and jaw_off are their complements."""
SOURCES = ("obj", "tar", "hold")
MOTOR = ("x_c", "y_c", "z_c", "Jaw_c")
MOTOR_TAU_S = (0.1, 0.3, 0.1, 0.3)
"""Effective time constants of the motor neurons (docs/controller.md)."""

# Steep single-input switch: off at y <= 0.45, on at y >= 0.55 (b + E y over 1 + y).
_OR_E, _OR_B = 15.5, -6.975
_NOT_E, _NOT_B = -14.5, 7.975
# Three-input AND: off at a total of 2.45, on at 2.55.
_AND3_E, _AND3_B = 35.5, -86.975
# Transition neurons: command (previous step) AND detector literal.
_POS_LIT = {"b": -34.85, "c": 23.375, "d": 25.5}
_NEG_LIT = {"b": -8.975, "c": 22.45, "d": -24.5}
# Command neurons: predecessor's done (on at 0.45), own activity, own done (off at 0.65).
_CMD = {"b": -5.075, "enter": 14.5, "self": 21.65, "exit": -25.5}


def receptor_names() -> list[str]:
    names = [
        f"{p}_{a}{s}_{lvl}"
        for p in ("obj", "tar")
        for lvl in ("far", "away")
        for a in AXES
        for s in "+-"
    ]
    names += [f"{p}_z{s}_away" for p in ("lift", "ret") for s in "+-"]
    return [*names, "F1_grip", "F2_grip", "F3_grip", "F_contact"]


def gate_names() -> list[str]:
    return [f"{a}_{src}{bar}" for a in AXES for src in SOURCES for bar in ("", "_bar")]


def _receptor_layer(th: Thresholds) -> Layer:
    lb = LayerBuilder("receptor", receptor_names(), list(READINGS))
    width = POSITION_RAMP_M / POSITION_SPAN_M
    for p, offset in (("obj", 3), ("tar", 6)):
        for lvl, dist in (("far", th.th1_m), ("away", th.th2_m)):
            for k, a in enumerate(AXES):
                for s, sign in (("+", 1.0), ("-", -1.0)):
                    name = f"{p}_{a}{s}_{lvl}"
                    lb.current(name, READINGS[k], sign)
                    lb.current(name, READINGS[offset + k], -sign)
                    lb.neuron(name, -dist / POSITION_SPAN_M + width / 2, e_hi=width)
    for p, offset in (("lift", 3), ("ret", 6)):
        for s, sign in (("+", 1.0), ("-", -1.0)):
            name = f"{p}_z{s}_away"
            lb.current(name, "z_g", sign)
            lb.current(name, READINGS[offset + 2], -sign)
            bias = -sign * th.hover_m / POSITION_SPAN_M - th.th2_m / POSITION_SPAN_M + width / 2
            lb.neuron(name, bias, e_hi=width)
    grip_w = GRIP_RAMP_N / FORCE_SPAN_N
    for k in (1, 2, 3):
        lb.current(f"F{k}_grip", f"F{k}", 1.0)
        lb.neuron(f"F{k}_grip", -th.grip_n / FORCE_SPAN_N + grip_w / 2, e_hi=grip_w)
    contact_w = CONTACT_RAMP_N / FORCE_SPAN_N
    for k in (1, 2, 3):
        lb.current("F_contact", f"F{k}", 1.0)
    lb.neuron("F_contact", -th.release_n / FORCE_SPAN_N + contact_w / 2, e_hi=contact_w)
    return lb.build()


def _detector_layer() -> Layer:
    lb = LayerBuilder("detector", list(DETECTORS), receptor_names())
    groups = {
        "obj_far": [f"obj_{a}{s}_far" for a in AXES for s in "+-"],
        "obj_away": [f"obj_{a}{s}_away" for a in AXES for s in "+-"],
        "lift_away": [f"obj_{a}{s}_away" for a in "xy" for s in "+-"]
        + ["lift_z+_away", "lift_z-_away"],
        "tar_far": [f"tar_{a}{s}_far" for a in AXES for s in "+-"],
        "tar_away": [f"tar_{a}{s}_away" for a in AXES for s in "+-"],
        "ret_away": [f"tar_{a}{s}_away" for a in "xy" for s in "+-"]
        + ["ret_z+_away", "ret_z-_away"],
    }
    for det, pres in groups.items():
        for pre in pres:
            lb.synapse(det, pre, 1.0, _OR_E)
        lb.neuron(det, _OR_B)
    for k in (1, 2, 3):
        lb.synapse("grip", f"F{k}_grip", 1.0, _AND3_E)
    lb.neuron("grip", _AND3_B)
    lb.synapse("free", "F_contact", 1.0, _NOT_E)
    lb.neuron("free", _NOT_B)
    return lb.build()


def _transition_layer() -> Layer:
    done = [f"{p}_done" for p in PHASES]
    lb = LayerBuilder("transition", done, [*DETECTORS, *PHASES])
    for phase, name, (det, value) in zip(PHASES, done, EXIT_LITERAL, strict=True):
        design = _POS_LIT if value else _NEG_LIT
        lb.synapse(name, phase, 1.0, design["c"])
        lb.synapse(name, det, 1.0, design["d"])
        lb.neuron(name, design["b"])
    return lb.build()


def _command_layer() -> Layer:
    done = [f"{p}_done" for p in PHASES]
    lb = LayerBuilder("command", list(PHASES), [*PHASES, *done])
    for k, phase in enumerate(PHASES):
        if k > 0:
            lb.synapse(phase, done[k - 1], 1.0, _CMD["enter"])
        lb.synapse(phase, phase, 1.0, _CMD["self"])
        lb.synapse(phase, done[k], 1.0, _CMD["exit"])
        lb.neuron(phase, _CMD["b"])
    return lb.build()


def _inter_layer() -> Layer:
    lb = LayerBuilder("inter", list(INTER), list(PHASES))
    for name, phases in INTER_SOURCES.items():
        for k in phases:
            lb.synapse(name, PHASES[k], 1.0, _OR_E)
        lb.neuron(name, _OR_B)
    for name, of in (("dz_off", "dz"), ("jaw_off", "Jaw")):
        for k in INTER_SOURCES[of]:
            lb.synapse(name, PHASES[k], 1.0, _NOT_E)
        lb.neuron(name, _NOT_B)
    return lb.build()


def _gate_layer() -> Layer:
    """Position relays: x_obj = s(x_o) while Obj is on, else 0; x_obj_bar = 1 - x_obj."""
    lb = LayerBuilder("gate", gate_names(), [*INTER, *READINGS])
    for k, a in enumerate(AXES):
        for src, reading in (("obj", READINGS[3 + k]), ("tar", READINGS[6 + k])):
            gate = "Obj" if src == "obj" else "Tar"
            lb.current(f"{a}_{src}", reading, 2.0)
            lb.synapse(f"{a}_{src}", gate, 1.0, 3.0)
            lb.neuron(f"{a}_{src}", -3.0)
            lb.current(f"{a}_{src}_bar", reading, -2.0)
            lb.synapse(f"{a}_{src}_bar", gate, 1.0, -2.0)
            lb.neuron(f"{a}_{src}_bar", 4.0)
        lb.current(f"{a}_hold", READINGS[k], 1.0)
        lb.current(f"{a}_hold_bar", READINGS[k], -1.0)
        for gate in ("Obj", "Tar"):
            lb.synapse(f"{a}_hold", gate, 1.0, -2.0)
            lb.synapse(f"{a}_hold_bar", gate, 1.0, 3.0)
        lb.neuron(f"{a}_hold", 0.0)
        lb.neuron(f"{a}_hold_bar", 1.0)
    return lb.build()


def _motor_layer(th: Thresholds) -> Layer:
    """Sum of the active relay of each axis (relay pairs keep the conductance constant)."""
    lb = LayerBuilder("motor", list(MOTOR), [*INTER, *READINGS, *gate_names()])
    for k, a in enumerate(AXES):
        motor = MOTOR[k]
        denom = 1.0 + len(SOURCES) + (1.0 if a == "z" else 0.0)
        for src in SOURCES:
            lb.synapse(motor, f"{a}_{src}", 1.0, denom)
            lb.synapse(motor, f"{a}_{src}_bar", 1.0, 0.0)
        if a == "z":
            lb.synapse(motor, "dz", 1.0, denom * th.hover_m / POSITION_SPAN_M)
            lb.synapse(motor, "dz_off", 1.0, 0.0)
        lb.neuron(motor, 0.0, tau=MOTOR_TAU_S[k] * denom)
    lb.synapse("Jaw_c", "Jaw", 1.0, 2.0)
    lb.synapse("Jaw_c", "jaw_off", 1.0, 0.0)
    lb.neuron("Jaw_c", 0.0, tau=MOTOR_TAU_S[3] * 2.0)
    return lb.build()


def analytic_layers(thresholds: Thresholds | None = None) -> list[Layer]:
    """The seven layers in evaluation order, with hand-derived parameters."""
    th = thresholds if thresholds is not None else Thresholds()
    return [
        _receptor_layer(th),
        _detector_layer(),
        _transition_layer(),
        _command_layer(),
        _inter_layer(),
        _gate_layer(),
        _motor_layer(th),
    ]
