"""Sensor noise and dropouts injected into a rig's observations, for robustness sweeps.

``NoisyRig(rig, SensorNoise(position_mm=1, force_n=0.5, dropout=0.1), seed=7)`` is a rig
whose ``read()`` returns the wrapped rig's observation with the readings the controller
takes from the rig perturbed: the grasper position gets Gaussian noise of standard
deviation ``position_mm`` per axis, every jaw force Gaussian noise of ``force_n`` (not
clipped: a reading may go slightly negative, as a zeroed load cell's does), and each of
these six readings is independently dropped with probability ``dropout``, holding the last
value it delivered (on the first read a reading is always delivered). Transient
disturbances are a separate, optional kind: with ``spike > 0`` each of the six readings
independently carries, with probability ``spike`` per read, an outlier of ``spike_mm``
(position) or ``spike_n`` (force) of random sign on top of the noisy reading, for that read
only (a held reading repeats the last value without its outlier). Everything else of
the observation (time, pressures, the true object position and contact forces the
episode's success is judged on) passes through unchanged, as do commands and the rest of
the rig protocol. The draws come from ``numpy.random.default_rng(seed)``, one set per
read, so a sweep with seeded rigs is reproducible; with ``SensorNoise()`` (all zero) the
wrapper returns the wrapped observation object itself, so an episode is bit for bit the
plain one.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace

import numpy as np

from devices.rig import Command, Observation, Rig, RigDescription
from sim.errors import TaskError


@dataclass(frozen=True, slots=True)
class SensorNoise:
    """Noise levels: position (mm, per axis), jaw force (N, per jaw), dropout probability,
    and transient outliers: their probability per reading and read, and their sizes."""

    position_mm: float = 0.0
    force_n: float = 0.0
    dropout: float = 0.0
    spike: float = 0.0
    spike_mm: float = 0.0
    spike_n: float = 0.0

    def __post_init__(self) -> None:
        for name in ("position_mm", "force_n", "spike_mm", "spike_n"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise TaskError(f"sensor noise {name} must be a finite value >= 0, got {value}")
        for name in ("dropout", "spike"):
            if not 0.0 <= getattr(self, name) < 1.0:
                raise TaskError(f"sensor {name} must be in [0, 1), got {getattr(self, name)}")

    @property
    def silent(self) -> bool:
        spikes = self.spike > 0.0 and (self.spike_mm > 0.0 or self.spike_n > 0.0)
        return (
            self.position_mm == 0.0 and self.force_n == 0.0 and self.dropout == 0.0 and not spikes
        )

    def to_dict(self) -> dict[str, float]:
        return asdict(self)


class NoisyRig:
    """A ``Rig`` that perturbs the wrapped rig's grasper and jaw-force readings."""

    def __init__(self, rig: Rig, noise: SensorNoise, seed: int) -> None:
        self.inner = rig
        self.noise = noise
        self._rng = np.random.default_rng(seed)
        self._held: np.ndarray | None = None

    @property
    def description(self) -> RigDescription:
        return self.inner.description

    @property
    def connected(self) -> bool:
        return self.inner.connected

    async def connect(self) -> None:
        await self.inner.connect()

    def start_clock(self) -> None:
        self.inner.start_clock()

    async def read(self) -> Observation:
        obs = await self.inner.read()
        if self.noise.silent:
            return obs
        return self.perturb(obs)

    def perturb(self, obs: Observation) -> Observation:
        """The observation as the noisy sensors report it (advances the random stream)."""
        n = self.noise
        true = np.array([*obs.grasper, *obs.jaw_forces], dtype=np.float64)
        sigma = np.array([n.position_mm / 1000.0] * 3 + [n.force_n] * 3)
        reading = true + self._rng.normal(0.0, 1.0, 6) * sigma
        dropped = self._rng.random(6) < n.dropout
        if self._held is not None:
            reading = np.where(dropped, self._held, reading)
        self._held = reading
        if n.spike > 0.0:
            size = np.array([n.spike_mm / 1000.0] * 3 + [n.spike_n] * 3)
            sign = np.where(self._rng.random(6) < 0.5, -1.0, 1.0)
            reading = reading + (self._rng.random(6) < n.spike) * sign * size
        g, f = reading[:3].tolist(), reading[3:].tolist()
        return replace(obs, grasper=(g[0], g[1], g[2]), jaw_forces=(f[0], f[1], f[2]))

    async def send(self, command: Command) -> Command:
        return await self.inner.send(command)

    async def advance(self, dt: float) -> None:
        await self.inner.advance(dt)

    async def stop(self) -> None:
        await self.inner.stop()

    async def close(self) -> None:
        await self.inner.close()
