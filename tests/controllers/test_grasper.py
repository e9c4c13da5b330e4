"""GrasperController: a scripted pick-and-place, the step propagation, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from controllers import ControllerInput, GrasperController, ObservationError, ParameterError
from controllers.batched import BatchedGrasperController
from controllers.evaluation import run_layers
from controllers.grasper_design import COMMANDS, INTER, gate_names
from controllers.sampling import command_states
from controllers.scripted import phase_order, run_pick_and_place
from controllers.weights_io import DEFAULT_WEIGHTS, load_layers
from tests.controllers.envelope import trajectory_hull_gaps

PAPER_TASK = ((0.1, -0.2, -0.05), (0.0, 0.0, -0.315), (0.15, 0.15, -0.335))
TASKS = [
    PAPER_TASK,
    ((-0.2, 0.2, -0.4), (0.24, -0.24, -0.49), (-0.25, 0.25, -0.02)),
    ((0.0, 0.0, -0.2), (-0.1, 0.05, -0.2), (-0.09, 0.05, -0.3)),
]


@pytest.fixture(scope="module")
def ctl() -> GrasperController:
    return GrasperController.load()


@pytest.mark.parametrize("task", TASKS)
def test_scripted_pick_and_place_runs_phases_in_order(
    ctl: GrasperController, task: tuple[tuple[float, float, float], ...]
) -> None:
    start, obj, target = task
    trace = run_pick_and_place(ctl, start, obj, target)
    assert phase_order(trace.phases) == list(range(1, 10))
    phases = np.array(trace.phases)
    grasper = trace.grasper
    cmds = np.array(trace.commands)
    # The commands never leave the hull of where the grasper was, the object and the target.
    gaps = trajectory_hull_gaps(cmds[:, :3], grasper, np.array(obj), np.array(target))
    assert gaps.max() < 1e-9
    # Phases I-II bring the grasper to the object; phases V-VI to the target.
    reach = np.flatnonzero(phases == 3)[0]
    assert np.abs(grasper[reach] - obj).max() < 0.01
    release = np.flatnonzero(phases == 7)[0]
    assert np.abs(grasper[release] - target).max() < 0.01
    # The commands point at the object, then at the target (positions and the lift h).
    first = cmds[0, :3]
    assert np.abs(first - start).max() < np.abs(np.array(start) - obj).max()
    hover = np.array([0.0, 0.0, 0.03])
    for phase, goal in ((1, obj + hover), (2, obj), (5, target + hover), (6, target)):
        last = cmds[np.flatnonzero(phases == phase)[-1], :3]
        first_cmd = cmds[np.flatnonzero(phases == phase)[0], :3]
        assert np.abs(last - goal).max() <= np.abs(first_cmd - goal).max() + 1e-9
    # The jaw closes for III-VI and opens for VII.
    assert cmds[np.flatnonzero(phases == 4)[0], 3] > 10.0
    assert cmds[np.flatnonzero(phases == 8)[-1], 3] < 5.0
    assert max(trace.forces) > 15.0 and trace.forces[-1] == 0.0


def test_done_holds_position_until_reset(ctl: GrasperController) -> None:
    start, obj, target = PAPER_TASK
    trace = run_pick_and_place(ctl, start, obj, target)
    g = trace.grasper[-1]
    for far in (g, np.array(obj), np.array([0.2, -0.2, -0.1])):  # even at the object: done
        for _ in range(20):
            cmd = ctl.step([*far, *obj, *target, 0.0, 0.0, 0.0])
            assert ctl.phase == 9 and ctl.phase_name == "done"
        assert np.abs(np.array([cmd.x_c, cmd.y_c, cmd.z_c]) - far).max() < 1e-3
    assert ctl.activities["done"] == 1.0
    ctl.reset()
    assert ctl.phase == 1 and ctl.phase_name == "move_to_object"
    ctl.reset(9)
    assert ctl.phase == 9


def test_grip_force_held_at_threshold_never_loses_the_sequence(ctl: GrasperController) -> None:
    obj = np.array([0.05, -0.05, -0.3])
    target = np.array([-0.1, 0.1, -0.3])
    for force in np.linspace(14.7, 15.3, 61):
        ctl.reset()
        ctl.step([*obj, *obj, *target, 0, 0, 0])  # at the object: I -> II -> ...
        for _ in range(3):
            ctl.step([*obj, *obj, *target, 0, 0, 0])
        assert ctl.phase == 3
        for _ in range(15):
            ctl.step([*obj, *obj, *target, force, force, force])
            assert ctl.phase in (3, 4)
        ctl.step([*obj, *obj, *target, 20.0, 20.0, 20.0])
        assert ctl.phase == 4


def test_grasper_parked_at_the_near_threshold_never_loses_the_sequence(
    ctl: GrasperController,
) -> None:
    obj = np.array([0.05, -0.05, -0.3])
    target = np.array([-0.1, 0.1, -0.3])
    for dz in np.linspace(0.0095, 0.0105, 41):
        g = obj + np.array([0.0, 0.0, dz])
        ctl.reset(2)
        for _ in range(15):
            ctl.step([*g, *obj, *target, 0, 0, 0])
            assert ctl.phase in (2, 3)
        ctl.step([*obj, *obj, *target, 0, 0, 0])
        assert ctl.phase == 3


def test_compiled_step_matches_layer_by_layer_reference(ctl: GrasperController) -> None:
    layers, _ = load_layers(DEFAULT_WEIGHTS)
    rng = np.random.default_rng(4)
    for phase in range(1, 10):
        readings = np.concatenate(
            [rng.uniform([-0.25, -0.25, -0.5] * 3, [0.25, 0.25, 0.0] * 3), rng.uniform(0, 30, 3)]
        )
        ctl.reset(phase)
        ctl.step(readings)
        ref = run_layers(layers[:-1], readings[None, :], command_states(np.array([phase - 1])))
        acts = ctl.activities
        for name, value in ref.items():
            if name in acts:
                assert acts[name] == pytest.approx(float(value[0]), abs=1e-9), name


def test_activities_name_every_neuron_in_layer_order(ctl: GrasperController) -> None:
    ctl.reset()
    ctl.step(ControllerInput((0.0, 0.0, -0.1), (0.0, 0.0, -0.3), (0.1, 0.1, -0.3), (0, 0, 0)))
    acts = ctl.activities
    names = list(acts)
    assert len(names) == 32 + 8 + 9 + 8 + 8 + 24 + 4
    assert names[32:40] == [
        "obj_far",
        "obj_away",
        "lift_away",
        "tar_far",
        "tar_away",
        "ret_away",
        "grip",
        "free",
    ]
    assert names[40:49] == list(COMMANDS)
    assert names[57:65] == list(INTER) and names[65:89] == gate_names()
    assert names[-4:] == ["x_c", "y_c", "z_c", "Jaw_c"]
    assert all(0.0 <= v <= 1.0 for v in acts.values())
    assert len(ctl.weights_sha256) == 64


def test_batched_controllers_match_single(ctl: GrasperController) -> None:
    rng = np.random.default_rng(7)
    batch = BatchedGrasperController.load(16)
    obs = np.concatenate(
        [
            rng.uniform([-0.25, -0.25, -0.5] * 3, [0.25, 0.25, 0.0] * 3, (16, 9)),
            rng.uniform(0, 30, (16, 3)),
        ],
        axis=1,
    )
    obs[:4, :3] = obs[:4, 3:6]  # some at the object
    for _ in range(5):
        out = batch.step(obs)
    for i in range(16):
        ctl.reset()
        for _ in range(5):
            cmd = ctl.step(obs[i])
        np.testing.assert_allclose(out[i], [cmd.x_c, cmd.y_c, cmd.z_c, cmd.jaw_c], atol=1e-5)
        assert batch.phases[i] == ctl.phase


@pytest.mark.parametrize(
    ("bad", "message"),
    [
        ([0.0] * 11, "12 values"),
        (np.zeros((1, 12)), "shape"),
        ([0.0] * 9 + [float("nan"), 0.0, 0.0], "NaN or infinite values \\(in F1\\)"),
        ([float("inf")] + [0.0] * 11, "x_g"),
        (["0.1"] * 12, "12 numbers"),
        ([0.0, 0.0, 0.5] + [0.0] * 9, "encodable box"),
        ([0.0, 0.0, -100.0] + [0.0] * 9, "z_g"),
        (42, "sequence"),
    ],
)
def test_bad_observations_raise_and_leave_state(
    ctl: GrasperController, bad: object, message: str
) -> None:
    ctl.reset()
    good = [0.0, 0.0, -0.1, 0.0, 0.0, -0.3, 0.1, 0.1, -0.3, 0.0, 0.0, 0.0]
    ctl.step(good)
    before = ctl.activities
    with pytest.raises(ObservationError, match=message):
        ctl.step(bad)  # type: ignore[arg-type]
    assert ctl.activities == before


def test_commands_stay_finite_for_extreme_valid_readings(ctl: GrasperController) -> None:
    rng = np.random.default_rng(3)
    ctl.reset()
    for _ in range(300):
        pos = rng.uniform([-0.3, -0.3, -0.55] * 3, [0.3, 0.3, 0.05] * 3)
        forces = rng.choice([0.0, 1e-9, 15.0, 1e6, -5.0], 3)
        cmd = ctl.step(np.concatenate([pos, forces]))
        assert np.isfinite([cmd.x_c, cmd.y_c, cmd.z_c, cmd.jaw_c]).all()
        assert 0.0 <= cmd.jaw_c <= 19.0


def test_bad_arguments_raise_typed_errors(ctl: GrasperController) -> None:
    with pytest.raises(ParameterError, match=r"phase must be 1\.\.9"):
        ctl.reset(10)
    with pytest.raises(ParameterError, match="batch size"):
        BatchedGrasperController.load(0)
    batch = BatchedGrasperController.load(2)
    with pytest.raises(ObservationError, match=r"shape \(2, 12\)"):
        batch.step(np.zeros((3, 12)))
    bad = np.zeros((2, 12))
    bad[1, 10] = np.nan
    with pytest.raises(ObservationError, match="F2"):
        batch.step(bad)
