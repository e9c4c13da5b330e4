"""``SimRig``: the PyBullet scene behind the ``devices.rig.Rig`` protocol.

    rig = SimRig(TaskSpec())              # validates the task; nothing is built yet
    rig.description                        # works before connect
    await rig.connect()                    # builds the world, inflates the jaws (t = 0 after)
    obs = await rig.read()                 # snapshot of the last physics step
    sent = await rig.send(Command(...))    # clipped to the workspace and 0..19 mm
    await rig.advance(0.1)                 # integrates the physics (inline, ~3 ms)
    await rig.stop(); await rig.close()

Readings are a snapshot taken after every ``advance`` (so ``read`` is idempotent). Jaw
pressures carry seeded Gaussian sensor noise (``PRESSURE_NOISE_PSI``). ``force_sensing``
chooses what the controller reads as ``jaw_forces``:

- ``"contact"`` (default): the simulated contact force (Eq. 7 at the true cavity pressure,
  ramped in at contact), noise-free;
- ``"proxy"``: what the hardware rig reports, the pressure force proxy
  (``devices.calibration.ForceProxy``: 5 N/psi above a 0.2 psi rise) of the noisy jaw
  pressure, its baseline each jaw's pressure as read once the valves are held at connect.

Every observation carries both (``contact_forces``, ``proxy_forces``). ``advance`` runs
PyBullet on the calling thread: a server that must not block its loop runs the rig on a
loop of its own.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Literal, get_args

import numpy as np

from devices.calibration import ForceProxy, JawCalibration, MuscleCalibration
from devices.errors import ConfigurationError, NotConnected, SafetyLimitExceeded
from devices.rig import (
    DEFAULT_WORKSPACE,
    MAX_MUSCLE_PRESSURE_PSIG,
    MAX_RADIAL_CONTRACTION_MM,
    Command,
    Observation,
    RigDescription,
)
from sim.physics_params import GANTRY_MAX_SPEED_M_S, PHYSICS_HZ, PRESSURE_NOISE_PSI
from sim.scene import GrasperScene
from sim.task import TaskSpec

ForceSensing = Literal["contact", "proxy"]
FORCE_SENSING: tuple[str, ...] = get_args(ForceSensing)


class SimRig:
    """A simulated rig for one task (one PyBullet client of its own)."""

    def __init__(
        self,
        task: TaskSpec | None = None,
        *,
        gui: bool = False,
        jaw: JawCalibration | None = None,
        muscle: MuscleCalibration | None = None,
        force_sensing: ForceSensing = "contact",
        force_proxy: ForceProxy | None = None,
    ) -> None:
        if force_sensing not in FORCE_SENSING:
            raise ConfigurationError(
                f"force_sensing must be one of {', '.join(FORCE_SENSING)}, got {force_sensing!r}"
            )
        self.task = task or TaskSpec()
        self.task.validate()
        self.gui = gui
        self._calibrations = (jaw, muscle)
        self.force_sensing = force_sensing
        self._proxy = force_proxy or ForceProxy()
        self._proxies = [self._proxy] * 3
        self._scene: GrasperScene | None = None
        self._t0 = 0.0
        self._noise = np.random.default_rng([self.task.seed, 1])
        self._obs: Observation | None = None
        self._description = RigDescription(
            kind="sim",
            name="PyBullet gantry + soft grasper",
            workspace=DEFAULT_WORKSPACE,
            max_speed_m_s=GANTRY_MAX_SPEED_M_S,
            control_period_s=0.1,
            realtime=False,
            details={
                "physics_hz": str(PHYSICS_HZ),
                "pneumatics": "lag" if self.task.pneumatics else "instantaneous",
                "object": f"{self.task.object.shape} {self.task.object.mass_kg:g} kg",
                "seed": str(self.task.seed),
                "force_sensing": force_sensing,
            },
        )

    @property
    def description(self) -> RigDescription:
        return self._description

    @property
    def connected(self) -> bool:
        return self._scene is not None

    @property
    def scene(self) -> GrasperScene:
        if self._scene is None:
            raise NotConnected("the simulated rig is not connected")
        return self._scene

    async def connect(self) -> None:
        if self._scene is not None:
            return
        jaw, muscle = self._calibrations
        self._scene = GrasperScene(self.task, gui=self.gui, jaw=jaw, muscle=muscle)
        self._scene.prepare_jaws()
        self._t0 = self._scene.time
        # As the hardware: each proxy's baseline is its jaw's pressure read once it is held.
        held = self._snapshot().jaw_pressures
        self._proxies = [replace(self._proxy, baseline_psig=p) for p in held]
        self._snapshot()

    def _snapshot(self) -> Observation:
        scene = self.scene
        jaws = scene.jaw_state()
        noise = self._noise.normal(0.0, PRESSURE_NOISE_PSI, size=4)
        p1, p2, p3 = (p + float(n) for p, n in zip(jaws.pressures_psig, noise[:3], strict=True))
        f1, f2, f3 = (proxy.force(p) for proxy, p in zip(self._proxies, (p1, p2, p3), strict=True))
        self._obs = Observation(
            t=round(scene.time - self._t0, 9),
            grasper=scene.carriage_position(),
            jaw_forces=(f1, f2, f3) if self.force_sensing == "proxy" else jaws.forces_n,
            jaw_pressures=(p1, p2, p3),
            muscle_pressure=scene.muscle.pressure + float(noise[3]),
            radial_contraction_mm=scene.contraction_mm(),
            object_position=scene.object_position(),
            contact_forces=jaws.forces_n,
            proxy_forces=(f1, f2, f3),
        )
        return self._obs

    def start_clock(self) -> None:
        """Restart ``Observation.t`` at 0 now (a fresh rig's clock already reads 0)."""
        self._t0 = self.scene.time
        if self._obs is not None:
            self._obs = replace(self._obs, t=0.0)

    async def read(self) -> Observation:
        if self._scene is None or self._obs is None:
            raise NotConnected("the simulated rig is not connected")
        return self._obs

    async def send(self, command: Command) -> Command:
        scene = self.scene
        values = (
            *command.position,
            command.radial_contraction_mm,
            command.muscle_pressure_psig or 0,
        )
        if not all(math.isfinite(v) for v in values):
            raise SafetyLimitExceeded(f"command is not finite: {command}")
        x, y, z = self._description.workspace.clip(command.position)
        contraction = min(max(command.radial_contraction_mm, 0.0), MAX_RADIAL_CONTRACTION_MM)
        scene.set_carriage_target((x, y, z))
        pressure = command.muscle_pressure_psig
        if pressure is None:
            scene.command_contraction(contraction)
            return Command(x, y, z, contraction)
        pressure = min(max(pressure, 0.0), MAX_MUSCLE_PRESSURE_PSIG)
        scene.muscle.setpoint = pressure
        return Command(x, y, z, contraction, muscle_pressure_psig=pressure)

    async def advance(self, dt: float) -> None:
        self.scene.advance(dt)
        self._snapshot()

    async def stop(self) -> None:
        if self._scene is None:
            return
        self._scene.hold_carriage()
        self._scene.vent_muscle()

    async def close(self) -> None:
        if self._scene is None:
            return
        await self.stop()
        self._scene.close()
        self._scene = None
        self._obs = None
