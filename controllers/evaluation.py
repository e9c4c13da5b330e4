"""End-to-end accuracy of an assembled grasper network against the specification.

Held-out situations (readings over the whole workspace, any previous phase or hand-over
overlap) go through
all seven layers in order (``Layer.potentials``, the plain form of Eqs. 3-6); the result
is compared with ``layer_targets.reference_step``. Reported: phase accuracy, detector
accuracy and how far from its threshold a wrong detector output can be (the switching
error, mm or N), and the steady-state motor command error (max and p99, mm) over the
situations whose phase agrees with the reference.
"""

from __future__ import annotations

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
from controllers.grasper_design import COMMANDS, DETECTORS, DT_S, MOTOR, phase_of
from controllers.layer_targets import Columns, detector_targets, receptor_targets, reference_step
from controllers.network import Layer
from controllers.sampling import sample_command_states, sample_readings

FloatArray = NDArray[np.float64]


def run_layers(layers: list[Layer], readings: FloatArray, prev: Columns) -> Columns:
    """One control step from the previous command activities ``prev`` (by neuron name);
    the motor layer is run to its steady state."""
    s = encode(readings)
    cols: Columns = {name: s[:, i] for i, name in enumerate(READINGS)}
    for layer in layers:
        source = {**cols, **prev} if layer.name in ("transition", "command") else cols
        x = np.stack([source[name] for name in layer.inputs], axis=-1)
        if layer.dynamic:
            h = np.zeros((len(x), layer.n))
            for _ in range(200):
                h = layer.potentials(x, h, DT_S)
        else:
            h = layer.potentials(x, None, DT_S)
        act = layer.activity(h)
        cols.update({name: act[:, i] for i, name in enumerate(layer.neurons)})
    return cols


def _margins(readings: FloatArray, th: Thresholds) -> dict[str, FloatArray]:
    g, o, t, f = readings[:, :3], readings[:, 3:6], readings[:, 6:9], readings[:, 9:]
    hover = np.array([0.0, 0.0, th.hover_m])

    def cheb(a: FloatArray, b: FloatArray) -> FloatArray:
        return np.abs(a - b).max(axis=1)

    return {
        "obj_far": (cheb(g, o) - th.th1_m) * 1e3,
        "obj_away": (cheb(g, o) - th.th2_m) * 1e3,
        "lift_away": (cheb(g, o + hover) - th.th2_m) * 1e3,
        "tar_far": (cheb(g, t) - th.th1_m) * 1e3,
        "tar_away": (cheb(g, t) - th.th2_m) * 1e3,
        "ret_away": (cheb(g, t + hover) - th.th2_m) * 1e3,
        "grip": f.min(axis=1) - th.grip_n,
        "free": th.release_n - f.sum(axis=1),
    }


def evaluate(
    layers: list[Layer], th: Thresholds, n: int = 20000, seed: int = 1
) -> dict[str, float]:
    """Held-out end-to-end figures (keys ending in _mm are millimetres, _n newtons)."""
    rng = np.random.default_rng(seed)
    readings = sample_readings(n, rng, th)
    prev = sample_command_states(n, rng)
    cols = run_layers(layers, readings, prev)
    _, ref_phase, ref_cmd = reference_step(readings, prev, th)
    raw = {name: readings[:, i] for i, name in enumerate(READINGS)}
    ref_det = detector_targets(receptor_targets(raw, th))
    margins = _margins(readings, th)
    wrong_mm, wrong_n, correct = 0.0, 0.0, []
    for det in DETECTORS:
        ok = (cols[det] > 0.5) == (ref_det[det] > 0.5)
        correct.append(ok)
        if not ok.all():
            worst = float(np.abs(margins[det][~ok]).max())
            if det in ("grip", "free"):
                wrong_n = max(wrong_n, worst)
            else:
                wrong_mm = max(wrong_mm, worst)
    got_phase = phase_of(np.stack([cols[c] for c in COMMANDS], axis=-1))
    motor = np.stack([cols[m] for m in MOTOR], axis=-1)
    cmd = np.concatenate(
        [POSITION_ORIGIN + POSITION_SPAN_M * motor[:, :3], JAW_MAX_MM * motor[:, 3:]], axis=1
    )
    # Commands are compared where the phase agrees; a phase that differs is a detector
    # output inside its switching band, which the switching error already accounts for.
    same = got_phase == ref_phase
    pos_err = np.abs(cmd[same, :3] - ref_cmd[same, :3]).max(axis=1) * 1e3
    return {
        "examples": float(n),
        "phase_accuracy": float((got_phase == ref_phase).mean()),
        "detector_accuracy": float(np.mean(correct)),
        "detector_switching_error_mm": wrong_mm,
        "force_switching_error_n": wrong_n,
        "motor_max_error_mm": float(pos_err.max()),
        "motor_p99_error_mm": float(np.percentile(pos_err, 99)),
        "jaw_max_error_mm": float(np.abs(cmd[same, 3] - ref_cmd[same, 3]).max()),
    }


SPECIFICATION = {
    "phase_accuracy": (">=", 0.999),
    "motor_max_error_mm": ("<=", 1.0),
    "jaw_max_error_mm": ("<=", 0.2),
    "detector_switching_error_mm": ("<=", 1.0),
    "force_switching_error_n": ("<=", 0.2),
}
"""What an assembled network must reach on held-out situations (``evaluate``'s keys):
phase accuracy, steady motor and jaw command errors, and how far from its threshold a
detector may switch (distance in mm, force in N)."""


def specification_failures(figures: dict[str, float]) -> list[str]:
    """The specification lines ``figures`` miss, as readable sentences (empty: it passes)."""
    failures = []
    for key, (op, limit) in SPECIFICATION.items():
        value = figures.get(key)
        ok = value is not None and (value >= limit if op == ">=" else value <= limit)
        if not ok:
            failures.append(f"{key} is {value} (must be {op} {limit})")
    return failures
