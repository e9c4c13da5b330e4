"""Closed-loop episodes: the paper's task end to end, determinism, and how episodes end."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import pytest

from controllers import GrasperController
from devices.rig import Observation
from sim.episode import EpisodeResult, StepRecord, run_episode
from sim.episode_log import write_csv
from sim.objects import FIG8_PRESETS, PRESETS
from sim.rig import SimRig
from sim.task import TaskSpec

PAPER_SIM_TIME_S = 37.1


async def _run(task: TaskSpec, controller: GrasperController, **kwargs: object) -> EpisodeResult:
    rig = SimRig(task)
    try:
        return await run_episode(rig, controller, task, **kwargs)  # type: ignore[arg-type]
    finally:
        await rig.close()


async def test_paper_cube_task_passes_phases_i_to_viii_in_order(
    controller: GrasperController,
) -> None:
    result = await _run(TaskSpec(), controller)
    assert result.success, result.reason
    assert [p.roman for p in result.phases] == ["I", "II", "III", "IV", "V", "VI", "VII",
                                                 "VIII", "IX"]  # fmt: skip
    assert all(
        a.end_s == b.start_s for a, b in zip(result.phases[:-1], result.phases[1:], strict=True)
    )
    assert PAPER_SIM_TIME_S / 1.5 <= result.sim_time_s <= PAPER_SIM_TIME_S * 1.5
    assert result.final_object_position is not None
    fx, fy, fz = result.final_object_position
    assert math.hypot(fx - 0.15, fy - 0.15) < 0.01
    assert fz == pytest.approx(-0.335, abs=0.003)
    assert result.max_jaw_force_n > 15.0
    grip = next(s for s in result.steps if s.phase == 4)
    assert min(grip.jaw_forces) > 15.0, "phase IV starts only once all three jaws grip"
    assert set(result.timing_s) == {"rig", "controller", "records"}


async def test_same_seed_gives_a_bitwise_identical_log(
    controller: GrasperController, tmp_path: Path
) -> None:
    paths = []
    for k, seed in enumerate((3, 3, 4)):
        result = await _run(TaskSpec(seed=seed), controller)
        assert result.success, result.reason
        paths.append(tmp_path / f"run{k}.csv")
        write_csv(result.steps, paths[-1])
    first, again, other = (p.read_bytes() for p in paths)
    assert first == again
    assert first != other


async def test_instantaneous_pneumatics_is_faster(controller: GrasperController) -> None:
    lagged = await _run(TaskSpec(), controller)
    instant = await _run(TaskSpec(pneumatics=False), controller)
    assert instant.success, instant.reason
    assert instant.sim_time_s < lagged.sim_time_s - 5


async def test_timeout_names_the_phase_and_the_distance_left(
    controller: GrasperController,
) -> None:
    rig = SimRig(TaskSpec())
    try:
        result = await run_episode(rig, controller, rig.task, max_time_s=2.0)
        assert not result.success
        assert rig.scene.muscle.setpoint == 0.0, "the runner stops the rig on failure"
        z_now = (await rig.read()).grasper[2]
    finally:
        await rig.close()
    left_cm = 100 * abs(z_now - -0.315)
    assert result.reason == (
        f"timeout in phase II (reach_object) after 2.0 s: grasper {left_cm:.1f} cm from the"
        " object (0.000, 0.000, -0.315) m, most in z (phase II ends within 1.0 cm)"
    )


async def test_a_stalled_grip_names_the_jaw_that_fell_short(
    controller: GrasperController,
) -> None:
    """The 250 g cylinder with seed 4, stopped at 10 s: jaw 3 lags the other two (it grips
    at 10.2 s)."""
    task = TaskSpec.from_options(object="cylinder", mass_kg=0.25, seed=4)
    rig = SimRig(task)
    try:
        result = await run_episode(rig, controller, task, max_time_s=10.0)
        forces = (await rig.read()).jaw_forces
    finally:
        await rig.close()
    assert not result.success and result.phases[-1].roman == "III"
    f1, f2, f3 = forces
    assert f3 < 15.0 < min(f1, f2)
    assert result.reason == (
        f"timeout in phase III (close_grasper) after 10.0 s: jaw 3 at {f3:.1f} N of the 15 N"
        f" grip threshold (jaws 1, 2 at {f1:.1f}, {f2:.1f} N)"
    )


class _Flag:
    def __init__(self) -> None:
        self.value = False

    def is_set(self) -> bool:
        return self.value


async def test_stop_flag_aborts_and_hooks_run_every_step(controller: GrasperController) -> None:
    flag, seen, paced = _Flag(), [], []

    async def on_step(step: StepRecord) -> None:
        seen.append(step.t)
        if step.phase == 3:
            flag.value = True

    async def pace() -> None:
        paced.append(1)

    result = await _run(TaskSpec(), controller, on_step=on_step, pace=pace, stop=flag)
    assert result.reason == "aborted in phase III (close_grasper)"
    assert len(seen) == len(paced) == len(result.steps)


async def test_object_leaving_the_world_fails_the_episode(controller: GrasperController) -> None:
    rig = SimRig(TaskSpec())

    def fling(step: StepRecord) -> None:
        if step.t >= 2.0:
            scene = rig.scene
            scene.client.resetBaseVelocity(scene.object, (0.0, 0.0, 40.0), (0.0, 0.0, 0.0))

    try:
        result = await run_episode(rig, controller, rig.task, on_step=fling)
    finally:
        await rig.close()
    assert not result.success
    assert result.reason is not None
    assert result.reason.startswith("SimulationDiverged: the object left the world")


async def test_nan_in_the_physics_fails_the_episode(controller: GrasperController) -> None:
    rig = SimRig(TaskSpec())

    def poison(step: StepRecord) -> None:
        if step.t >= 1.0:
            scene = rig.scene
            scene.client.resetBaseVelocity(scene.object, (math.nan, 0.0, 0.0), (0.0, 0.0, 0.0))

    try:
        result = await run_episode(rig, controller, rig.task, on_step=poison)
    finally:
        await rig.close()
    assert not result.success
    assert result.reason is not None and result.reason.startswith("SimulationDiverged")


class _BlindRig(SimRig):
    """A rig that cannot see the object, as the hardware."""

    async def read(self) -> Observation:
        return replace(await super().read(), object_position=None)


async def test_a_rig_without_object_knowledge_succeeds_when_done(
    controller: GrasperController,
) -> None:
    task = TaskSpec(pneumatics=False)
    rig = _BlindRig(task)
    try:
        result = await run_episode(rig, controller, task)
    finally:
        await rig.close()
    assert result.success and result.final_object_position is None
    assert result.phases[-1].roman == "IX"


@pytest.mark.slow
@pytest.mark.parametrize("name", FIG8_PRESETS)
async def test_every_fig8_mass_succeeds_in_at_least_one_shape(
    name: str, controller: GrasperController
) -> None:
    mass = PRESETS[name].mass_kg
    shapes = [PRESETS[name], *(PRESETS[s].with_overrides(mass_kg=mass)
                               for s in ("cube", "cylinder", "sphere", "box"))]  # fmt: skip
    reasons = []
    for spec in shapes:
        result = await _run(TaskSpec(object=spec), controller)
        if result.success:
            return
        reasons.append(f"{spec.shape}: {result.reason}")
    pytest.fail(f"{mass * 1000:g} g failed in every shape: {reasons}")
