"""The virtual gantry's motion planner: straight blocks with trapezoidal velocity profiles.

As Marlin 2.x plans them: each block accelerates at a constant rate from its entry speed to
its nominal speed, cruises, and decelerates to its exit speed (a triangle when the block is
too short to reach its nominal speed). The acceleration is the travel acceleration (M204 T),
reduced so that no axis exceeds its own maximum (M201); the nominal speed is the feedrate,
reduced so that no axis exceeds its maximum feedrate (M203). Junctions between queued blocks
are limited by junction deviation (M205 J, Marlin 2.x's default in place of classic jerk);
the queue starts from rest and ends at rest. Blocks not yet started are re-planned (a
backward then a forward pass) whenever a block is added; a running block is never changed.
Simplification: the first block starts at once (Marlin may wait briefly for more blocks).
Positions are Marlin millimetres, times seconds on the firmware's clock.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

Vec3 = tuple[float, float, float]


@dataclass(frozen=True, slots=True)
class Kinematics:
    """Marlin's motion limits (Marlin 2.x ``Configuration.h`` defaults; CR-10 S5 feedrates)."""

    max_feed_mm_s: Vec3 = (300.0, 300.0, 5.0)
    """DEFAULT_MAX_FEEDRATE (M203)."""
    max_accel_mm_s2: Vec3 = (3000.0, 3000.0, 100.0)
    """DEFAULT_MAX_ACCELERATION (M201)."""
    travel_accel_mm_s2: float = 3000.0
    """DEFAULT_TRAVEL_ACCELERATION (M204 T); DEFAULT_ACCELERATION is the same 3000."""
    junction_deviation_mm: float = 0.013
    """JUNCTION_DEVIATION_MM (M205 J)."""

    def without_ramps(self) -> Kinematics:
        """The same feedrates at infinite acceleration: every move at constant speed."""
        inf = math.inf
        return Kinematics(self.max_feed_mm_s, (inf, inf, inf), inf, self.junction_deviation_mm)


@dataclass(slots=True)
class Block:
    start: Vec3
    end: Vec3
    nominal: float
    """Cruise speed (mm/s) after the per-axis feedrate limits."""
    accel: float
    """Acceleration along the path (mm/s^2) after the per-axis limits."""
    max_entry: float
    """The junction limit with the block before (0 after rest)."""
    entry: float = 0.0
    exit: float = 0.0
    t0: float = 0.0

    @property
    def length(self) -> float:
        return math.dist(self.start, self.end)

    def phases(self) -> tuple[float, float, float, float]:
        """``(peak speed, acceleration time, cruise time, deceleration time)``."""
        d, a, ve, vx = self.length, self.accel, self.entry, self.exit
        peak = min(self.nominal, math.sqrt(max(0.0, (2 * a * d + ve * ve + vx * vx) / 2)))
        if peak <= 0:
            return 0.0, 0.0, 0.0, 0.0
        d_acc = (peak * peak - ve * ve) / (2 * a)
        d_dec = (peak * peak - vx * vx) / (2 * a)
        cruise = max(0.0, d - d_acc - d_dec) / peak
        return peak, (peak - ve) / a, cruise, (peak - vx) / a

    @property
    def duration(self) -> float:
        _, t_acc, t_cruise, t_dec = self.phases()
        return t_acc + t_cruise + t_dec

    @property
    def t1(self) -> float:
        return self.t0 + self.duration

    def distance(self, tau: float) -> float:
        """Path length covered ``tau`` seconds after the block started."""
        peak, t_acc, t_cruise, t_dec = self.phases()
        a, ve = self.accel, self.entry
        if tau <= 0:
            return 0.0
        if tau < t_acc:
            return ve * tau + a * tau * tau / 2
        done = (ve + peak) / 2 * t_acc
        if tau < t_acc + t_cruise:
            return done + peak * (tau - t_acc)
        tau = min(tau - t_acc - t_cruise, t_dec)
        slowing = a * tau * tau / 2 if tau > 0 else 0.0  # no ramps: infinite acceleration
        return min(self.length, done + peak * t_cruise + peak * tau - slowing)

    def at(self, t: float) -> Vec3:
        length = self.length
        if length <= 0 or t >= self.t1:
            return self.end
        f = self.distance(t - self.t0) / length
        x, y, z = (a + f * (b - a) for a, b in zip(self.start, self.end, strict=True))
        return (x, y, z)


def limited_speed(start: Vec3, end: Vec3, speed: float, max_axis: Vec3) -> float:
    """The path speed (or acceleration) after clipping so that no axis exceeds its limit."""
    delta = [abs(b - a) for a, b in zip(start, end, strict=True)]
    dist = math.sqrt(sum(d * d for d in delta))
    for d, vmax in zip(delta, max_axis, strict=True):
        if d > 1e-12:
            speed = min(speed, vmax * dist / d)
    return speed


def junction_speed(before: Block, after: Block, junction_deviation_mm: float) -> float:
    """Marlin's junction-deviation limit for the corner between two blocks."""
    u = _unit(before)
    w = _unit(after)
    cos_theta = -sum(a * b for a, b in zip(u, w, strict=True))
    cruise = min(before.nominal, after.nominal)
    if cos_theta > 0.999999:  # a reversal: stop at the corner
        return 0.0
    if cos_theta < -0.999999:  # straight on
        return cruise
    sin_half = math.sqrt(0.5 * (1.0 - cos_theta))
    v2 = after.accel * junction_deviation_mm * sin_half / (1.0 - sin_half)
    return min(cruise, math.sqrt(v2))


def _unit(block: Block) -> Vec3:
    length = block.length or 1.0
    x, y, z = ((b - a) / length for a, b in zip(block.start, block.end, strict=True))
    return (x, y, z)


class Planner:
    def __init__(
        self, position: Vec3, *, blocks: int = 16, kinematics: Kinematics | None = None
    ) -> None:
        self.blocks = blocks
        self.kinematics = kinematics or Kinematics()
        self._queue: deque[Block] = deque()
        self._rest = position

    def position(self, now: float) -> Vec3:
        """Where the carriage physically is at ``now``."""
        self._retire(now)
        return self._queue[0].at(now) if self._queue else self._rest

    def free_blocks(self, now: float) -> int:
        self._retire(now)
        return self.blocks - len(self._queue)

    def empty(self, now: float) -> bool:
        self._retire(now)
        return not self._queue

    def next_event(self, now: float) -> float | None:
        self._retire(now)
        return self._queue[0].t1 if self._queue else None

    def add(self, end: Vec3, speed_mm_s: float, now: float, max_feed: Vec3 | None = None) -> None:
        """Queue a straight move to ``end`` at ``speed_mm_s`` (``max_feed``: G28's speeds)."""
        self._retire(now)
        k = self.kinematics
        start = self._queue[-1].end if self._queue else self._rest
        nominal = limited_speed(start, end, speed_mm_s, max_feed or k.max_feed_mm_s)
        accel = limited_speed(start, end, k.travel_accel_mm_s2, k.max_accel_mm_s2)
        if math.dist(start, end) <= 0 or nominal <= 0:
            return  # nothing to move (Marlin drops empty blocks)
        block = Block(start, end, nominal, accel, max_entry=0.0, t0=now)
        if self._queue:
            block.max_entry = junction_speed(self._queue[-1], block, k.junction_deviation_mm)
        self._queue.append(block)
        self._replan(now)

    def stop(self, now: float) -> Vec3:
        """Abort every planned move; the carriage stays where it is now."""
        position = self.position(now)
        self._queue.clear()
        self._rest = position
        return position

    def _replan(self, now: float) -> None:
        """Re-plan the blocks that have not started: backward, then forward, then times."""
        blocks = list(self._queue)
        first = 1 if blocks[0].t0 < now else 0  # a running block is fixed
        blocks[-1].exit = 0.0
        for i in range(len(blocks) - 1, first - 1, -1):
            b = blocks[i]
            reachable = math.sqrt(b.exit * b.exit + 2 * b.accel * b.length)
            entry = 0.0 if i == 0 else min(b.max_entry, reachable)
            if i == first and i > 0:
                entry = blocks[i - 1].exit  # the running block's exit is fixed
            b.entry = entry
            if i > first:
                blocks[i - 1].exit = entry
        for i in range(first, len(blocks)):
            b = blocks[i]
            b.exit = min(b.exit, math.sqrt(b.entry * b.entry + 2 * b.accel * b.length))
            if i + 1 < len(blocks):
                blocks[i + 1].entry = min(blocks[i + 1].entry, b.exit)
                b.exit = blocks[i + 1].entry
            b.t0 = now if i == 0 else blocks[i - 1].t1

    def _retire(self, now: float) -> None:
        while self._queue and self._queue[0].t1 <= now:
            self._rest = self._queue.popleft().end
