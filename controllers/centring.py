"""Centring from the touch: while the jaws close, the gantry moves towards the jaws that press.

One closure muscle drives all three jaw mounts, so an object standing off the grasper's
axis (the placement jitter, which the controller does not know) is pinched by the two
near jaws while the third is still short: about 4 N per mm of offset lands on two jaws
more than on the third (docs/benchmarks.md). The jaws push the object with their normal
forces ``f_k`` along ``-u_k`` (``u_k`` the outward unit vector of jaw k at 0, 120 and 240
degrees in the gantry's x, y frame), so the jaws' net push on the grasper,
``P = sum_k f_k u_k``, points from the axis towards the object. Moving the grasper along
``P`` relieves the pressing jaws and brings the short one in; ``P = 0`` exactly when the
three forces are equal.

The circuit (docs/controller.md, "Centring") is an integral controller:

- ``push_x+``, ``push_x-``, ``push_y+``, ``push_y-`` (receptor layer): each half of P
  beyond a dead band of ``DEAD_BAND_N``, graded over ``PUSH_SPAN_N``, while close_grasper
  was on at the previous step (an additive gate: 0 in every other phase whatever P is).
- ``x_ctr+``, ``x_ctr-``, ``y_ctr+``, ``y_ctr-`` (motor layer): sample-and-hold neurons
  (the force-cap ``Jaw_c`` design) each integrating its push half at ``gain`` mm per
  N s, so their difference integrates P. They hold from the hand-over to lift on, and
  ``obj_off`` (phases V-IX) clears them within a step: the grasper carries the object
  centred and goes to the target itself, so the object is set down on it.
- ``x_c`` and ``y_c`` add ``x_ctr+ - x_ctr-`` (``y_ctr+ - y_ctr-``) times
  ``OFFSET_SPAN_MM``, through currents scaled as the grasper position's own: a current
  shifts the steady state without changing the motor neuron's constant conductance.
"""

from __future__ import annotations

import math

from controllers.encoding import FORCE_SPAN_N, POSITION_SPAN_M
from controllers.grasper_design import DT_S, MOTOR_TAU_S
from controllers.mode_layers import extend, rebuild, replace_layers
from controllers.network import Layer

JAW_ANGLES_DEG = (0.0, 120.0, 240.0)
"""Jaw k's direction in the gantry frame (sim/geometry.py: the hub does not rotate)."""
DEAD_BAND_N = 0.25
"""Net pushes below this do not move the grasper (force noise, solver residuals)."""
PUSH_SPAN_N = 10.0
"""A push half rises from 0 to 1 over this many newtons above the dead band."""
OFFSET_SPAN_MM = 6.0
"""Activity 1 of an offset neuron: the furthest the grasper moves per axis and sign."""
GATE_K = 5.0
"""Gate of the push halves: close_grasper off subtracts 5 (150 N of push) from them."""
CLEAR_G = 1e6
"""Shunt of the offset neurons by obj_off: it keeps at most 1e-6 of their value."""
_TAU_S = MOTOR_TAU_S[3]
PUSHES = {"x": ("push_x+", "push_x-"), "y": ("push_y+", "push_y-")}
OFFSETS = {"x": ("x_ctr+", "x_ctr-"), "y": ("y_ctr+", "y_ctr-")}


def push_weights() -> dict[str, tuple[float, float, float]]:
    """Per axis, the weights of F1..F3 in P (the components of the jaws' unit vectors)."""
    rad = [math.radians(a) for a in JAW_ANGLES_DEG]
    return {"x": tuple(math.cos(a) for a in rad), "y": tuple(math.sin(a) for a in rad)}  # type: ignore[dict-item]


def centring_circuit(layers: list[Layer], gain_mm_n_s: float) -> list[Layer]:
    """``layers`` plus the centring neurons, integrating at ``gain_mm_n_s`` mm per N s."""
    by = {layer.name: layer for layer in layers}
    pushes = [name for pair in PUSHES.values() for name in pair]
    offsets = [name for pair in OFFSETS.values() for name in pair]
    rb = extend(by["receptor"], pushes, ["close_grasper"])
    for axis, weights in push_weights().items():
        for name, sign in zip(PUSHES[axis], (1.0, -1.0), strict=True):
            for k, w in enumerate(weights, start=1):
                rb.current(name, f"F{k}", sign * w)
            rb.current(name, "close_grasper", GATE_K)
            rb.neuron(name, -DEAD_BAND_N / FORCE_SPAN_N - GATE_K, e_hi=PUSH_SPAN_N / FORCE_SPAN_N)

    mb = extend(by["motor"], offsets, [*pushes, *offsets, "obj_off"])
    lag = _TAU_S + DT_S
    # A full push half (PUSH_SPAN_N) moves the grasper gain * PUSH_SPAN_N mm/s: dt w /
    # (tau + dt) per step, in units of OFFSET_SPAN_MM.
    rate = gain_mm_n_s * PUSH_SPAN_N / OFFSET_SPAN_MM * lag
    for axis in ("x", "y"):
        for push, offset in zip(PUSHES[axis], OFFSETS[axis], strict=True):
            mb.current(offset, push, rate)
            mb.current(offset, offset, 1.0)
            mb.synapse(offset, "obj_off", CLEAR_G, 0.0)
            mb.neuron(offset, 0.0, tau=_TAU_S)
        motor = f"{axis}_c"
        # Scaled like the grasper position's own current: x_c = x_g + ... + offset.
        denom = float(mb.W[mb.neurons.index(motor), mb.inputs.index(f"{axis}_g")])
        step = denom * OFFSET_SPAN_MM / 1000.0 / POSITION_SPAN_M
        plus, minus = OFFSETS[axis]
        mb.current(motor, plus, step)
        mb.current(motor, minus, -step)
    return replace_layers(layers, rebuild(rb, by["receptor"]), rebuild(mb, by["motor"]))
