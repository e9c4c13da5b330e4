"""The PyBullet world: gantry, three-jaw soft grasper, platform, object and target marker.

One multibody holds the gantry and the grasper, rooted at the gantry origin:

- links 0-2: X, Y, Z carriages on prismatic joints in POSITION_CONTROL, speed-capped like
  the CR-10 S5 (300, 300, 5 mm/s) with a force cap; their joint values ARE the grasper
  reference point (centre between the jaws at jaw mid-height) in the controller frame;
- links 3, 5, 7: the closure muscle, one radial prismatic joint per jaw (120 deg apart) whose
  value is the radial contraction; POSITION_CONTROL toward the contraction that the
  current muscle pressure gives through the inverse of Eq. 9;
- links 4, 6, 8: the jaw faces, rigid pads on their own prismatic joint (value = indentation
  l >= 0, pushed outward by the object) driven in TORQUE_CONTROL with the force of
  ``sim.jaw_model.JawModel``: Eq. 7 at the closed cavity's pressure P(l), ramped in over
  the first 0.2 mm. This reproduces the fitted jaw whatever number of contact points
  PyBullet creates; the reported jaw force is the same value. A small viscous term
  (``PAD_DAMPING_N_S_M``) stands in for the elastomer's damping.

Only the pads collide. Friction: PyBullet multiplies the two bodies' coefficients, so the
pads and the platform have 1.0 and the object carries the task's friction.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import numpy as np

from devices.calibration import JawCalibration, MuscleCalibration
from devices.regulator.chamber import JAW_LAG, MUSCLE_LAG
from sim.bodies import build_task_bodies, load_gantry
from sim.errors import SimulationDiverged
from sim.geometry import DEFAULT_GEOMETRY, DEFAULT_PRESSURE_MODEL, GrasperGeometry, JawPressureModel
from sim.jaw_model import JawModel
from sim.physics_params import (
    GANTRY_FORCE_CAP_N,
    GANTRY_MAX_SPEED_M_S,
    JAW_BASE_PSIG,
    JAW_SETTLE_TOLERANCE_PSI,
    MUSCLE_FORCE_MIN_N,
    MUSCLE_FORCE_N_PER_PSI,
    MUSCLE_RING_STIFFNESS_N_PER_M,
    PAD_DAMPING_N_S_M,
    PAD_STOP_N_PER_M,
    PHYSICS_HZ,
    ROLLING_FRICTION,
    SOLVER_ITERATIONS,
)
from sim.pneumatics import PressureLag
from sim.pybullet_client import new_client
from sim.task import TaskSpec

Vec3 = tuple[float, float, float]


@dataclass(frozen=True, slots=True)
class JawState:
    forces_n: Vec3
    pressures_psig: Vec3
    indentations_mm: Vec3
    in_contact: tuple[bool, bool, bool]


class GrasperScene:
    """The simulated world of one task, stepped at ``PHYSICS_HZ``."""

    def __init__(
        self,
        task: TaskSpec,
        *,
        gui: bool = False,
        pneumatics: bool | None = None,
        geometry: GrasperGeometry = DEFAULT_GEOMETRY,
        jaw: JawCalibration | None = None,
        muscle: MuscleCalibration | None = None,
        pressure_model: JawPressureModel = DEFAULT_PRESSURE_MODEL,
    ) -> None:
        task.validate()
        self.task = task
        self.geometry = geometry
        self.jaw = jaw or JawCalibration()
        self.muscle_cal = muscle or MuscleCalibration()
        self.pressure_model = pressure_model
        self.pad = JawModel(self.jaw, pressure_model)
        lagged = task.pneumatics if pneumatics is None else pneumatics
        self.muscle = PressureLag(MUSCLE_LAG, enabled=lagged)
        self.jaw_base = [PressureLag(JAW_LAG, enabled=lagged) for _ in range(3)]
        self.rng = np.random.default_rng(task.seed)
        self.dt = 1.0 / PHYSICS_HZ
        self.time = 0.0
        grid = np.linspace(0.0, self.muscle_cal.max_contraction_mm, 2001)
        self._contraction_grid = [float(v) for v in grid]
        self._pressure_grid = [self.muscle_cal.pressure_for(v) for v in self._contraction_grid]
        self._contraction_mm = 0.0
        self._jaws_inflating = False
        self._max_indentation_m = geometry.max_indentation_mm / 1000
        self.client = new_client(gui)
        # Bound once: BulletClient's attribute lookup costs more than the call on the hot path.
        self._get_joint_states = self.client.getJointStates
        self._set_motors = self.client.setJointMotorControlArray
        self._step_simulation = self.client.stepSimulation
        self._torque_mode = self.client.TORQUE_CONTROL
        self._position_mode = self.client.POSITION_CONTROL
        self._build()

    # ---------------------------------------------------------------- building

    def _build(self) -> None:
        c, task = self.client, self.task
        c.setGravity(0, 0, -9.81)
        c.setTimeStep(self.dt)
        c.setPhysicsEngineParameter(
            numSolverIterations=SOLVER_ITERATIONS,
            deterministicOverlappingPairs=1,
            enableConeFriction=0,
        )
        bodies = build_task_bodies(c, task, self.rng)
        self.platform, self.pedestal, self.object = bodies.platform, bodies.pedestal, bodies.object
        gantry = load_gantry(c, self.geometry)
        self.gantry = gantry.body
        self.carriage_joints = gantry.carriage_joints
        self.mount_joints = gantry.mount_joints
        self.pad_joints = gantry.pad_joints
        for joint, value in zip(self.carriage_joints, task.start_position, strict=True):
            c.resetJointState(self.gantry, joint, value)
        c.setJointMotorControlArray(
            self.gantry, self.pad_joints, c.VELOCITY_CONTROL, forces=[0.0] * 3
        )
        for pad in self.pad_joints:
            c.changeDynamics(
                self.gantry,
                pad,
                lateralFriction=1.0,
                rollingFriction=ROLLING_FRICTION,
                spinningFriction=ROLLING_FRICTION,
            )
        self._carriage_target: Vec3 = task.start_position
        self._apply_carriage_target()
        self._apply_contraction(0.0)

    # ---------------------------------------------------------------- actuation

    def set_carriage_target(self, position: Vec3) -> None:
        """Where the gantry drives the grasper reference point (metres, controller frame)."""
        self._carriage_target = position
        self._apply_carriage_target()

    def command_contraction(self, contraction_mm: float) -> None:
        """Set the muscle's pressure set-point to the Eq. 9 pressure of a radial contraction."""
        self.muscle.setpoint = self.muscle_cal.pressure_for(contraction_mm)

    def set_muscle_pressure(self, pressure_psig: float) -> None:
        """Impose the muscle pressure (the virtual regulator owns the pneumatics)."""
        self.muscle.setpoint = pressure_psig
        self.muscle.pressure = pressure_psig

    def vent_muscle(self) -> None:
        self.muscle.setpoint = 0.0

    def hold_carriage(self) -> None:
        """Stop the gantry where it is now."""
        self.set_carriage_target(self.carriage_position())

    def _apply_carriage_target(self) -> None:
        c = self.client
        for axis, joint in enumerate(self.carriage_joints):
            c.setJointMotorControl2(
                self.gantry,
                joint,
                c.POSITION_CONTROL,
                targetPosition=self._carriage_target[axis],
                force=GANTRY_FORCE_CAP_N[axis],
                maxVelocity=GANTRY_MAX_SPEED_M_S[axis],
            )

    def _apply_contraction(self, contraction_mm: float) -> None:
        """Drive the three mounts toward one contraction with the ring's force limits.

        Each mount pushes with at most ``PER_PSI * P`` (the ring's strength at its pressure)
        plus ``RING_STIFFNESS * max(mean - own, 0)`` contraction: a mount the object holds
        back pushes harder, as a ring that resists ovalising; one that runs ahead keeps the
        full ring force, so it can still reach the grip. Without that coupling a grip whose
        mounts all stall is neutrally balanced and drifts.
        """
        self._contraction_mm = contraction_mm
        actual = [s[0] for s in self._get_joint_states(self.gantry, self.mount_joints)]
        mean = sum(actual) / 3
        base = MUSCLE_FORCE_N_PER_PSI * self.muscle.pressure
        caps = [
            max(MUSCLE_FORCE_MIN_N, base + MUSCLE_RING_STIFFNESS_N_PER_M * max(mean - a, 0.0))
            for a in actual
        ]
        self._set_motors(
            self.gantry,
            self.mount_joints,
            self._position_mode,
            targetPositions=[contraction_mm / 1000] * 3,
            forces=caps,
        )

    # ---------------------------------------------------------------- stepping

    def prepare_jaws(self, timeout_s: float = 10.0) -> float:
        """Inflate the jaws to 1 psig, then hold their valves like the hardware; return the time."""
        start = self.time
        self._jaws_inflating = True
        for lag in self.jaw_base:
            lag.setpoint = JAW_BASE_PSIG
        while self.time - start < timeout_s:
            self._substep()
            if all(
                abs(lag.pressure - JAW_BASE_PSIG) <= JAW_SETTLE_TOLERANCE_PSI
                for lag in self.jaw_base
            ):
                break
        for lag in self.jaw_base:
            lag.setpoint = lag.pressure
        self._jaws_inflating = False
        return self.time - start

    def advance(self, dt: float) -> None:
        """Integrate ``dt`` seconds (rounded to whole physics steps); raise on divergence."""
        for _ in range(max(1, round(dt / self.dt))):
            self._substep()
        self.check_divergence()

    def _substep(self) -> None:
        """One physics step: muscle pressure -> mount targets, Eq. 7 pad forces, integrate."""
        dt = self.dt
        pressure = self.muscle.step(dt)
        self._apply_contraction(self._contraction_for(pressure))
        if self._jaws_inflating:
            for lag in self.jaw_base:
                lag.step(dt)
        force_of = self.pad.force
        limit = self._max_indentation_m
        torques = []
        for base, (pos, vel, _, _) in zip(
            self.jaw_base, self._get_joint_states(self.gantry, self.pad_joints), strict=True
        ):
            force = force_of(base.pressure, 1000.0 * pos)
            stop = PAD_STOP_N_PER_M * (max(-pos, 0.0) - max(pos - limit, 0.0))
            torques.append(stop - force - PAD_DAMPING_N_S_M * vel)
        self._set_motors(self.gantry, self.pad_joints, self._torque_mode, forces=torques)
        self._step_simulation()
        self.time += dt

    def _contraction_for(self, pressure: float) -> float:
        """Inverse of Eq. 9 by interpolation on a table built from the muscle calibration."""
        grid, values = self._contraction_grid, self._pressure_grid
        if pressure <= values[0]:
            return grid[0]
        if pressure >= values[-1]:
            return grid[-1]
        i = bisect.bisect_right(values, pressure)
        frac = (pressure - values[i - 1]) / (values[i] - values[i - 1])
        return grid[i - 1] + frac * (grid[i] - grid[i - 1])

    # ---------------------------------------------------------------- sensing

    def carriage_position(self) -> Vec3:
        x, y, z = (s[0] for s in self.client.getJointStates(self.gantry, self.carriage_joints))
        return (x, y, z)

    def contraction_mm(self) -> float:
        """Actual radial contraction of the muscle (mean of the three mounts), mm."""
        states = self.client.getJointStates(self.gantry, self.mount_joints)
        return 1000.0 * sum(s[0] for s in states) / 3

    def object_position(self) -> Vec3:
        (x, y, z), _ = self.client.getBasePositionAndOrientation(self.object)
        return (x, y, z)

    def jaw_state(self) -> JawState:
        """Per jaw: the force the pad applies (``JawModel.force``) while it touches the object."""
        c = self.client
        forces, pressures, indentations, contacts = [], [], [], []
        for k, (base, (pos, *_)) in enumerate(
            zip(self.jaw_base, c.getJointStates(self.gantry, self.pad_joints), strict=True)
        ):
            l_mm = max(1000.0 * pos, 0.0)
            touching = bool(c.getContactPoints(self.gantry, self.object, self.pad_joints[k], -1))
            forces.append(self.pad.force(base.pressure, l_mm) if touching else 0.0)
            pressures.append(self.pad.pressure(base.pressure, l_mm))
            indentations.append(l_mm)
            contacts.append(touching)
        return JawState(
            forces_n=(forces[0], forces[1], forces[2]),
            pressures_psig=(pressures[0], pressures[1], pressures[2]),
            indentations_mm=(indentations[0], indentations[1], indentations[2]),
            in_contact=(contacts[0], contacts[1], contacts[2]),
        )

    def object_on_platform(self, tolerance_m: float = 0.002) -> bool:
        """The object rests on the platform: its bottom at the platform and nothing holds it."""
        bottom = self.object_position()[2] - self.task.object.height / 2
        touching = bool(self.client.getContactPoints(self.object, self.platform))
        return touching and abs(bottom - self.task.platform_z) <= tolerance_m

    def check_divergence(self) -> None:
        values = [*self.carriage_position(), *self.object_position()]
        if not all(math.isfinite(v) for v in values):
            raise SimulationDiverged(f"physics produced NaN at t = {self.time:.3f} s")
        x, y, z = self.object_position()
        if abs(x) > 0.4 or abs(y) > 0.4 or not self.task.platform_z - 0.1 < z < 0.2:
            raise SimulationDiverged(
                f"the object left the world at t = {self.time:.3f} s: ({x:.3f}, {y:.3f}, {z:.3f}) m"
            )

    def close(self) -> None:
        if self.client is not None:
            self.client.disconnect()
            self.client = None
