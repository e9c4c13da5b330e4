"""Mapping between the Marlin gantry's millimetres and the controller's metres.

The hardware reports millimetres in its own frame (origin at its home corner). The
controller works in metres with the bed centre at x = y = 0 and the gantry origin at
z = 0 (the grasper hangs below it, so task heights are negative). The mapping is
``mm = origin_mm + sign * 1000 * m`` per axis; origin and signs are configurable because
every rig is mounted differently.
"""

from __future__ import annotations

from dataclasses import dataclass

from devices.errors import ConfigurationError

Vec3 = tuple[float, float, float]


@dataclass(frozen=True, slots=True)
class GantryFrame:
    origin_mm: Vec3 = (255.0, 255.0, 510.0)
    """Marlin coordinates (mm) of the controller frame's origin."""
    signs: tuple[int, int, int] = (1, 1, 1)
    """+1 or -1 per axis: direction of the Marlin axis in the controller frame."""

    def __post_init__(self) -> None:
        if any(s not in (1, -1) for s in self.signs):
            raise ConfigurationError(f"axis signs must be +1 or -1, got {self.signs}")

    def to_mm(self, position_m: Vec3) -> Vec3:
        x, y, z = (
            o + s * 1000.0 * v
            for o, s, v in zip(self.origin_mm, self.signs, position_m, strict=True)
        )
        return (x, y, z)

    def to_m(self, position_mm: Vec3) -> Vec3:
        x, y, z = (
            (v - o) / (1000.0 * s)
            for o, s, v in zip(self.origin_mm, self.signs, position_mm, strict=True)
        )
        return (x, y, z)
