"""Fixtures of the experiment tests: real episodes, short ones where the outcome is moot."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from experiments import ExperimentConfig, ExperimentStore
from experiments.jobs import jobs_for, run_job


@pytest.fixture(scope="session")
def short_records() -> list[dict[str, Any]]:
    """Four real episodes cut at 2 s of sim time (timeouts), run in this process."""
    config = ExperimentConfig.from_dict({"episodes": 4, "seed": 11, "max_time_s": 2.0})
    return [run_job(job) for job in jobs_for(config)]


@pytest.fixture
def store(tmp_path: Path) -> ExperimentStore:
    return ExperimentStore(tmp_path / "log.sqlite")
