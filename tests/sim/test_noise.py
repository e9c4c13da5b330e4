"""Injected sensor noise: the wrapper's statistics are the ones asked for, it is seeded,
and with zero noise an episode is bit for bit the plain one."""

from __future__ import annotations

import numpy as np
import pytest

from controllers import GrasperController
from devices.rig import Observation
from sim.episode import EpisodeResult, run_episode
from sim.noise import NoisyRig, SensorNoise
from sim.rig import SimRig
from sim.task import TaskSpec


async def _reads(noise: SensorNoise, seed: int) -> tuple[Observation, list[Observation]]:
    """The true observation of a resting rig and 4000 noisy reads of it."""
    rig = NoisyRig(SimRig(TaskSpec()), noise, seed)
    try:
        await rig.connect()
        return await rig.inner.read(), [await rig.read() for _ in range(4000)]
    finally:
        await rig.close()


def _sensed(obs: Observation) -> np.ndarray:
    return np.array([*obs.grasper, *obs.jaw_forces])


async def test_noise_and_dropouts_have_the_requested_statistics() -> None:
    true, reads = await _reads(SensorNoise(position_mm=2.0, force_n=0.5, dropout=0.25), 11)
    got = np.array([_sensed(o) for o in reads])
    err = got - _sensed(true)
    # A held reading repeats the previous one exactly; the fresh ones carry the noise.
    held = np.vstack([np.zeros((1, 6), bool), np.diff(got, axis=0) == 0.0])
    assert held.mean() == pytest.approx(0.25, abs=0.02)
    fresh = ~held
    for k, sigma in enumerate([0.002] * 3 + [0.5] * 3):
        e = err[fresh[:, k], k]
        assert e.std() == pytest.approx(sigma, rel=0.06), k
        assert abs(e.mean()) < 4 * sigma / np.sqrt(len(e)), k
    # The rest of the observation passes through; the true object position is untouched.
    assert all(o.object_position == true.object_position for o in reads)
    assert all(o.jaw_pressures == true.jaw_pressures for o in reads)


async def test_spikes_are_one_read_outliers_of_the_given_size() -> None:
    noise = SensorNoise(dropout=0.2, spike=0.1, spike_mm=20.0, spike_n=30.0)
    true, reads = await _reads(noise, 4)
    err = np.array([_sensed(o) for o in reads]) - _sensed(true)
    size = np.array([0.02] * 3 + [30.0] * 3)
    hit = np.abs(err) > 0
    # No Gaussian noise: every reading is exact or off by exactly one spike, of either sign.
    assert np.allclose(np.abs(err[hit]), np.broadcast_to(size, err.shape)[hit])
    assert hit.mean() == pytest.approx(0.1, abs=0.015)
    assert (err[hit] > 0).mean() == pytest.approx(0.5, abs=0.05)
    # A spike lasts one read: held readings repeat the value without it, so a spike is
    # followed by another only as often as spikes come independently.
    again = hit[1:] & hit[:-1]
    assert again.mean() == pytest.approx(0.01, abs=0.006)


def test_bad_noise_levels_are_refused() -> None:
    with pytest.raises(ValueError, match="position_mm must be a finite value >= 0"):
        SensorNoise(position_mm=-1.0)
    with pytest.raises(ValueError, match="dropout must be in"):
        SensorNoise(dropout=1.0)
    with pytest.raises(ValueError, match="spike must be in"):
        SensorNoise(spike=1.5)
    with pytest.raises(ValueError, match="spike_n must be a finite value >= 0"):
        SensorNoise(spike=0.1, spike_n=float("nan"))
    assert SensorNoise(spike=0.5).silent  # outliers of size zero change nothing


async def _episode(noise: SensorNoise | None, seed: int = 5) -> EpisodeResult:
    task = TaskSpec(seed=3)
    plain = SimRig(task)
    rig = plain if noise is None else NoisyRig(plain, noise, seed)
    try:
        return await run_episode(rig, GrasperController.load(), task, max_time_s=6.0)
    finally:
        await rig.close()


async def test_zero_noise_is_the_plain_episode_and_noise_is_seeded() -> None:
    plain = await _episode(None)
    silent = await _episode(SensorNoise())
    assert silent.steps == plain.steps
    level = SensorNoise(position_mm=1.0, force_n=0.2, dropout=0.1)
    noisy, again, other = [await _episode(level, s) for s in (5, 5, 6)]
    assert noisy.steps == again.steps
    assert noisy.steps != plain.steps and noisy.steps != other.steps
    assert noisy.steps[3].inputs[:3] != plain.steps[3].inputs[:3]
