"""An experiment's grasp settings: every mode of the controllers' own list, clear errors for
bad values, the controller's sha256 pinned and checked, crush forces drawn per episode."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest

from controllers.grasp_modes import GRASP_MODES
from controllers.versions import DEFAULT_VERSION
from controllers.weights_io import DEFAULT_WEIGHTS, sha256_of
from experiments import ExperimentConfig, InvalidExperiment
from experiments.errors import WorkerMismatch
from experiments.grasp_settings import GraspSettings
from experiments.jobs import jobs_for, run_job
from sim.sweep import holdable_mass_kg, random_task
from tests.controllers import broken_versions


def _refused(data: dict[str, Any]) -> InvalidExperiment:
    with pytest.raises(InvalidExperiment) as info:
        ExperimentConfig.from_dict({"episodes": 3, **data})
    return info.value


@pytest.mark.parametrize("name", GRASP_MODES)
def test_every_mode_of_the_controllers_list_is_accepted_by_name(name: str) -> None:
    config = ExperimentConfig.from_dict({"episodes": 2, "grasp_mode": name})
    assert config.grasp.mode.name == name
    assert ExperimentConfig.from_dict(config.to_dict()) == config


def test_settings_round_trip_and_old_configurations_read_as_defaults() -> None:
    data = {
        "episodes": 2,
        "grasp_mode": {"name": "force-inhibit", "inhibit_gain": 1.5},
        "force_sensing": "proxy",
        "crush_force_n": [5, 20],
        "yield_force_n": 8,
    }
    config = ExperimentConfig.from_dict(data)
    assert config.grasp.mode.inhibit_gain == 1.5
    assert config.to_dict()["grasp_mode"] == {"name": "force-inhibit", "inhibit_gain": 1.5}
    assert config.to_dict()["crush_force_n"] == [5.0, 20.0]
    assert ExperimentConfig.from_dict(config.to_dict()) == config
    old = ExperimentConfig.from_dict({"episodes": 2, "seed": 1, "max_time_s": 9.0})
    assert old.grasp == GraspSettings()
    assert old.to_dict()["controller"] == {"name": DEFAULT_VERSION, "sha256": None}


@pytest.mark.parametrize(
    ("data", "field", "words"),
    [
        ({"grasp_mode": "squeeze"}, "grasp_mode", f"one of {', '.join(GRASP_MODES)}"),
        ({"grasp_mode": {"name": "force-inhibit", "inhibit_gain": 99}}, "grasp_mode", "gain"),
        (
            {"grasp_mode": {"name": "force-cap", "closing_speed_mm_s": "fast"}},
            "grasp_mode.closing_speed_mm_s",
            "number",
        ),
        ({"grasp_mode": {"name": "original", "grip": 3}}, "grasp_mode", "unknown parameters grip"),
        ({"grasp_mode": 7}, "grasp_mode", "mode name"),
        ({"force_sensing": "optical"}, "force_sensing", "contact, proxy"),
        ({"controller": ""}, "controller", "version name"),
        ({"controller": {"name": "grasper", "sha256": "abc"}}, "controller.sha256", "64 hex"),
        ({"crush_force_n": [20, 5]}, "crush_force_n", "low <= high"),
        ({"crush_force_n": [0, 5]}, "crush_force_n", "(0, 1000]"),
        ({"crush_force_n": [1, 2, 3]}, "crush_force_n", "[low, high]"),
        ({"crush_force_n": "soft"}, "crush_force_n", "[low, high]"),
        ({"yield_force_n": -1}, "yield_force_n", "(0, 1000]"),
        ({"yield_force_n": True}, "yield_force_n", "number"),
    ],
)
def test_bad_grasp_settings_name_the_field(data: dict[str, Any], field: str, words: str) -> None:
    error = _refused(data)
    assert error.field == field
    assert words in str(error)


def test_the_controller_is_resolved_and_its_sha256_pinned_and_checked(tmp_path: Path) -> None:
    pinned = GraspSettings().pinned()
    assert pinned.controller_sha256 == sha256_of(DEFAULT_WEIGHTS)
    assert pinned.pinned() == pinned
    with pytest.raises(InvalidExperiment, match="controller: no controller version named 'nope'"):
        GraspSettings(controller="nope").pinned()
    changed = replace(pinned, controller_sha256="0" * 64)
    with pytest.raises(
        InvalidExperiment, match=r"now have sha256 \w+, the experiment was made with 0000"
    ):
        changed.pinned()
    with pytest.raises(InvalidExperiment, match=r"controller: .*missing\.npz does not exist"):
        GraspSettings(controller=str(tmp_path / "missing.npz")).pinned()
    # Weights that fail their checksum or their specification check are refused up front.
    paths = broken_versions.install(tmp_path / "mine")
    for name, message in broken_versions.REFUSALS.items():
        with pytest.raises(InvalidExperiment, match=f"controller: .*{message}"):
            GraspSettings(controller=str(paths[name])).pinned()
    assert GraspSettings(controller=str(paths["lab-copy"])).pinned().controller_sha256


def test_crush_forces_are_drawn_per_task_with_a_mass_friction_can_hold() -> None:
    config = ExperimentConfig.from_dict({"episodes": 50, "seed": 2, "crush_force_n": [5, 20]})
    assert config.grasp.harm == ((5.0, 20.0), None)
    tasks = [(random_task(s, harm=config.grasp.harm), random_task(s)) for s in config.seeds()]
    crushes = [fragile.object.crush_force_n for fragile, _ in tasks]
    assert all(c is not None and 5.0 <= c <= 20.0 for c in crushes) and len(set(crushes)) == 50
    for fragile, plain in tasks:
        obj = fragile.object
        assert obj.crush_force_n is not None
        assert obj.mass_kg <= max(0.05, holdable_mass_kg(obj.crush_force_n, obj.friction)) + 1e-9
        assert (obj.shape, obj.size, obj.friction) == (plain.object.shape, plain.object.size,
                                                       plain.object.friction)  # fmt: skip
        assert fragile.object_position == plain.object_position
    fixed = ExperimentConfig.from_dict({"episodes": 1, "crush_force_n": 12, "yield_force_n": 8})
    assert fixed.grasp.harm == (12.0, 8.0)


def test_a_worker_with_other_weights_refuses_to_record_the_episode() -> None:
    config = ExperimentConfig.from_dict({"episodes": 1, "seed": 1, "max_time_s": 1.0})
    job = jobs_for(config)[0]
    other = replace(job, grasp=replace(job.grasp, controller_sha256="f" * 64))
    with pytest.raises(WorkerMismatch, match=r"has sha256 \w+, the experiment's is ffff"):
        run_job(other)
    assert run_job(job)["controller_sha256"] == sha256_of(DEFAULT_WEIGHTS)
