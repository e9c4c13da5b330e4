"""The physical world behind the virtual firmwares.

The virtual Marlin gantry and the virtual regulator own their firmware behaviour (serial
protocol, motion planner, valves and pneumatic response). What the grasper touches is a
``VirtualWorld``: by default ``EmptyWorld`` (nothing to grasp, forces stay zero); the
simulation package provides one backed by its PyBullet scene, so that a trial over the
virtual rig exercises every byte of the hardware path against physics.

Units are the hardware's own: gantry millimetres in the Marlin frame, psig.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

Vec3 = tuple[float, float, float]


@runtime_checkable
class VirtualWorld(Protocol):
    def set_carriage_mm(self, position_mm: Vec3) -> None:
        """Where the virtual gantry's planner has put the carriage now (Marlin frame, mm)."""

    def set_muscle_pressure(self, pressure_psig: float) -> None:
        """The closure muscle's current pressure, as the virtual regulator's pneumatics give it."""

    def step(self, dt: float) -> None:
        """Advance the world by ``dt`` seconds."""

    def jaw_forces(self) -> Vec3:
        """Contact force on each jaw, newtons."""

    def jaw_pressures(self, held_psig: Vec3) -> Vec3 | None:
        """Cavity pressure of each jaw held at ``held_psig``, if the world models the cavity.

        ``None``: the regulator derives the pressure from the force (the proxy's inverse).
        """


class EmptyWorld:
    """A world with nothing in the grasper: contact forces are always zero."""

    def __init__(self) -> None:
        self.carriage_mm: Vec3 = (0.0, 0.0, 0.0)
        self.muscle_pressure = 0.0

    def set_carriage_mm(self, position_mm: Vec3) -> None:
        self.carriage_mm = position_mm

    def set_muscle_pressure(self, pressure_psig: float) -> None:
        self.muscle_pressure = pressure_psig

    def step(self, dt: float) -> None:
        return None

    def jaw_forces(self) -> Vec3:
        return (0.0, 0.0, 0.0)

    def jaw_pressures(self, held_psig: Vec3) -> Vec3 | None:
        return None
