"""Objects that can be harmed: crushing and plastic dents, from the jaw forces the rig reports."""

from __future__ import annotations

from dataclasses import replace

import pytest

from controllers import GrasperController
from sim.deformation import ObjectHarm
from sim.episode import EpisodeResult, run_episode
from sim.errors import InvalidObject
from sim.objects import PRESETS, ObjectSpec
from sim.rig import SimRig
from sim.task import TaskSpec

DOUGH = ObjectHarm(yield_force_n=8.0, hardening_n_per_mm=4.0)


async def _run(task: TaskSpec, controller: GrasperController) -> tuple[EpisodeResult, SimRig]:
    rig = SimRig(task)
    result = await run_episode(rig, controller, task)
    return result, rig


def test_a_dent_is_zero_without_contact_and_below_yield_and_grows_with_force() -> None:
    harm = replace(DOUGH, indentation_mm=[0.0, 0.0, 0.0])
    harm.update((0.0, 0.0, 0.0))
    harm.update((7.9, 8.0, 3.0))
    assert harm.deformation_mm == 0.0
    depths = []
    for f in (10.0, 14.0, 20.0):
        harm.update((f, 0.0, f / 2))
        depths.append(harm.deformation_mm)
    assert depths == pytest.approx([0.5, 1.5, 3.0])
    assert harm.indentation_mm == pytest.approx([3.0, 0.0, 0.5])
    harm.update((0.0, 0.0, 0.0))
    assert harm.deformation_mm == pytest.approx(3.0), "a plastic dent does not recover"


def test_a_crush_names_the_jaw_and_the_force_and_rigid_objects_never_break() -> None:
    harm = ObjectHarm(crush_force_n=20.0)
    harm.update((19.9, 20.0, 5.0))
    assert harm.crush_reason() is None
    harm.update((12.0, 21.5, 20.5))
    assert harm.crush_reason() == "jaw 2 pressed 21.5 N, above the object's crush force 20 N"
    rigid = ObjectHarm.of(PRESETS["cube"])
    rigid.update((500.0, 500.0, 500.0))
    assert rigid.crush_reason() is None and rigid.deformation_mm == 0.0


@pytest.mark.parametrize(
    ("field", "value"), [("crush_force_n", 0.0), ("yield_force_n", -1.0), ("crush_force_n", 1e9)]
)
def test_bad_harm_parameters_name_the_field(field: str, value: float) -> None:
    spec = replace(PRESETS["cube"], **{field: value})
    with pytest.raises(InvalidObject, match=field):
        spec.validate()


def test_harm_parameters_round_trip_through_the_task_record() -> None:
    task = TaskSpec(object=PRESETS["dough"])
    again = TaskSpec.from_dict(task.to_dict())
    assert again.object == PRESETS["dough"]
    fragile = TaskSpec.from_options(object="cube", crush_force_n=30.0)
    assert TaskSpec.from_dict(fragile.to_dict()).object.crush_force_n == 30.0


@pytest.mark.slow
async def test_squeezing_past_the_crush_force_fails_the_episode_and_leaves_the_rig_safe(
    controller: GrasperController,
) -> None:
    task = TaskSpec(object=replace(PRESETS["cube"], crush_force_n=20.0))
    result, rig = await _run(task, controller)
    try:
        assert not result.success and result.crushed
        assert result.reason is not None
        assert result.reason.startswith("crushed in phase III (close_grasper) after ")
        assert "above the object's crush force 20 N" in result.reason
        assert result.summary()["crushed"] is True
        assert rig.scene.muscle.setpoint == 0.0, "the muscle is vented"
    finally:
        await rig.close()


@pytest.mark.slow
async def test_the_controller_never_sees_the_crush_force(controller: GrasperController) -> None:
    """An unbreakable cube and one that breaks only at 1 kN run bit for bit the same."""
    plain, rig_a = await _run(TaskSpec(), controller)
    tough, rig_b = await _run(TaskSpec(object=replace(PRESETS["cube"], crush_force_n=1000.0)),
                              controller)  # fmt: skip
    await rig_a.close()
    await rig_b.close()
    assert plain.success and tough.success and not tough.crushed
    assert [s.inputs for s in plain.steps] == [s.inputs for s in tough.steps]
    assert [s.motor for s in plain.steps] == [s.motor for s in tough.steps]


@pytest.mark.slow
async def test_a_deformable_object_keeps_a_dent_that_grows_as_the_yield_drops(
    controller: GrasperController,
) -> None:
    dents = []
    for yield_n in (1000.0, 20.0, 8.0):
        obj = ObjectSpec("cylinder", (0.045, 0.045, 0.035), 0.15, 0.75, yield_force_n=yield_n)
        result, rig = await _run(TaskSpec(object=obj), controller)
        await rig.close()
        assert result.success, result.reason
        dents.append(result.deformation_mm)
    assert dents[0] == 0.0
    assert 0.0 < dents[1] < dents[2]
    peak = result.max_jaw_force_n
    assert dents[2] == pytest.approx((peak - 8.0) / 4.0, rel=1e-9)
