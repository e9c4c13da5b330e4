"""What the virtual regulator's jaw sensors read: the world's cavity pressure, if it has one."""

from __future__ import annotations

import asyncio

import pytest

from devices.regulator.driver import PneumaticRegulator
from devices.virtual_hardware import VirtualHardware
from tests.devices.conftest import FAST_REGULATOR

Vec3 = tuple[float, float, float]


class _SqueezedWorld:
    """Once ``squeezed``, every jaw is pressed with 50 N and its cavity pressure is ``cavity``
    (None: the world has no cavity model); before that it is free and reads its held air."""

    def __init__(self, cavity: Vec3 | None) -> None:
        self.cavity = cavity
        self.squeezed = False
        self.held: list[Vec3] = []

    def set_carriage_mm(self, position_mm: Vec3) -> None:
        return None

    def set_muscle_pressure(self, pressure_psig: float) -> None:
        return None

    def step(self, dt: float) -> None:
        return None

    def jaw_forces(self) -> Vec3:
        return (50.0, 50.0, 50.0) if self.squeezed else (0.0, 0.0, 0.0)

    def jaw_pressures(self, held_psig: Vec3) -> Vec3 | None:
        self.held.append(held_psig)
        return self.cavity if self.squeezed else (None if self.cavity is None else held_psig)


async def _jaw_readings(world: _SqueezedWorld) -> tuple[float, float, float]:
    with VirtualHardware(world, regulator=FAST_REGULATOR) as hw:
        driver = PneumaticRegulator(hw.ports.regulator, reply_timeout_s=0.15)
        await driver.connect(banner_s=0.1)
        try:
            await driver.prepare_jaws()
            world.squeezed = True
            await asyncio.sleep(0.1)
            return (await driver.read()).jaws
        finally:
            await driver.close()


async def test_a_world_with_a_cavity_model_is_read_directly() -> None:
    world = _SqueezedWorld((2.0, 3.0, 4.0))
    assert await _jaw_readings(world) == pytest.approx((2.0, 3.0, 4.0), abs=0.02)
    assert world.held[-1] == pytest.approx((1.0, 1.0, 1.0), abs=0.1), "the held air is passed"


async def test_without_a_cavity_model_the_force_is_turned_into_a_rise() -> None:
    world = _SqueezedWorld(None)
    readings = await _jaw_readings(world)
    rise = [p - held for p, held in zip(readings, world.held[-1], strict=True)]
    assert rise == pytest.approx([10.0, 10.0, 10.0], abs=0.02)  # 50 N / 5 N/psi
