"""Pacing a control loop with monotonic deadlines, counting and measuring overruns.

Deadlines are ``start + k * period`` so timing errors never accumulate. A step that
wakes after its deadline by more than ``overrun_tolerance_s`` is an overrun; it is counted
and logged. When the loop falls a whole period behind, the schedule is re-anchored at the
present instead of bursting through the missed steps (a rig must never be commanded faster
than its period).
"""

from __future__ import annotations

import asyncio
import logging
import time
from collections.abc import Awaitable, Callable

log = logging.getLogger(__name__)

FINE_SLEEP_S = 0.002
"""The last part of each wait is a plain ``time.sleep`` on the loop's own thread: the event
loop rounds its timeouts up to whole milliseconds, the OS sleep is accurate to ~0.1 ms.
Only the rig's loop is paced, and it has nothing else to do in those 2 ms."""


class DeadlinePacer:
    """Deadline pacing on ``clock``; ``sleep`` / ``fine_sleep`` are the coarse (event-loop) and
    fine (OS) waits. They default to the real ones; a test passes a simulated clock so the
    accounting is checked exactly, whatever the host's scheduling does."""

    def __init__(
        self,
        period_s: float,
        *,
        overrun_tolerance_s: float = 0.005,
        label: str = "loop",
        clock: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], Awaitable[None]] = asyncio.sleep,
        fine_sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        if period_s <= 0:
            raise ValueError(f"period must be positive, got {period_s}")
        self.period_s = period_s
        self.overrun_tolerance_s = overrun_tolerance_s
        self.label = label
        self.overruns = 0
        self.errors_s: list[float] = []
        """Lateness of every wake-up after its deadline, seconds (>= 0)."""
        self._next: float | None = None
        self.last_overrun = False
        self._clock, self._sleep, self._fine_sleep = clock, sleep, fine_sleep

    def start(self) -> None:
        self._next = self._clock() + self.period_s

    async def wait(self) -> None:
        """Sleep until the next deadline (the first call starts the schedule)."""
        if self._next is None:
            self.start()
        assert self._next is not None
        delay = self._next - self._clock()
        if delay > FINE_SLEEP_S:
            await self._sleep(delay - FINE_SLEEP_S)
        remaining = self._next - self._clock()
        if remaining > 0:
            self._fine_sleep(remaining)  # the OS timer is finer than the event loop's (1 ms)
        now = self._clock()
        late = max(now - self._next, 0.0)
        self.errors_s.append(late)
        self.last_overrun = late > self.overrun_tolerance_s
        if self.last_overrun:
            self.overruns += 1
            log.warning(
                "%s: step %d overran its deadline by %.1f ms",
                self.label,
                len(self.errors_s),
                1000 * late,
            )
        if late > self.period_s:
            self._next = now + self.period_s
        else:
            self._next += self.period_s

    def error_ms(self, quantile: float) -> float:
        """A quantile of the wake-up lateness, milliseconds (0 before the first wait)."""
        if not self.errors_s:
            return 0.0
        ordered = sorted(self.errors_s)
        return 1000 * ordered[min(len(ordered) - 1, int(quantile * len(ordered)))]

    def p99_error_ms(self) -> float:
        return self.error_ms(0.99)
