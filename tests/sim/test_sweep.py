"""Randomised sweeps keep a floor on the success rate (small N: a regression guard)."""

from __future__ import annotations

import pytest

from experiments.sweep import run_sweep
from sim.rig import ForceSensing
from sim.sweep import random_task

N_EPISODES = 12
FLOOR = 11 / 12
"""A 100-task sweep succeeds 100 % (docs/benchmarks.md); one failure in 12 is tolerated."""


@pytest.mark.slow
@pytest.mark.parametrize("sensing", ["contact", "proxy"])
def test_a_random_sweep_succeeds_above_the_floor(sensing: ForceSensing) -> None:
    result = run_sweep(N_EPISODES, seed=11, workers=2, force_sensing=sensing)
    summary = result.summary()
    assert summary["episodes"] == N_EPISODES
    assert result.success_rate >= FLOOR, summary["failures"]
    assert len(summary["failed_seeds"]) == round((1 - result.success_rate) * N_EPISODES)
    assert all(e["task"] == random_task(e["seed"]).to_dict() for e in result.episodes)
