"""Plain-numpy reference of what every grasper layer must output (the training labels).

This is the specification of docs/controller.md written directly (Chebyshev distances,
thresholds, phase logic, motor equations), independent of any conductance. Each
``*_targets`` function takes the layer's inputs by name and returns its desired
activities in the layer's neuron order; ``reference_step`` applies the whole
specification to raw readings for end-to-end checks of an assembled network.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from controllers.encoding import (
    JAW_MAX_MM,
    POSITION_ORIGIN,
    POSITION_SPAN_M,
    READINGS,
    Thresholds,
    encode,
)
from controllers.grasper_design import (
    AXES,
    COMMANDS,
    COMPLEMENTS,
    EXIT_LITERAL,
    INTER_SOURCES,
    MOTOR_TAU_S,
    PHASES,
    phase_of,
)

FloatArray = NDArray[np.float64]
Columns = dict[str, FloatArray]
TargetFn = Callable[[Columns, Thresholds], Columns]


def _point(r: Columns, who: str) -> FloatArray:
    return np.stack([r[f"{a}_{who}"] for a in AXES], axis=-1)


def receptor_targets(r: Columns, th: Thresholds) -> Columns:
    """Per-axis, per-sign threshold crossings of raw readings (metres, newtons)."""
    g, out = _point(r, "g"), {}
    lift = np.array([0.0, 0.0, th.hover_m])
    for p, who in (("obj", "o"), ("tar", "t")):
        diff = g - _point(r, who)
        for lvl, dist in (("far", th.th1_m), ("away", th.th2_m)):
            for k, a in enumerate(AXES):
                out[f"{p}_{a}+_{lvl}"] = (diff[..., k] > dist).astype(float)
                out[f"{p}_{a}-_{lvl}"] = (-diff[..., k] > dist).astype(float)
        dz = (diff - lift)[..., 2]
        name = "lift" if p == "obj" else "ret"
        out[f"{name}_z+_away"] = (dz > th.th2_m).astype(float)
        out[f"{name}_z-_away"] = (-dz > th.th2_m).astype(float)
    for k in (1, 2, 3):
        out[f"F{k}_grip"] = (r[f"F{k}"] > th.grip_n).astype(float)
    out["F_contact"] = (r["F1"] + r["F2"] + r["F3"] >= th.release_n).astype(float)
    return out


def detector_targets(rec: Columns) -> Columns:
    """OR of the axis crossings (Chebyshev distance above a threshold), grip AND, free NOT."""

    def any_of(names: list[str]) -> FloatArray:
        return (np.max(np.stack([rec[n] for n in names]), axis=0) > 0.5).astype(float)

    both = [f"{a}{s}" for a in AXES for s in "+-"]
    flat = [f"{a}{s}" for a in "xy" for s in "+-"]
    return {
        "obj_far": any_of([f"obj_{c}_far" for c in both]),
        "obj_away": any_of([f"obj_{c}_away" for c in both]),
        "lift_away": any_of([f"obj_{c}_away" for c in flat] + ["lift_z+_away", "lift_z-_away"]),
        "tar_far": any_of([f"tar_{c}_far" for c in both]),
        "tar_away": any_of([f"tar_{c}_away" for c in both]),
        "ret_away": any_of([f"tar_{c}_away" for c in flat] + ["ret_z+_away", "ret_z-_away"]),
        "grip": (np.min(np.stack([rec[f"F{k}_grip"] for k in (1, 2, 3)]), axis=0) > 0.5) * 1.0,
        "free": (rec["F_contact"] < 0.5).astype(float),
    }


def transition_targets(cols: Columns) -> Columns:
    """``<phase>_done``: the phase was active last step and its exit condition holds now."""
    out = {}
    for phase, (det, value) in zip(PHASES, EXIT_LITERAL, strict=True):
        exit_now = (cols[det] > 0.5) == value
        out[f"{phase}_done"] = ((cols[phase] > 0.5) & exit_now).astype(float)
    return out


def command_targets(cols: Columns) -> Columns:
    """Next state: phase k is entered when k-1 is done and kept until phase k+1 was active.

    ``cols[cmd]`` is the previous activity. A hand-over takes one step of overlap: the step
    done_k fires, phase k+1 switches on while phase k is still on; phase k goes off at the
    next step. The last neuron, done (phase IX), is kept until reset.
    """
    out = {}
    for k, cmd in enumerate(COMMANDS):
        enter = cols[f"{PHASES[k - 1]}_done"] > 0.5 if k > 0 else False
        stay = cols[cmd] > 0.5
        if k + 1 < len(COMMANDS):
            stay = stay & (cols[COMMANDS[k + 1]] < 0.5)
        out[cmd] = (enter | stay).astype(float)
    return out


def inter_targets(cols: Columns) -> Columns:
    """OR of each interneuron's phases; Obj also needs every phase of the Tar half silent."""
    out = {
        name: (np.max(np.stack([cols[PHASES[k]] for k in ks]), axis=0) > 0.5).astype(float)
        for name, ks in INTER_SOURCES.items()
    }
    out["Obj"] = out["Obj"] * (1.0 - out["Tar"])
    for name, of in COMPLEMENTS.items():
        out[name] = 1.0 - out[of]
    return out


def gate_targets(cols: Columns) -> Columns:
    """Relays in encoded units: the displacement's positive / negative part grasper ->
    source while the source's gate is on, else 0; ``*_bar`` = 1 - relay."""
    s = dict(zip(READINGS, np.moveaxis(encode(_readings(cols)), -1, 0), strict=True))
    out = {}
    for a in AXES:
        for src, gate, who in (("obj", "Obj", "o"), ("tar", "Tar", "t")):
            on = cols[gate] > 0.5
            d = s[f"{a}_{who}"] - s[f"{a}_g"]
            for sign, part in (("+", d), ("-", -d)):
                out[f"{a}_{src}{sign}"] = np.where(on, np.clip(part, 0.0, 1.0), 0.0)
                out[f"{a}_{src}{sign}_bar"] = 1.0 - out[f"{a}_{src}{sign}"]
    return out


def motor_targets(cols: Columns, th: Thresholds) -> Columns:
    """Steady-state motor activities: x_c = Obj x_o + Tar x_t + (1 - Obj - Tar) x_g, ..."""
    s = dict(zip(READINGS, np.moveaxis(encode(_readings(cols)), -1, 0), strict=True))
    obj, tar = (cols["Obj"] > 0.5) * 1.0, (cols["Tar"] > 0.5) * 1.0
    out = {}
    for a, motor in zip(AXES, ("x_c", "y_c", "z_c"), strict=True):
        out[motor] = obj * s[f"{a}_o"] + tar * s[f"{a}_t"] + (1 - obj - tar) * s[f"{a}_g"]
    out["z_c"] = out["z_c"] + (cols["dz"] > 0.5) * th.hover_m / POSITION_SPAN_M
    out["Jaw_c"] = (cols["Jaw"] > 0.5) * 1.0
    return out


def motor_trajectory(target: FloatArray, start: FloatArray, steps: int, dt: float) -> FloatArray:
    """Desired motor series (N, T, 4): a first-order lag with the tau of docs/controller.md."""
    z = dt / (np.asarray(MOTOR_TAU_S) + dt)
    out = np.empty((target.shape[0], steps, target.shape[1]))
    h = start.copy()
    for t in range(steps):
        h = h + z * (target - h)
        out[:, t] = h
    return out


def _readings(cols: Columns) -> FloatArray:
    return np.stack([cols[name] for name in READINGS], axis=-1)


def reference_step(
    readings: FloatArray, prev: Columns, th: Thresholds
) -> tuple[Columns, NDArray[np.int64], FloatArray]:
    """The specification end to end from the previous command activities ``prev``: the next
    command activities, the phase they report (1..9) and steady commands (m, m, m, mm)."""
    r = {name: readings[..., i] for i, name in enumerate(READINGS)}
    det = detector_targets(receptor_targets(r, th))
    done = transition_targets({**det, **prev})
    cmd = command_targets({**prev, **done})
    inter = inter_targets(cmd)
    motor = motor_targets({**inter, **r}, th)
    act = np.stack([motor[m] for m in ("x_c", "y_c", "z_c")], axis=-1)
    pos = POSITION_ORIGIN + POSITION_SPAN_M * act
    phase = phase_of(np.stack([cmd[c] for c in COMMANDS], axis=-1))
    return cmd, phase, np.concatenate([pos, motor["Jaw_c"][..., None] * JAW_MAX_MM], axis=-1)


# Circuits added to the network (the grasp modes) register their specifications here.
ADDED_TARGETS: list[TargetFn] = []
"""Specifications of added circuits, applied in order after the grasper's own: each takes
every column computed so far (readings, every layer's targets, ``<phase>@prev``) and
returns its neurons' targets by name (it may also replace a target it changes, e.g. an
interneuron it inhibits). ``sampling.layer_columns`` applies them, so the trainer trains
any layer of a network whose neurons all have targets, with no change of its own."""


# --- Grasp-mode circuits (controllers.grasp_modes, controllers.regrasp) -------------------


def _flag(condition: NDArray[np.bool_]) -> FloatArray:
    return condition.astype(np.float64)


def regrasp_targets(
    cols: Columns,
    th: Thresholds,
    first_n: float,
    step_n: float,
    cap_margin_n: float,
    hold_margin_n: float,
) -> Columns:
    """Desired activities of the ``regrasp`` neurons that are logic or thresholds, from
    their inputs by name (forces in newtons, every other input an activity; previous-step
    values under the neuron's own name: ``touched``, ``retry_j``, ``move_to_object``,
    ``hold_watch``, ``close_watch``; ``grip`` as the transition layer reads it). ``th`` is
    unused (the attempts set the grip). The grip detector also takes a pinch (two jaws)
    once phase III has stalled, and a stall with a grip is no failure.

    ``retry_1 .. retry_{K-1}`` must all be given; the last one is the exhaustion latch.
    """
    retries = sorted((n for n in cols if n.startswith("retry_")), key=lambda n: int(n[6:]))
    done = sum(_flag(cols[r] > 0.5) for r in retries)
    grip = first_n + step_n * done
    last = cols[retries[-1]] > 0.5
    closing = cols["close_grasper"] > 0.5
    on = {name: cols[name] > 0.5 for name in cols}
    out: Columns = {}
    for k in (1, 2, 3):
        force = cols[f"F{k}"]
        out[f"F{k}_grip"] = _flag(force > grip)
        over = np.where(last, 0.0, np.clip((force - grip - cap_margin_n) / 2.0, 0.0, 1.0))
        hold = np.where(last, 0.0, np.clip((force - grip - hold_margin_n) / 2.0, 0.0, 1.0))
        out[f"F{k}_over"] = np.where(closing, over, 0.0)
        out[f"F{k}_hold"] = np.where(closing, 0.0, hold)
        out[f"F{k}_lost"] = _flag(force < grip / 2)
    out["lost"] = _flag(np.asarray(sum(out[f"F{k}_lost"] for k in (1, 2, 3)) >= 2))
    gripping = sum(out[f"F{k}_grip"] for k in (1, 2, 3)) + _flag(on["stalled"])
    out["grip"] = _flag(np.asarray(gripping >= 3))
    out.update(regrasp_inter_targets(cols))
    out["slip_done"] = _flag(on["hold_watch"] & on["lost"])
    out["stall_done"] = _flag(on["close_watch"] & on["stalled"] & ~on["grip"])
    fresh = (on["slip_done"] | on["stall_done"]) & ~on["move_to_object"]
    below = np.ones_like(done, dtype=bool)
    for r in retries:
        out[r] = _flag(on[r] | (fresh & below))
        below = on[r]
    return out


def regrasp_inter_targets(cols: Columns) -> Columns:
    """The regrasp interneurons (and force-cap's ``Jaw_track``) from the phases, the retry
    latches, ``F_contact`` and the previous ``touched`` (``touched@prev`` if given)."""
    retries = sorted((n for n in cols if n.startswith("retry_")), key=lambda n: int(n[6:]))
    used = ("close_grasper", "lift_object", "move_to_target", retries[-1], "F_contact")
    on = {name: cols[name] > 0.5 for name in used}
    was = cols.get("touched@prev", cols.get("touched", np.zeros_like(cols["F_contact"]))) > 0.5
    last, close = on[retries[-1]], on["close_grasper"]
    return {
        "hold_watch": _flag((on["lift_object"] | on["move_to_target"]) & ~last),
        "close_watch": _flag(close & ~last),
        "touched": _flag(close & (was | on["F_contact"])),
        "touch_edge": _flag(close & on["F_contact"] & ~was),
        "Jaw_rush": _flag(close & ~was),
        "Jaw_track": _flag(close & ~on["lift_object"]),
    }


def regrasp_training_columns(cols: Columns, th: Thresholds) -> Columns:
    """The ``ADDED_TARGETS`` entry of regrasp (default attempts): its interneurons' targets
    for the sampled phases, with a retry count and a previous ``touched`` drawn per
    situation (a generator seeded by the sampled forces: the same situations, the same
    draws). Only neurons regrasp adds are given, so the base network trains as before."""
    from controllers.grasp_modes import DEFAULT_MAX_ATTEMPTS

    seed = np.frombuffer(np.ascontiguousarray(cols["F1"]).tobytes(), dtype=np.uint32)
    rng = np.random.default_rng(seed[:64])
    n = cols["F1"].shape[0]
    count = rng.integers(0, DEFAULT_MAX_ATTEMPTS, n)
    state: Columns = {
        f"retry_{j}": _flag(np.asarray(count >= j)) for j in range(1, DEFAULT_MAX_ATTEMPTS)
    }
    state["touched@prev"] = _flag(np.asarray(rng.random(n) < 0.5))
    return state | regrasp_inter_targets(cols | state)


ADDED_TARGETS.append(regrasp_training_columns)
