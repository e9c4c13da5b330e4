"""What the gantry driver is configured with and what it reports: limits, deadlines, results.

``GantryLimits`` defaults are the CR-10 S5's (510 x 510 x 510 mm, X/Y 300 mm/s, Z 5 mm/s);
``MarlinTimeouts`` defaults suit a real board (Marlin reports busy every 2 s).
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

    def __post_init__(self) -> None:
        if any(lo >= hi for lo, hi in zip(self.lower_mm, self.upper_mm, strict=True)):
            raise ConfigurationError(f"workspace {self.lower_mm}..{self.upper_mm} is empty")
        if any(not v > 0 for v in self.max_feed_mm_s):
            raise ConfigurationError(f"feedrate limits must be positive: {self.max_feed_mm_s}")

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
    """Deadline for an ordinary command's ``ok`` (longer than Marlin's 2 s busy interval)."""
    long_s: float = 180.0
    """Deadline for G28 / M400 (each ``echo:busy`` also extends it by ``keepalive_s``)."""
    keepalive_s: float = 5.0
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
