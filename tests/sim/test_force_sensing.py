"""What the controller reads as jaw force: the simulated contact, or the hardware's proxy.

The proxy expectations are written out here (5 N/psi above a rise of 0.2 psi over the
jaw's held pressure), not taken from ``devices.calibration.ForceProxy``.
"""

from __future__ import annotations

import pytest

from controllers import GrasperController
from devices.errors import ConfigurationError
from devices.rig import Command, Observation
from sim.episode import run_episode
from sim.rig import SimRig
from sim.task import TaskSpec

GAIN_N_PER_PSI, THRESHOLD_PSI = 5.0, 0.2
NOISE_BAND_PSI = 0.03
"""Six standard deviations of the simulated pressure sensors (baseline and reading)."""


async def _grip(rig: SimRig) -> tuple[Observation, Observation]:
    """Connect, descend around the cube, close fully; return the first and the gripped reading."""
    await rig.connect()
    first = await rig.read()
    ox, oy, oz = rig.task.object_position
    for target, seconds in (((ox, oy, oz + 0.03), 1.0), ((ox, oy, oz), 7.0)):
        await rig.send(Command(*target, 0.0))
        for _ in range(round(seconds / 0.1)):
            await rig.advance(0.1)
    await rig.send(Command(ox, oy, oz, 19.0))
    for _ in range(80):
        await rig.advance(0.1)
    return first, await rig.read()


async def test_proxy_sensing_reads_the_pressure_rise_over_each_held_jaw() -> None:
    rig = SimRig(TaskSpec(seed=4), force_sensing="proxy")
    try:
        assert rig.description.details["force_sensing"] == "proxy"
        first, gripped = await _grip(rig)
    finally:
        await rig.close()
    assert first.jaw_forces == (0.0, 0.0, 0.0)
    assert gripped.contact_forces is not None and gripped.proxy_forces is not None
    assert gripped.jaw_forces == gripped.proxy_forces
    for held, p, proxy, contact in zip(
        first.jaw_pressures,
        gripped.jaw_pressures,
        gripped.proxy_forces,
        gripped.contact_forces,
        strict=True,
    ):
        assert p - held > 1.0, "the closed cavity is compressed"
        assert proxy == pytest.approx(
            GAIN_N_PER_PSI * (p - held), abs=GAIN_N_PER_PSI * NOISE_BAND_PSI
        )
        assert contact > 15.0
        assert proxy == pytest.approx(contact, rel=0.25), "the two force paths agree roughly"


async def test_contact_sensing_reads_the_contact_force_and_still_logs_the_proxy() -> None:
    rig = SimRig(TaskSpec(seed=4))
    try:
        first, gripped = await _grip(rig)
    finally:
        await rig.close()
    assert rig.force_sensing == "contact"
    assert gripped.jaw_forces == gripped.contact_forces
    assert gripped.proxy_forces is not None
    assert first.proxy_forces == (0.0, 0.0, 0.0)
    for held, p, proxy in zip(
        first.jaw_pressures, gripped.jaw_pressures, gripped.proxy_forces, strict=True
    ):
        assert proxy == pytest.approx(
            GAIN_N_PER_PSI * (p - held), abs=GAIN_N_PER_PSI * NOISE_BAND_PSI
        )


async def test_free_jaws_under_proxy_sensing_read_zero_through_the_noise() -> None:
    rig = SimRig(TaskSpec(seed=9), force_sensing="proxy")
    try:
        await rig.connect()
        readings = []
        for _ in range(50):
            await rig.advance(0.1)
            readings.append(await rig.read())
    finally:
        await rig.close()
    assert all(obs.jaw_forces == (0.0, 0.0, 0.0) for obs in readings)
    assert all(obs.contact_forces == (0.0, 0.0, 0.0) for obs in readings)


def test_an_unknown_sensing_mode_is_refused() -> None:
    with pytest.raises(ConfigurationError, match="force_sensing must be one of contact, proxy"):
        SimRig(TaskSpec(), force_sensing="strain")  # type: ignore[arg-type]


async def test_the_paper_task_succeeds_on_the_hardwares_force_path(
    controller: GrasperController,
) -> None:
    task = TaskSpec()
    rig = SimRig(task, force_sensing="proxy")
    try:
        result = await run_episode(rig, controller, task)
    finally:
        await rig.close()
    assert result.success, result.reason
    grip = next(s for s in result.steps if s.phase == 4)
    assert min(grip.jaw_forces) > 15.0
    assert grip.proxy_forces == grip.jaw_forces
    assert grip.contact_forces is not None and min(grip.contact_forces) > 15.0
