"""The viser 3D view (loopback, real port read back) and the deadline pacer's accounting."""

from __future__ import annotations

import asyncio
import socket
import time

import httpx
import pytest

from server.pacing import DeadlinePacer
from server.viewer import GantryViewer


def test_viewer_binds_loopback_and_reports_the_port_it_really_got() -> None:
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        busy_port = taken.getsockname()[1]
        viewer = GantryViewer("127.0.0.1", busy_port)
        try:
            assert viewer.port != busy_port
            assert viewer.url == f"http://127.0.0.1:{viewer.port}"
            assert httpx.get(viewer.url, timeout=5).status_code == 200
            viewer.show_task(
                {"shape": "cylinder", "size": [0.045, 0.045, 0.036], "mass_kg": 0.5},
                (0.0, 0.0, -0.315),
                (0.15, 0.15, -0.335),
            )
            step = {
                "t": 1.0,
                "phase": 3,
                "activities": [],
                "p_muscle": 4.0,
                "p_jaw1": 1.0,
                "p_jaw2": 1.0,
                "p_jaw3": 1.0,
                "x_g": 0.05,
                "y_g": -0.02,
                "z_g": -0.3,
                "contraction_mm": 10.0,
                "obj_x": 0.01,
                "obj_y": 0.0,
                "obj_z": -0.31,
            }
            viewer.show_step(step, force=True)
            assert viewer.snapshot()["grasper"] == pytest.approx((0.05, -0.02, -0.3))
            assert viewer._object.position == pytest.approx((0.01, 0.0, -0.31))
            moved = {**step, "x_g": 0.2}
            viewer.show_step(moved)  # within 1/20 s of the last update: throttled
            assert viewer.snapshot()["grasper"][0] == pytest.approx(0.05)
        finally:
            viewer.stop()


class SimulatedClock:
    """A monotonic clock that only moves when the pacer sleeps or a step 'works'."""

    def __init__(self) -> None:
        self.now = 1000.0

    def __call__(self) -> float:
        return self.now

    def work(self, seconds: float) -> None:
        self.now += seconds

    async def sleep(self, seconds: float) -> None:
        self.now += seconds

    def pacer(self, period_s: float, **options: float) -> DeadlinePacer:
        return DeadlinePacer(
            period_s, clock=self, sleep=self.sleep, fine_sleep=self.work, **options
        )


async def test_pacer_keeps_deadlines_counts_overruns_and_reanchors() -> None:
    # A simulated clock: the accounting is exact, whatever the host's scheduling does.
    clock = SimulatedClock()
    pacer = clock.pacer(0.1, overrun_tolerance_s=0.03)
    start = clock()
    for _ in range(3):
        await pacer.wait()
    assert clock() - start == pytest.approx(0.3, abs=0.03)
    assert pacer.overruns == 0
    clock.work(0.16)  # this step overran its deadline by ~60 ms
    await pacer.wait()
    assert pacer.overruns == 1 and pacer.last_overrun
    clock.work(0.35)  # more than a whole period late: the schedule restarts from now
    await pacer.wait()
    assert pacer.overruns == 2
    t0 = clock()
    await pacer.wait()
    assert clock() - t0 == pytest.approx(0.1, abs=0.03)
    assert not pacer.last_overrun
    assert len(pacer.errors_s) == 6 and pacer.p99_error_ms() >= 150.0
    with pytest.raises(ValueError, match="positive"):
        DeadlinePacer(0.0)


async def test_pacer_waits_on_the_real_clock() -> None:
    pacer = DeadlinePacer(0.02)
    start = time.monotonic()
    await pacer.wait()
    assert time.monotonic() - start >= 0.02 - 1e-6
    assert len(pacer.errors_s) == 1 and pacer.errors_s[0] >= 0.0
    await asyncio.sleep(0)
