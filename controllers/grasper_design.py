"""Hand-derived (functional-subnetwork) conductances of the grasper network of docs/controller.md.

Each layer is built analytically so that it already implements its specification; the
trainer fine-tunes these by BPTT, or learns them from a random start inside the same masks.
All neurons have g_m = 1, E_lo = 0 and E_hi = 1 unless stated (receptors use a narrow
activation range so they act as sharp thresholds). The logic neurons use steep designs
(reversal potentials of tens of units) so that an input above 0.55 or below 0.45 drives
them fully on or off.

The sequencer hands over by commitment, never by a race: a command neuron latches on its
own once above 0.28, and only a committed successor (activity >= 0.35 at the previous
step) silences its predecessor, fully from 0.38. A detector held inside its switching band
can therefore delay a hand-over but never split it, undo it, or silence every phase.
Obj yields to every phase of the target half (Obj = 0 as soon as those phases sum to 0.4,
before Tar starts rising at 0.45), so Obj * Tar = 0 exactly. The gate relays shunt the
displacement towards their source with the complement of their gate, which makes every
motor target a convex blend of the grasper and one source position (to 1e-5 of the
encoding span, 6 um) for any activity of the gate, and exact when it is 0 or 1.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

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
"""Command neurons of phases I..VIII."""
COMMANDS = (*PHASES, "done")
"""The command layer: phases I..VIII and phase IX, done (holds the grasper until reset)."""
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
INTER = ("Obj", "Tar", "dz", "Jaw", "dz_off", "jaw_off", "obj_off", "tar_off")
INTER_SOURCES = {
    "Obj": (0, 1, 2, 3),
    "Tar": (4, 5, 6, 7),
    "dz": (0, 3, 4, 7),
    "Jaw": (2, 3, 4, 5),
}
"""Phases (0-based) exciting each interneuron; Obj is also inhibited by the Tar phases.
The ``*_off`` neurons are exact complements of Obj, Tar, dz and Jaw."""
COMPLEMENTS = {"dz_off": "dz", "jaw_off": "Jaw", "obj_off": "Obj", "tar_off": "Tar"}
SOURCES = ("obj", "tar")
GATES = {"obj": "obj_off", "tar": "tar_off"}
"""Each source's relays are shunted by the complement of its gate interneuron."""
MOTOR = ("x_c", "y_c", "z_c", "Jaw_c")
MOTOR_TAU_S = (0.1, 0.1, 0.1, 0.3)
"""Effective time constants of the motor neurons (docs/controller.md)."""

# Steep OR: off at a summed input <= 0.45, on at >= 0.55 (b + E y over 1 + y).
_OR_E, _OR_B = 15.5, -6.975
# Three-input AND: off at a total of 2.45, on at 2.55; NOT: on below 0.45, off above 0.55.
_AND3_E, _AND3_B = 35.5, -86.975
_NOT_E, _NOT_B = -14.5, 7.975
# Transition neurons: command (previous step) AND detector literal.
_POS_LIT = {"b": -34.85, "c": 23.375, "d": 25.5}
_NEG_LIT = {"b": -8.975, "c": 22.45, "d": -24.5}
# Command neurons (inputs 0..1): the own previous activity latches from 0.282 (none below
# 0.25); the predecessor's done enters from 0.524 (none below 0.455); the successor's
# previous activity silences a latched neuron from 0.375 (latched and entered: 0.65) and
# not at all below 0.346, so only a committed (self-latching) successor silences.
_CMD = {"b": -10.0, "enter": 22.0, "self": 40.0, "kill": -80.0}
# Obj: on with phases I..IV summing to >= 0.55 while V..VIII sum to <= 0.005; off once
# V..VIII sum to 0.4 whatever I..IV do (Tar needs 0.45), or I..IV sum to <= 0.45.
_OBJ = {"b": -13.95, "early": 31.0, "late_g": 10.0, "late": -30.0}
_SHUNT_G = 1e5
"""Gate shunt: a half-open gate bends a relay off the exact product by < 1 / _SHUNT_G."""


def phase_of(commands: NDArray[np.float64]) -> NDArray[np.int64]:
    """Phase 1..9 reported by command activities (..., 9): the latest neuron above 0.5 (the
    overlap step of a hand-over reports the new phase), else the most active one."""
    on = commands > 0.5
    latest = commands.shape[-1] - 1 - np.argmax(on[..., ::-1], axis=-1)
    return np.where(on.any(axis=-1), latest, np.argmax(commands, axis=-1)) + 1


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
    """Per axis and source, the positive and negative part of the displacement grasper ->
    source (e.g. ``x_obj+`` = max(x_o - x_g, 0) while Obj is on), each with its complement."""
    return [
        f"{a}_{src}{s}{bar}" for a in AXES for src in SOURCES for s in "+-" for bar in ("", "_bar")
    ]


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
    """Phase k: entered by done_{k-1}, kept by its own activity, silenced by phase k+1."""
    done = [f"{p}_done" for p in PHASES]
    lb = LayerBuilder("command", list(COMMANDS), [*COMMANDS, *done])
    for k, cmd in enumerate(COMMANDS):
        if k > 0:
            lb.synapse(cmd, done[k - 1], 1.0, _CMD["enter"])
        lb.synapse(cmd, cmd, 1.0, _CMD["self"])
        if k + 1 < len(COMMANDS):
            lb.synapse(cmd, COMMANDS[k + 1], 1.0, _CMD["kill"])
        lb.neuron(cmd, _CMD["b"])
    return lb.build()


def _inter_layer() -> Layer:
    lb = LayerBuilder("inter", list(INTER), list(PHASES))
    for name, phases in INTER_SOURCES.items():
        for k in phases:
            lb.synapse(name, PHASES[k], 1.0, _OBJ["early"] if name == "Obj" else _OR_E)
        lb.neuron(name, _OBJ["b"] if name == "Obj" else _OR_B)
    for k in INTER_SOURCES["Tar"]:
        lb.synapse("Obj", PHASES[k], _OBJ["late_g"], _OBJ["late"])
    for name, of in COMPLEMENTS.items():
        lb.mirror(name, of)
    return lb.build()


def _gate_layer() -> Layer:
    """``x_obj+`` = clip((x_o - x_g - off) / (1 + G off)) with off = obj_off: the exact
    displacement when Obj is on, exactly 0 when it is off (|displacement| <= 1 encoded)."""
    lb = LayerBuilder("gate", gate_names(), [*INTER, *READINGS])
    for k, a in enumerate(AXES):
        for src, offset in (("obj", 3), ("tar", 6)):
            for s, sign in (("+", 1.0), ("-", -1.0)):
                name = f"{a}_{src}{s}"
                lb.current(name, READINGS[offset + k], sign)
                lb.current(name, READINGS[k], -sign)
                lb.synapse(name, GATES[src], _SHUNT_G, -1.0 / _SHUNT_G)
                lb.neuron(name, 0.0)
                lb.mirror(f"{name}_bar", name)
    return lb.build()


def _motor_layer(th: Thresholds) -> Layer:
    """x_c = x_g + the four relayed displacement parts (+ dz h for z_c). Every relay comes
    with its complement through equal conductances, so the synaptic conductance is constant
    (D = 1 + number of pairs) and the steady state is exactly that sum."""
    lb = LayerBuilder("motor", list(MOTOR), [*INTER, *READINGS, *gate_names()])
    for k, a in enumerate(AXES):
        motor = MOTOR[k]
        pairs = 2 * len(SOURCES) + (1 if a == "z" else 0)
        denom = 1.0 + pairs
        lb.current(motor, READINGS[k], denom)
        for src in SOURCES:
            lb.synapse(motor, f"{a}_{src}+", 1.0, denom)
            lb.synapse(motor, f"{a}_{src}+_bar", 1.0, 0.0)
            lb.synapse(motor, f"{a}_{src}-", 1.0, 0.0)
            lb.synapse(motor, f"{a}_{src}-_bar", 1.0, denom)
        if a == "z":
            lb.synapse(motor, "dz", 1.0, denom * th.hover_m / POSITION_SPAN_M)
            lb.synapse(motor, "dz_off", 1.0, 0.0)
        # The negative parts enter through their complements: -denom per source cancels 1.
        lb.neuron(motor, -denom * len(SOURCES), tau=MOTOR_TAU_S[k] * denom)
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
