"""Test helpers: the grasper network driven from chosen detector values, and hull checks.

``Downstream`` steps the layers after the detectors (transition, command, inter, gate and
the motor layer's steady state) for a batch of situations whose detector activities the
test sets directly, so a detector can be parked anywhere inside its switching band.
``hull_gaps`` / ``hull_gap`` measure how far points lie outside the hull of grasper, object
and target (and those h higher); ``trajectory_hull_gaps`` does it for a run's commands
against every grasper position reported so far.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import linprog
from scipy.spatial import ConvexHull

from controllers.encoding import HOVER_M, POSITION_ORIGIN, POSITION_SPAN_M, READINGS, encode
from controllers.grasper_design import COMMANDS, DETECTORS, EXIT_LITERAL, MOTOR
from controllers.network import Layer

FloatArray = NDArray[np.float64]
LIFT = np.array([0.0, 0.0, HOVER_M])


class Downstream:
    """The layers after the detectors, stepped on (B, ...) batches; the motor at steady state."""

    def __init__(self, layers: list[Layer]) -> None:
        self.layers = {layer.name: layer for layer in layers}

    def step(
        self, detectors: FloatArray, prev: FloatArray, readings: FloatArray
    ) -> dict[str, FloatArray]:
        """Activities by name for detectors (B, 8), previous commands (B, 9) and raw readings
        (B, 12); ``commands`` (B, 9) stacks the new command activities."""
        cols = dict(zip(DETECTORS, detectors.T, strict=True))
        cols.update(zip(COMMANDS, prev.T, strict=True))
        self._run(("transition", "command"), cols, readings)
        commands = np.stack([cols[c] for c in COMMANDS], axis=-1)
        out = self.motion(commands, readings)
        out.update((name, cols[name]) for name in self.layers["transition"].neurons)
        out["commands"] = commands
        return out

    def motion(self, commands: FloatArray, readings: FloatArray) -> dict[str, FloatArray]:
        """Inter, gate and steady motor activities for command activities (B, 9);
        ``motor_target`` (B, 4) is the steady motor output decoded (m, m, m, activity)."""
        cols = dict(zip(COMMANDS, commands.T, strict=True))
        self._run(("inter", "gate", "motor"), cols, readings)
        motor = np.stack([cols[m] for m in MOTOR], axis=-1)
        cols["motor_target"] = np.concatenate(
            [POSITION_ORIGIN + POSITION_SPAN_M * motor[:, :3], motor[:, 3:]], axis=1
        )
        return cols

    def _run(
        self, names: tuple[str, ...], cols: dict[str, FloatArray], readings: FloatArray
    ) -> None:
        """Evaluate the named layers in order; each reads ``cols`` (as updated so far). The
        command layer reads the previous command activities, so those are kept apart."""
        s = dict(zip(READINGS, encode(readings).T, strict=True))
        before = {c: cols[c] for c in COMMANDS}
        for name in names:
            layer = self.layers[name]
            source = {**cols, **s, **(before if name in ("transition", "command") else {})}
            x = np.stack([source[i] for i in layer.inputs], axis=-1)
            act = layer.activity(layer.potentials(x, None, 0.1))
            cols.update(zip(layer.neurons, act.T, strict=True))


def exit_values(holds: bool) -> FloatArray:
    """Detector activities (8,) for which every phase's exit condition holds (or none does)."""
    det = np.zeros(len(DETECTORS))
    for name, value in EXIT_LITERAL:
        det[DETECTORS.index(name)] = float(value == holds)
    return det


def hull_gaps(x: FloatArray, g: FloatArray, o: FloatArray, t: FloatArray, tol: float) -> FloatArray:
    """Distance (B,) (m, max norm) from each x to hull{g, o, t, g + h, o + h, t + h}, exact
    where it exceeds ``tol`` (an upper bound below it).

    Fast path: solve x = g + b (o - g) + c (t - g) + m h z, clamp (b, c, m) into the hull's
    parameter set; the clamped point is in the hull, so its distance to x bounds the gap.
    Where that bound exceeds ``tol`` (outside, or an ill-conditioned triangle) an LP decides.
    """
    basis = np.stack([o - g, t - g, np.broadcast_to(LIFT, g.shape)], axis=-1)
    ok = np.abs(np.linalg.det(basis)) > 1e-12
    coef = np.zeros_like(x)
    coef[ok] = np.linalg.solve(basis[ok], (x - g)[ok][..., None])[..., 0]
    b, c = np.clip(coef[:, 0], 0.0, None), np.clip(coef[:, 1], 0.0, None)
    total = np.maximum(b + c, 1.0)
    b, c, m = b / total, c / total, np.clip(coef[:, 2], 0.0, 1.0)
    witness = g + b[:, None] * (o - g) + c[:, None] * (t - g) + m[:, None] * LIFT
    gaps = np.where(ok, np.abs(x - witness).max(axis=1), np.inf)
    for i in np.flatnonzero(gaps > tol):
        gaps[i] = hull_gap(x[i], task_hull(g[i], o[i], t[i]))
    return gaps


def hull_gap(x: FloatArray, points: FloatArray) -> float:
    """Distance (max norm) from x (3,) to the convex hull of points (n, 3), by an LP."""
    n = len(points)
    cost = np.zeros(n + 1)
    cost[-1] = 1.0
    a_ub = np.zeros((6, n + 1))
    a_ub[:3, :n], a_ub[3:, :n] = points.T, -points.T
    a_ub[:, -1] = -1.0
    b_ub = np.concatenate([x, -x])
    a_eq = np.concatenate([np.ones(n), [0.0]])[None]
    res = linprog(cost, A_ub=a_ub, b_ub=b_ub, A_eq=a_eq, b_eq=[1.0], method="highs")
    assert res.status == 0, res.message
    return float(res.fun)


def task_hull(g: FloatArray, o: FloatArray, t: FloatArray) -> FloatArray:
    """The six points whose hull bounds a motor target: grasper, object, target, and h up."""
    return np.array([g, o, t, g + LIFT, o + LIFT, t + LIFT])


def trajectory_hull_gaps(
    commands: FloatArray, grasper: FloatArray, o: FloatArray, t: FloatArray
) -> FloatArray:
    """Per step i: the signed distance (m; <= 0 inside) of commands[i] from the hull of the
    grasper positions 0..i, the object and the target, each also h higher.

    The hull is rebuilt every step from the previous hull's vertices plus the new grasper
    points (hull vertices of A u B lie in vert(A) u B); qhull's joggle (QJ, ~1e-11 m) copes
    with flat point sets such as a task laid out on one vertical plane.
    """
    kept = np.array([o, t, o + LIFT, t + LIFT], dtype=np.float64)
    out = np.empty(len(commands))
    for i, (c, g) in enumerate(zip(commands, grasper, strict=True)):
        points = np.vstack([kept, g, g + LIFT])
        hull = ConvexHull(points, qhull_options="QJ")
        kept = points[hull.vertices]
        out[i] = np.max(hull.equations[:, :3] @ c + hull.equations[:, 3])
    return out
