"""The ``Rig`` protocol: what every rig (simulated, virtual-firmware, hardware) offers.

A rig is the grasper on its gantry seen from the control loop, in the controller's frame:
positions in metres (z below the gantry origin is negative), forces in newtons, pressures
in psig. The loop is ``read -> controller -> send -> advance``; ``advance`` lets one
control period of rig time elapse (a simulated rig integrates its physics, a physical rig
returns at once because its time passes by itself and the caller paces it).

Every rig must leave the grasper safe on ``stop``: gantry stopped, closure muscle vented,
jaw valves held closed.

The clock: ``Observation.t`` counts from ``connect`` and restarts at 0 on ``start_clock``.
A rig kept open across trials (hardware) is connected long before a trial, so every trial
calls ``start_clock`` at its start: its times and its time limit count from there.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, Protocol, runtime_checkable

Vec3 = tuple[float, float, float]
RigKind = Literal["sim", "virtual", "hardware"]


@dataclass(frozen=True, slots=True)
class Workspace:
    """Axis-aligned box the grasper reference point may be commanded into (metres)."""

    lower: Vec3
    upper: Vec3

    def contains(self, p: Vec3, tol: float = 1e-9) -> bool:
        return all(
            lo - tol <= v <= hi + tol for v, lo, hi in zip(p, self.lower, self.upper, strict=True)
        )

    def clip(self, p: Vec3) -> Vec3:
        x, y, z = (min(max(v, lo), hi) for v, lo, hi in zip(p, self.lower, self.upper, strict=True))
        return (x, y, z)


# The CR-10 S5 bed is 510 x 510 mm and Z travels 510 mm. In the controller frame the bed
# centre is x = y = 0 and the gantry origin is at z = 0 with the grasper hanging below it.
DEFAULT_WORKSPACE = Workspace(lower=(-0.255, -0.255, -0.51), upper=(0.255, 0.255, 0.0))

MAX_RADIAL_CONTRACTION_MM = 19.0
"""Measured radial travel of the closure muscle (the design target was 27 mm)."""
MAX_MUSCLE_PRESSURE_PSIG = 12.0
"""The highest muscle pressure a rig is commanded to (the paper's sweep went to 12 psig)."""


@dataclass(frozen=True, slots=True)
class Observation:
    """One reading of the rig, as the controller and the logs see it."""

    t: float
    """Rig time in seconds since the rig's clock started: ``connect`` or ``start_clock``."""
    grasper: Vec3
    """Grasper reference point (centre between the jaws), metres."""
    jaw_forces: Vec3
    """Contact force per jaw, newtons (hardware: the pressure force proxy)."""
    jaw_pressures: Vec3
    """Jaw cavity pressure per jaw, psig."""
    muscle_pressure: float
    """Closure-muscle pressure, psig."""
    radial_contraction_mm: float
    """Radial contraction of the closure muscle, mm (hardware: from the muscle calibration)."""
    object_position: Vec3 | None = None
    """True object centre when the rig can know it (simulation), else ``None``."""
    contact_forces: Vec3 | None = None
    """True contact force per jaw when the rig can know it (simulation), else ``None``."""
    proxy_forces: Vec3 | None = None
    """Pressure force proxy per jaw when the rig computes it beside ``jaw_forces``, else None."""


@dataclass(frozen=True, slots=True)
class Command:
    """Motor command: grasper position (metres) and closure-muscle radial contraction (mm)."""

    x: float
    y: float
    z: float
    radial_contraction_mm: float
    muscle_pressure_psig: float | None = None
    """When set, the muscle pressure itself (psig), clipped to the rig's pressure limits,
    instead of the calibration's pressure for the contraction: a calibration sweep must
    reach pressures beyond the active calibration's range."""

    @property
    def position(self) -> Vec3:
        return (self.x, self.y, self.z)


@dataclass(frozen=True, slots=True)
class RigDescription:
    """What a rig is, available before ``connect``."""

    kind: RigKind
    name: str
    workspace: Workspace = DEFAULT_WORKSPACE
    max_speed_m_s: Vec3 = (0.3, 0.3, 0.005)
    control_period_s: float = 0.1
    realtime: bool = False
    """True when the rig's time is wall-clock time (virtual firmware, hardware)."""
    details: dict[str, str] = field(default_factory=dict)


@runtime_checkable
class Rig(Protocol):
    """The small async protocol every rig implements (ophyd-async style)."""

    @property
    def description(self) -> RigDescription: ...

    @property
    def connected(self) -> bool: ...

    async def connect(self) -> None:
        """Open the rig and bring it to a ready state (homed, jaws prepared)."""

    def start_clock(self) -> None:
        """Restart the rig's clock: the next reads' ``t`` counts from now."""

    async def read(self) -> Observation:
        """Return the current observation."""

    async def send(self, command: Command) -> Command:
        """Apply a command, clipped to the rig's safe limits; return what was actually sent."""

    async def advance(self, dt: float) -> None:
        """Let ``dt`` seconds of rig time elapse (simulation steps; hardware returns at once)."""

    async def stop(self) -> None:
        """Make the rig safe now: gantry stopped, muscle vented, jaw valves held."""

    async def close(self) -> None:
        """Make the rig safe and release its resources. Idempotent."""
