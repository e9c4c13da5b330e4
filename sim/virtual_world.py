"""``SimWorld``: the PyBullet scene as the ``devices.world.VirtualWorld`` of the virtual firmwares.

The virtual Marlin gantry and the virtual regulator own their firmware behaviour (serial
protocol, motion planner, valves, pneumatic lag). This world only closes the loop through
physics, in the hardware's own units:

- ``set_carriage_mm``: where the virtual planner has put the carriage (Marlin mm); mapped
  to the controller frame with ``devices.frame.GantryFrame`` and tracked by the gantry
  joints (same speed caps as ``SimRig``);
- ``set_muscle_pressure``: the closure muscle's pressure (psig) from the virtual
  regulator's pneumatics; the closure radius follows through the inverse of Eq. 9
  (``MuscleCalibration.contraction_for``), without a second lag (``pneumatics=False``);
- ``step(dt)``: advances PyBullet by ``dt``, carrying fractions of a physics step over to
  the next call so that many small steps add up to the right time; raises
  ``sim.errors.SimulationDiverged`` on NaN or when the object leaves the world;
- ``jaw_forces()``: the simulated contact force per jaw (``sim.jaw_model``: Eq. 7 at the
  cavity pressure, ramped in at contact);
- ``jaw_pressures(held)``: each closed cavity's pressure, compressed by its pad's
  indentation from the regulator's held air (``JawPressureModel``), so the regulator
  reports what its sensors would read and the hardware rig's force proxy sees the
  simulated pressure rise.

The jaws are inflated to 1 psig at construction and held closed, as after the hardware's
preparation. ``object_position()`` and ``close()`` are extras for tests and the CLI.
"""

from __future__ import annotations

from devices.calibration import MuscleCalibration
from devices.frame import GantryFrame
from sim.scene import GrasperScene, Vec3
from sim.task import TaskSpec


class SimWorld:
    def __init__(
        self,
        task: TaskSpec | None = None,
        frame: GantryFrame | None = None,
        *,
        muscle: MuscleCalibration | None = None,
        gui: bool = False,
    ) -> None:
        self.task = task or TaskSpec()
        self.frame = frame or GantryFrame()
        self.scene = GrasperScene(self.task, gui=gui, pneumatics=False, muscle=muscle)
        self.scene.prepare_jaws()
        self._pending_s = 0.0

    def set_carriage_mm(self, position_mm: Vec3) -> None:
        self.scene.set_carriage_target(self.frame.to_m(position_mm))

    def set_muscle_pressure(self, pressure_psig: float) -> None:
        self.scene.set_muscle_pressure(max(pressure_psig, 0.0))

    def step(self, dt: float) -> None:
        self._pending_s += max(dt, 0.0)
        steps = int(self._pending_s / self.scene.dt + 1e-9)
        if steps:
            self._pending_s -= steps * self.scene.dt
            self.scene.advance(steps * self.scene.dt)

    def jaw_forces(self) -> Vec3:
        return self.scene.jaw_state().forces_n

    def jaw_pressures(self, held_psig: Vec3) -> Vec3:
        indentations = self.scene.jaw_state().indentations_mm
        p1, p2, p3 = (
            self.scene.pad.pressure(held, l_mm)
            for held, l_mm in zip(held_psig, indentations, strict=True)
        )
        return (p1, p2, p3)

    def object_position(self) -> Vec3:
        return self.scene.object_position()

    def close(self) -> None:
        self.scene.close()
