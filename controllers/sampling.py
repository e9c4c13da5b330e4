"""Training and evaluation inputs for every grasper layer, over the whole workspace.

Object and target are drawn anywhere on the 510 x 510 mm bed and at any height of the
510 mm travel; the grasper either anywhere too or near one of the task's reference points
(object, target, lift and retract points) so that every threshold is crossed often.
Forces are uniform on 0..30 N or concentrated near F_grip and F_release. A layer's inputs
are the specified outputs of the layers before it (teacher forcing), so the previous
command activity is a one-hot phase (or none, phase IX).
"""

from __future__ import annotations

from dataclasses import astuple, dataclass

import numpy as np
from numpy.typing import NDArray

from controllers import layer_targets
from controllers.encoding import (
    ENCODABLE_LOWER,
    ENCODABLE_UPPER,
    FORCE_SPAN_N,
    READINGS,
    WORKSPACE_LOWER,
    WORKSPACE_UPPER,
    Thresholds,
    encode,
)
from controllers.errors import ParameterError
from controllers.grasper_design import COMMANDS
from controllers.layer_targets import (
    Columns,
    command_targets,
    detector_targets,
    gate_targets,
    inter_targets,
    motor_targets,
    receptor_targets,
    transition_targets,
)

FloatArray = NDArray[np.float64]


EDGE_M = 0.002
"""Half-width of the band about a distance threshold that training samples densely."""
EDGE_N = 0.3
"""Half-width of the band about a force threshold that training samples densely."""


def _corners(n: int, rng: np.random.Generator, lower: FloatArray, upper: FloatArray) -> FloatArray:
    """Points (n, 3) at the corners of a box, up to 5 % of its size inside them."""
    inset = rng.uniform(0.0, 0.05, (n, 3)) * (upper - lower)
    return np.where(rng.random((n, 3)) < 0.5, lower + inset, upper - inset)


@dataclass(frozen=True)
class Mix:
    """How situations are drawn; the default is the evaluation's distribution.

    ``edge`` is the fraction of the near-reference and near-threshold samples drawn within
    ``EDGE_M`` (``EDGE_N``) of a threshold: training uses it so that every threshold is
    learned from many examples beside it; the held-out figures use 0. ``near`` is the
    fraction of grasper positions drawn near a reference point (the rest anywhere): the
    layers without thresholds (gate, motor) train with 0, where the grasper and object
    positions are independent and their difference is learned fastest. ``corners`` is the
    fraction of situations with grasper, object and target all at corners (of the encodable
    box for the grasper, of the workspace for object and target), the
    largest displacements, where a relay's off state is hardest to keep. ``wide`` is the
    fraction of the grasper positions drawn "anywhere" that are drawn over the whole
    encodable box rather than the workspace (the gate and motor layers train with half).
    """

    edge: float = 0.0
    near: float = 0.7
    corners: float = 0.0
    wide: float = 0.0


def sample_readings(
    n: int, rng: np.random.Generator, th: Thresholds, mix: Mix | None = None
) -> FloatArray:
    """Raw readings (n, 12): positions in metres, forces in newtons, drawn as ``mix`` says."""
    edge, near, corners, wide = astuple(mix if mix is not None else Mix())
    obj = rng.uniform(WORKSPACE_LOWER, WORKSPACE_UPPER, (n, 3))
    tar = rng.uniform(WORKSPACE_LOWER, WORKSPACE_UPPER, (n, 3))
    hover = np.array([0.0, 0.0, th.hover_m])
    refs = np.stack([obj, tar, obj + hover, tar + hover], axis=1)
    ref = refs[np.arange(n), rng.integers(0, 4, n)]
    # Near a reference point: Chebyshev distance uniform on [0, 2 th] for th1 or th2.
    level = np.where(rng.random(n) < 0.5, th.th1_m, th.th2_m)
    dist = np.where(
        rng.random(n) < edge,
        level + rng.uniform(-EDGE_M, EDGE_M, n),
        rng.uniform(0.0, 2.0, n) * level,
    )
    offset = rng.uniform(-1.0, 1.0, (n, 3)) * dist[:, None]
    axis = rng.integers(0, 3, n)
    offset[np.arange(n), axis] = dist * rng.choice([-1.0, 1.0], n)
    close = ref + offset
    anywhere = rng.uniform(WORKSPACE_LOWER, WORKSPACE_UPPER, (n, 3))
    if wide > 0.0:
        box = rng.uniform(ENCODABLE_LOWER, ENCODABLE_UPPER, (n, 3))
        anywhere = np.where(rng.random((n, 1)) < wide, box, anywhere)
    grasper = np.where(rng.random((n, 1)) < near, close, anywhere)
    grasper = np.clip(grasper, ENCODABLE_LOWER, ENCODABLE_UPPER)
    extreme = rng.random((n, 1)) < corners
    # The grasper may stand anywhere in the encodable box, the object and target on the bed.
    grasper = np.where(extreme, _corners(n, rng, ENCODABLE_LOWER, ENCODABLE_UPPER), grasper)
    obj, tar = (
        np.where(extreme, _corners(n, rng, WORKSPACE_LOWER, WORKSPACE_UPPER), p) for p in (obj, tar)
    )
    mode = rng.integers(0, 3, (n, 1))
    light = rng.uniform(0.0, 0.4 * th.release_n, (n, 3))
    # Near the release threshold: three shares of a total within EDGE_N / 3 of it.
    share = rng.dirichlet(np.ones(3), n)
    total = th.release_n + rng.uniform(-EDGE_N, EDGE_N, (n, 1)) / 3
    near_release = np.where(rng.random((n, 1)) < edge, share * total, light)
    grip_band = np.where(rng.random((n, 1)) < edge, EDGE_N, 1.0)
    forces = np.select(
        [mode == 0, mode == 1],
        [
            rng.uniform(0.0, FORCE_SPAN_N, (n, 3)),
            th.grip_n + rng.uniform(-1.0, 1.0, (n, 3)) * grip_band,
        ],
        near_release,
    )
    return np.concatenate([grasper, obj, tar, np.clip(forces, 0.0, None)], axis=1)


COMMAND_STATES = 2 * len(COMMANDS) - 1
"""State k < 9: phase k + 1 alone; state 9 + j: the hand-over of phase j + 1 to j + 2."""


def command_states(state: NDArray[np.int64]) -> Columns:
    """Command activities for sampled states 0..16 (see ``COMMAND_STATES``)."""
    n = len(COMMANDS)
    single = state < n
    first = np.where(single, state, state - n)
    return {c: ((first == k) | (~single & (first + 1 == k))) * 1.0 for k, c in enumerate(COMMANDS)}


def sample_command_states(n: int, rng: np.random.Generator) -> Columns:
    return command_states(rng.integers(0, COMMAND_STATES, n))


def layer_columns(
    n: int, rng: np.random.Generator, th: Thresholds, mix: Mix | None = None
) -> Columns:
    """Every layer's specified activities for n sampled situations, by neuron name."""
    readings = sample_readings(n, rng, th, mix)
    cols: Columns = {name: readings[:, i] for i, name in enumerate(READINGS)}
    prev = sample_command_states(n, rng)
    cols.update(receptor_targets(cols, th))
    cols.update(detector_targets(cols))
    done = transition_targets({**cols, **prev})
    now = command_targets({**prev, **done})
    cols.update(done)
    cols.update({f"{p}@prev": v for p, v in prev.items()})
    cols.update(now)
    cols.update(inter_targets(now))
    cols.update(gate_targets(cols))
    cols.update(motor_targets(cols, th))
    for targets in layer_targets.ADDED_TARGETS:
        cols.update(targets(cols, th))
    return cols


def layer_arrays(
    layer_inputs: tuple[str, ...], layer_neurons: tuple[str, ...], name: str, cols: Columns
) -> tuple[FloatArray, FloatArray]:
    """(inputs (n, m), labels (n, k)) of one layer; sensor inputs as currents s."""
    # The sequencer reads its own previous activity: teacher-forced with the sampled phase.
    sequencer = name in ("transition", "command")
    lookup = {c: cols[f"{c}@prev"] for c in COMMANDS} if sequencer else {}
    # A neuron reading its own previous activity (an added latch) is fed ``<name>@prev``.
    lookup |= {c: cols[f"{c}@prev"] for c in layer_neurons if f"{c}@prev" in cols}
    s = encode(np.stack([cols[r] for r in READINGS], axis=-1))
    for i, r in enumerate(READINGS):
        lookup[r] = s[:, i]
    missing = [c for c in (*layer_inputs, *layer_neurons) if c not in lookup and c not in cols]
    if missing:
        raise ParameterError(
            f"layer {name}: no specification for {', '.join(missing)}; add a target "
            "function to controllers.layer_targets.ADDED_TARGETS"
        )
    x = np.stack([lookup[i] if i in lookup else cols[i] for i in layer_inputs], axis=-1)
    y = np.stack([cols[o] for o in layer_neurons], axis=-1)
    return x, y
