"""Task and object validation: every bad input gets its typed error before anything runs."""

from __future__ import annotations

import pytest

from sim.errors import InvalidObject, InvalidPosition, ObjectDoesNotFit, TaskError, UnknownPreset
from sim.geometry import DEFAULT_RANGE
from sim.objects import FIG8_PRESETS, PRESETS, ObjectSpec, preset
from sim.sweep import random_task
from sim.task import TaskSpec, default_start


def test_paper_task_is_the_default_and_valid() -> None:
    task = TaskSpec()
    task.validate()
    assert task.object == ObjectSpec("box", (0.039, 0.039, 0.0345), 1.0, 0.75)
    assert task.object_position == (0.0, 0.0, -0.315)
    assert task.target_position == (0.15, 0.15, -0.335)
    assert task.platform_z == pytest.approx(-0.335 - 0.0345 / 2)
    assert task.pedestal_height == pytest.approx(0.02)


def test_every_preset_fits_and_fig8_masses_are_the_papers() -> None:
    for spec in PRESETS.values():
        spec.validate()
    masses = sorted(round(PRESETS[name].mass_kg * 1000, 1) for name in FIG8_PRESETS)
    assert masses == [58.0, 62.0, 62.9, 328.0, 497.0, 706.0]


def test_unknown_preset() -> None:
    with pytest.raises(UnknownPreset, match="choose one of"):
        preset("teapot")
    assert issubclass(UnknownPreset, ValueError)


@pytest.mark.parametrize(
    ("overrides", "error", "message"),
    [
        ({"mass_kg": 0.0}, InvalidObject, "mass must be positive"),
        ({"mass_kg": -1.0}, InvalidObject, "mass must be positive"),
        ({"friction": 2.5}, InvalidObject, r"friction must be within \[0, 2\]"),
        ({"friction": -0.1}, InvalidObject, "friction"),
        ({"size": (0.04, 0.0, 0.03)}, InvalidObject, "positive lengths"),
        ({"size": (0.08, 0.08, 0.03)}, ObjectDoesNotFit, "too wide"),
        ({"size": (0.02, 0.02, 0.03)}, ObjectDoesNotFit, "too narrow"),
        ({"size": (0.04, 0.04, 0.06)}, ObjectDoesNotFit, "height"),
        ({"size": (0.04, 0.04, 0.01)}, ObjectDoesNotFit, "height"),
    ],
)
def test_bad_objects(overrides: dict[str, object], error: type[TaskError], message: str) -> None:
    spec = PRESETS["cube"].with_overrides(**overrides)  # type: ignore[arg-type]
    with pytest.raises(error, match=message):
        TaskSpec(object=spec).validate()


def test_round_shapes_need_consistent_sizes() -> None:
    with pytest.raises(InvalidObject, match="diameter, diameter, height"):
        ObjectSpec("cylinder", (0.045, 0.04, 0.03), 0.2).validate()
    with pytest.raises(InvalidObject, match="diameter, diameter, diameter"):
        ObjectSpec("sphere", (0.039, 0.039, 0.03), 0.2).validate()
    with pytest.raises(InvalidObject, match="shape"):
        ObjectSpec("torus", (0.04, 0.04, 0.03), 0.2).validate()  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"object_position": (0.25, 0.0, -0.315)}, "off the bed"),
        ({"target_position": (0.0, -0.3, -0.335)}, "off the bed"),
        ({"object_position": (0.0, 0.0, -0.34)}, "below the platform"),
        ({"target_position": (0.15, 0.15, -0.6)}, "reach"),
        ({"object_position": (0.0, 0.0, 0.0)}, "reach"),
        ({"target_position": (0.03, 0.02, -0.335)}, "pedestal"),
        ({"start_position": (-0.1, -0.1, -0.30)}, "hover height"),
        ({"start_position": (0.4, 0.0, -0.2)}, "workspace"),
        ({"object_position": (float("nan"), 0.0, -0.315)}, "finite"),
    ],
)
def test_bad_positions(fields: dict[str, object], message: str) -> None:
    with pytest.raises(InvalidPosition, match=message):
        TaskSpec(**fields).validate()  # type: ignore[arg-type]


def test_object_resting_on_the_platform_needs_no_pedestal() -> None:
    task = TaskSpec(object_position=(0.0, 0.0, -0.335), start_position=(-0.1, -0.1, -0.3))
    task.validate()
    assert task.pedestal_height == 0.0


def test_from_dict_round_trip_and_errors() -> None:
    task = TaskSpec.from_options(object="fig8-ii", mass_kg=0.5, seed=3, pneumatics=False)
    assert TaskSpec.from_dict(task.to_dict()) == task
    assert TaskSpec.from_dict({"object": "sphere"}).object == PRESETS["sphere"]
    with pytest.raises(TaskError, match="unknown task fields"):
        TaskSpec.from_dict({"colour": "red"})
    with pytest.raises(InvalidObject, match="needs shape"):
        TaskSpec.from_dict({"object": {"shape": "box"}})
    with pytest.raises(InvalidPosition, match="three numbers"):
        TaskSpec.from_dict({"target_position": [0.1, 0.1]})


def test_random_sweep_tasks_are_valid_and_reproducible() -> None:
    tasks = [random_task(seed) for seed in range(200)]
    assert random_task(7) == tasks[7]
    shapes = {t.object.shape for t in tasks}
    assert shapes == {"box", "cylinder", "sphere"}
    masses = [t.object.mass_kg for t in tasks]
    assert min(masses) >= 0.05 and max(masses) <= 1.0
    assert all(
        t.object.inradius_xy * 1000 >= DEFAULT_RANGE.min_inradius_mm
        and t.object.circumradius_xy * 1000 <= DEFAULT_RANGE.max_circumradius_mm
        for t in tasks
    )


def test_default_start_hovers_beside_the_object_and_stays_on_the_bed() -> None:
    assert default_start((0.0, 0.0, -0.315)) == pytest.approx((-0.1, -0.1, -0.285))
    assert default_start((-0.2, 0.1, -0.3)) == pytest.approx((-0.1, 0.0, -0.27))
    task = TaskSpec.from_options(object_position=(-0.2, -0.2, -0.315))
    assert task.start_position == pytest.approx((-0.1, -0.1, -0.285))
    given = TaskSpec.from_options(start_position=(0.1, 0.1, -0.2))
    assert given.start_position == (0.1, 0.1, -0.2)
    assert TaskSpec.from_dict({"object_position": [-0.2, -0.2, -0.315]}) == task
