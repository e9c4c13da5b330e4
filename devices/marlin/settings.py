"""What the gantry driver is configured with and what it reports: limits, deadlines, results.

``GantryLimits`` defaults are the CR-10 S5's (510 x 510 x 510 mm, X/Y 300 mm/s, Z 5 mm/s,
Marlin's default homing speeds 50/50/4 mm/s); ``MarlinTimeouts`` defaults suit a real board
(Marlin reports busy every 2 s). A command's deadline is what it should take (the planned
motion still ahead of it, or G28's full travel at homing speed) times ``motion_factor``,
plus ``ack_s``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from devices.errors import ConfigurationError

Vec3 = tuple[float, float, float]


@dataclass(frozen=True, slots=True)
class GantryLimits:
    """Workspace (Marlin mm) and per-axis speed limits of the gantry (CR-10 S5 defaults)."""

    lower_mm: Vec3 = (0.0, 0.0, 0.0)
    upper_mm: Vec3 = (510.0, 510.0, 510.0)
    max_feed_mm_s: Vec3 = (300.0, 300.0, 5.0)
    homing_feed_mm_s: Vec3 = (50.0, 50.0, 4.0)

    def __post_init__(self) -> None:
        if any(lo >= hi for lo, hi in zip(self.lower_mm, self.upper_mm, strict=True)):
            raise ConfigurationError(f"workspace {self.lower_mm}..{self.upper_mm} is empty")
        if any(not v > 0 for v in (*self.max_feed_mm_s, *self.homing_feed_mm_s)):
            raise ConfigurationError(
                f"feedrate limits must be positive: {self.max_feed_mm_s}, {self.homing_feed_mm_s}"
            )

    def homing_time_s(self) -> float:
        """G28 from the far corner: each axis its whole travel at its homing speed, in turn."""
        return sum(
            (hi - lo) / v
            for lo, hi, v in zip(self.lower_mm, self.upper_mm, self.homing_feed_mm_s, strict=True)
        )

    def contains(self, p: Vec3, tol: float = 1e-6) -> bool:
        return all(
            lo - tol <= v <= hi + tol
            for v, lo, hi in zip(p, self.lower_mm, self.upper_mm, strict=True)
        )

    def clip(self, p: Vec3) -> Vec3:
        x, y, z = (
            min(max(v, lo), hi) for v, lo, hi in zip(p, self.lower_mm, self.upper_mm, strict=True)
        )
        return (x, y, z)


@dataclass(frozen=True, slots=True)
class MarlinTimeouts:
    ack_s: float = 3.0
    """Margin on every deadline, and the deadline of a retransmission (longer than Marlin's
    2 s busy interval)."""
    motion_factor: float = 1.5
    """Planned motion may take this much longer than distance / feedrate (acceleration)."""
    keepalive_s: float = 5.0
    """``echo:busy`` extends a deadline to this long after it; with ``keepalive_required``,
    a board silent this long during any command is late."""
    keepalive_required: bool = True
    """The board reports busy during long commands (Marlin's HOST_KEEPALIVE_FEATURE, on by
    default). Set False for firmware without it: long commands then wait their deadline."""
    busy_cap_s: float = 30.0
    """Keep-alives and arriving bytes never extend a command past its deadline + this."""
    max_timeouts: int = 2
    """Retransmissions after a passed deadline before ``DeviceTimeout``."""
    banner_s: float = 2.5
    """How long to wait for the reset-on-open banner (boards without DTR reset send none)."""
    banner_quiet_s: float = 0.2
    """After ``start``, the banner is over once the board is quiet this long."""
    max_resends: int = 5


@dataclass(frozen=True, slots=True)
class SentMove:
    x: float
    y: float
    z: float
    feed_mm_min: float
    command: str


@dataclass(frozen=True, slots=True)
class Capabilities:
    firmware: str = ""
    flags: dict[str, bool] = field(default_factory=dict)

    @property
    def emergency_parser(self) -> bool:
        return self.flags.get("EMERGENCY_PARSER", False)
