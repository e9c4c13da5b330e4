"""Bad experiment input is refused before anything runs, naming the field."""

from __future__ import annotations

from typing import Any

import pytest

from experiments import ExperimentConfig, InvalidExperiment, make_engine
from experiments.errors import EngineUnavailable
from experiments.ray_engine import check_reachable
from harness.server_process import free_port
from sim.sweep import random_task


def _refused(data: dict[str, Any]) -> InvalidExperiment:
    with pytest.raises(InvalidExperiment) as info:
        ExperimentConfig.from_dict(data)
    return info.value


@pytest.mark.parametrize(
    ("data", "field", "words"),
    [
        ({"episodes": -3}, "episodes", "[1, 1000000]"),
        ({"episodes": 0}, "episodes", "[1, 1000000]"),
        ({"episodes": 10**9}, "episodes", "[1, 1000000]"),
        ({"episodes": "ten"}, "episodes", "integer"),
        ({"episodes": 3, "seed": 1.5}, "seed", "integer"),
        ({"episodes": 3, "seed": "7"}, "seed", "integer"),
        ({"episodes": 3, "seed": -1}, "seed", "[0,"),
        ({"episodes": 3, "ranges": {"mass_kg": [0.0, 1.0]}}, "ranges.mass_kg", "supports"),
        ({"episodes": 3, "ranges": {"mass_kg": [0.1, 50]}}, "ranges.mass_kg", "(0.0, 5.0]"),
        ({"episodes": 3, "ranges": {"friction": [0.5, 3]}}, "ranges.friction", "[0.0, 2.0]"),
        ({"episodes": 3, "ranges": {"friction": [1.0, 0.5]}}, "ranges.friction", "low <= high"),
        ({"episodes": 3, "ranges": {"platform_z_m": [-0.9, -0.3]}}, "ranges.platform_z_m", ""),
        (
            {"episodes": 3, "ranges": {"platform_z_m": [-0.1, -0.02]}},
            "ranges.platform_z_m",
            "gantry's reach",
        ),
        ({"episodes": 3, "ranges": {"shapes": ["torus"]}}, "ranges.shapes", "box"),
        ({"episodes": 3, "ranges": {"gravity": [1, 2]}}, "ranges", "unknown"),
        ({"episodes": 3, "max_time_s": 0}, "max_time_s", "(0"),
        ({"episodes": 3, "colour": "red"}, "body", "unknown fields: colour"),
    ],
)
def test_bad_configuration_names_the_field(data: dict[str, Any], field: str, words: str) -> None:
    error = _refused(data)
    assert error.field == field
    assert words in str(error)


def test_every_drawn_task_is_valid_at_the_edges_of_the_accepted_ranges() -> None:
    config = ExperimentConfig.from_dict(
        {
            "episodes": 40,
            "seed": 3,
            "ranges": {"platform_z_m": [-0.49, -0.12], "pedestal_m": [0.0, 0.05],
                       "mass_kg": [0.01, 5.0], "friction": [0.0, 2.0], "shapes": ["sphere"]},
        }
    )  # fmt: skip
    tasks = [random_task(s, config.ranges) for s in config.seeds()]  # each validates
    assert {t.object.shape for t in tasks} == {"sphere"}
    assert config.seeds() == ExperimentConfig.from_dict(config.to_dict()).seeds()


def test_engine_options_are_checked() -> None:
    with pytest.raises(InvalidExperiment, match="engine: must be one of local, ray"):
        make_engine("slurm", 2)
    with pytest.raises(InvalidExperiment, match="workers"):
        make_engine("local", 0)
    with pytest.raises(InvalidExperiment, match="workers"):
        make_engine("ray", 100000)
    with pytest.raises(InvalidExperiment, match="only the ray engine"):
        make_engine("local", 2, "10.0.0.1:6379")


def test_an_unreachable_ray_address_fails_within_the_bound() -> None:
    with pytest.raises(EngineUnavailable, match=r"cannot reach the Ray cluster at 127\.0\.0\.1"):
        check_reachable(f"127.0.0.1:{free_port()}", timeout_s=2.0)
    with pytest.raises(EngineUnavailable, match=r"nosuchhost\.invalid"):
        check_reachable("nosuchhost.invalid:6379", timeout_s=2.0)
    with pytest.raises(InvalidExperiment, match="HOST:PORT"):
        check_reachable("no-port-here")
