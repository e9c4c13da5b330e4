"""Hand-over safety: detectors inside their switching bands, Obj/Tar exclusion, the hull.

The sequencer is driven from detector values set directly (the layers after the detectors
of the shipped weights, ``envelope.Downstream``), so a detector can sit anywhere in the
transition neurons' switching band [0.45, 0.55] for as long as the test likes. Every step
must keep: Obj * Tar = 0, at most two (adjacent) command neurons active, the reported phase
and the earliest active phase never moving back, and the steady motor target inside the
convex hull of grasper, object and target (and those h higher) to within 10 um (the design
bound is 6 um: the gate shunt). A constant detector value must settle to one phase.
"""

from __future__ import annotations

import numpy as np
import pytest

from controllers import GrasperController
from controllers.encoding import HOVER_M, TH2_M, WORKSPACE_LOWER, WORKSPACE_UPPER
from controllers.grasper_design import COMMANDS, DETECTORS, EXIT_LITERAL, PHASES, phase_of
from controllers.scripted import phase_order, run_pick_and_place
from controllers.weights_io import DEFAULT_WEIGHTS, load_layers
from tests.controllers.envelope import (
    Downstream,
    exit_values,
    hull_gaps,
    trajectory_hull_gaps,
)

HULL_TOL_M = 1e-5
SETTLE_STEPS = 4
BAND = np.unique(np.concatenate([np.linspace(0.0, 1.0, 101), np.linspace(0.44, 0.56, 601)]))
"""Detector activities to park at: coarse over 0..1, every 0.2 per mille across the band."""
FloatArray = np.ndarray
PAPER_TASK = ((0.1, -0.2, -0.05), (0.0, 0.0, -0.315), (0.15, 0.15, -0.335))
EDGE_OFFSETS_M = (0.0, 1e-6, -1e-6, 1.5e-6, -1.5e-6, 5e-6, -5e-6, 2e-5, -2e-5, 1e-4, -1e-4)
"""Readout offsets of z: 1 and 1.5 um split the old sequencer (IV re-entered with Tar on)."""


@pytest.fixture(scope="module")
def net() -> Downstream:
    return Downstream(load_layers(DEFAULT_WEIGHTS)[0])


def _readings(n: int, rng: np.random.Generator) -> FloatArray:
    pos = rng.uniform(np.tile(WORKSPACE_LOWER, 3), np.tile(WORKSPACE_UPPER, 3), (n, 9))
    return np.concatenate([pos, np.zeros((n, 3))], axis=1)


def _check_step(prev: FloatArray, out: dict[str, FloatArray], readings: FloatArray) -> None:
    cmd = out["commands"]
    assert np.all(np.minimum(out["Obj"], out["Tar"]) == 0.0), "Obj and Tar both active"
    active = cmd > 0.0
    count = active.sum(axis=1)
    assert count.max() <= 2, "more than two command neurons active"
    first = np.argmax(active, axis=1)
    last = cmd.shape[1] - 1 - np.argmax(active[:, ::-1], axis=1)
    assert np.all((count < 2) | (last == first + 1)), "two non-adjacent phases active"
    before = np.argmax(prev > 0.0, axis=1)
    assert np.all(first >= before), "an earlier phase re-entered"
    assert np.all(phase_of(cmd) >= phase_of(prev)), "the reported phase went back"
    g, o, t = readings[:, :3], readings[:, 3:6], readings[:, 6:9]
    gap = hull_gaps(out["motor_target"][:, :3], g, o, t, HULL_TOL_M)
    assert gap.max() <= HULL_TOL_M, f"motor target {gap.max() * 1e3:.4f} mm outside the hull"


def _one_hot(index: FloatArray) -> FloatArray:
    return np.eye(len(COMMANDS))[index]


@pytest.mark.parametrize("release", ["exit", "stay"])
def test_a_detector_parked_in_its_switching_band_settles_on_one_phase(
    net: Downstream, release: str
) -> None:
    rng = np.random.default_rng(5)
    phase = np.repeat(np.arange(len(PHASES)), len(BAND))
    value = np.tile(BAND, len(PHASES))
    column = np.array([DETECTORS.index(EXIT_LITERAL[k][0]) for k in phase])
    rows = np.arange(len(phase))
    det = np.tile(exit_values(False), (len(phase), 1))
    det[rows, column] = value
    readings = _readings(len(phase), rng)
    prev = _one_hot(phase)
    for step in range(12 + SETTLE_STEPS):
        if step == 12:  # leave the band: the exit condition now clearly holds, or not
            det[rows, column] = exit_values(release == "exit")[column]
        out = net.step(det, prev, readings)
        _check_step(prev, out, readings)
        prev = out["commands"]
        if SETTLE_STEPS <= step < 12 or step == 12 + SETTLE_STEPS - 1:
            assert np.all((prev == 1.0).sum(axis=1) == 1), "no single phase fully on"
            assert np.all((prev == 0.0).sum(axis=1) == len(COMMANDS) - 1), "half-active phase"
    settled = np.argmax(prev, axis=1)
    if release == "exit":
        assert np.array_equal(settled, phase + 1)
    else:
        assert np.all((settled == phase) | (settled == phase + 1))


def test_random_detector_sequences_only_ever_advance(net: Downstream) -> None:
    rng = np.random.default_rng(11)
    n, steps = 3000, 40
    readings = _readings(n, rng)
    prev = _one_hot(rng.integers(0, len(COMMANDS), n))
    start = phase_of(prev)
    for step in range(steps + SETTLE_STEPS):
        kind = rng.integers(0, 3, (n, 1))
        det = np.select(
            [kind == 0, kind == 1],
            [rng.uniform(0.0, 1.0, (n, 8)), rng.uniform(0.4, 0.6, (n, 8))],
            (rng.random((n, 8)) < 0.5) * 1.0,
        )
        if step >= steps:
            det = np.tile(exit_values(False), (n, 1))
        out = net.step(det, prev, readings)
        _check_step(prev, out, readings)
        prev = out["commands"]
    assert np.all((prev == 1.0).sum(axis=1) == 1)
    assert np.all(phase_of(prev) >= start)
    assert (phase_of(prev) == 9).mean() > 0.5, "the random sequences should mostly finish"


def test_obj_and_tar_exclusive_and_targets_in_hull_for_any_command_activity(
    net: Downstream,
) -> None:
    rng = np.random.default_rng(3)
    n = 20000
    dense = rng.uniform(0.0, 1.0, (n, len(COMMANDS)))
    banded = rng.choice(BAND, (n, len(COMMANDS))) * (rng.random((n, len(COMMANDS))) < 0.3)
    pair = np.zeros((n, len(COMMANDS)))
    k = rng.integers(0, len(COMMANDS) - 1, n)
    pair[np.arange(n), k] = rng.choice(BAND, n)
    pair[np.arange(n), k + 1] = rng.choice(BAND, n)
    readings = _readings(3 * n, rng)
    out = net.motion(np.concatenate([dense, banded, pair]), readings)
    assert np.all(np.minimum(out["Obj"], out["Tar"]) == 0.0)
    g, o, t = readings[:, :3], readings[:, 3:6], readings[:, 6:9]
    assert hull_gaps(out["motor_target"][:, :3], g, o, t, HULL_TOL_M).max() <= HULL_TOL_M


def test_clean_phases_command_exactly_the_specified_points(net: Downstream) -> None:
    rng = np.random.default_rng(8)
    readings = _readings(len(COMMANDS), rng)
    target = net.motion(np.eye(len(COMMANDS)), readings)["motor_target"]
    g, o, t = readings[:, :3], readings[:, 3:6], readings[:, 6:9]
    h = np.array([0.0, 0.0, 0.03])
    expected = [o + h, o, o, o + h, t + h, t, t, t + h, g]
    for k, points in enumerate(expected):
        np.testing.assert_allclose(target[k, :3], points[k], atol=1e-12)
    np.testing.assert_array_equal(target[:, 3], [0, 0, 1, 1, 1, 1, 0, 0, 0])


@pytest.mark.parametrize("offset", EDGE_OFFSETS_M)
def test_a_lift_ending_on_the_lift_box_edge_hands_over_once(offset: float) -> None:
    """Regression (sim fig8-iii, fig8-iv): z rises exactly 0.5 mm per control step from the
    object, so the lift lands on the lift box's lower edge z_o + h - th2; a readout offset
    puts the reported z anywhere in lift_away's switching band. Phase IV must hand over to
    V once, Obj and Tar never both active, every command inside the task's hull."""
    ctl = GrasperController.load()
    start, obj, target = PAPER_TASK
    trace = run_pick_and_place(
        ctl, start, obj, target, reading_offset=(0.0, 0.0, offset), keep_activities=True
    )
    z = trace.grasper[:, 2]
    assert np.abs(z - (obj[2] + HOVER_M - TH2_M + offset)).min() < 1e-9, "missed the edge"
    assert phase_order(trace.phases) == list(range(1, 10))
    assert np.all(np.diff(trace.phases) >= 0)
    assert all(min(a["Obj"], a["Tar"]) == 0.0 for a in trace.activities)
    assert all(sum(a[c] > 0.0 for c in COMMANDS) <= 2 for a in trace.activities)
    commands = np.array(trace.commands)[:, :3]
    gaps = trajectory_hull_gaps(commands, trace.grasper, np.array(obj), np.array(target))
    assert gaps.max() < 1e-9
