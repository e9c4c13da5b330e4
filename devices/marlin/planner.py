"""The virtual gantry's motion planner: straight segments at feedrate-limited constant speed.

Marlin's own planner adds acceleration ramps; constant speed keeps the virtual firmware's
timing simple to reason about (a move of d mm at v mm/s takes d / v seconds) while moves
still take believable, feedrate-limited time. Positions are Marlin millimetres.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

Vec3 = tuple[float, float, float]


@dataclass(frozen=True, slots=True)
class Segment:
    start: Vec3
    end: Vec3
    t0: float
    duration: float

    @property
    def t1(self) -> float:
        return self.t0 + self.duration

    def at(self, t: float) -> Vec3:
        if self.duration <= 0 or t >= self.t1:
            return self.end
        f = max(0.0, (t - self.t0) / self.duration)
        x, y, z = (a + f * (b - a) for a, b in zip(self.start, self.end, strict=True))
        return (x, y, z)


def limited_speed(start: Vec3, end: Vec3, speed: float, max_axis_speed: Vec3) -> float:
    """The path speed (mm/s) after clipping so that no axis exceeds its own limit."""
    delta = [abs(b - a) for a, b in zip(start, end, strict=True)]
    dist = math.sqrt(sum(d * d for d in delta))
    for d, vmax in zip(delta, max_axis_speed, strict=True):
        if d > 1e-12:
            speed = min(speed, vmax * dist / d)
    return speed


class Planner:
    def __init__(self, position: Vec3, *, blocks: int = 16) -> None:
        self.blocks = blocks
        self._segments: deque[Segment] = deque()
        self._rest = position

    def position(self, now: float) -> Vec3:
        """Where the carriage physically is at ``now``."""
        self._retire(now)
        return self._segments[0].at(now) if self._segments else self._rest

    def free_blocks(self, now: float) -> int:
        self._retire(now)
        return self.blocks - len(self._segments)

    def empty(self, now: float) -> bool:
        self._retire(now)
        return not self._segments

    def next_event(self, now: float) -> float | None:
        self._retire(now)
        return self._segments[0].t1 if self._segments else None

    def add(self, end: Vec3, speed_mm_s: float, max_axis_speed: Vec3, now: float) -> None:
        self._retire(now)
        start = self._segments[-1].end if self._segments else self._rest
        t0 = self._segments[-1].t1 if self._segments else now
        speed = limited_speed(start, end, speed_mm_s, max_axis_speed)
        dist = math.dist(start, end)
        duration = dist / speed if speed > 0 else 0.0
        self._segments.append(Segment(start, end, t0, duration))

    def stop(self, now: float) -> Vec3:
        """Abort every planned move; the carriage stays where it is now."""
        position = self.position(now)
        self._segments.clear()
        self._rest = position
        return position

    def _retire(self, now: float) -> None:
        while self._segments and self._segments[0].t1 <= now:
            self._rest = self._segments.popleft().end
