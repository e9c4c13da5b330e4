"""The jaw indentation run in simulation: a probe body pressing on one jaw pad.

The simulated counterpart of the load-tester procedure that gives Eq. 7: the jaw is held
at each pressure of a list (the regulator keeps it there, so the cavity pressure does not
rise as the face goes in), a flat 12.7 mm probe drives into the pad at 2 mm/s, and at each
indentation step it holds still and records the contact normal force PyBullet reports on
it. The indentation is the face's travel relative to the jaw's mount (the jaw clamped on
the tester; the probe's contact gives a little, so the face travels less than the probe).
So the run measures the simulated jaw itself, and a fit of its readings recovers the jaw
model the simulation was built with. Readings taken before the face has travelled
``ENGAGED_MM`` are dropped: there the simulated pad is still ramping its force in.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from devices.calibration import JawCalibration
from sim.geometry import JawPressureModel
from sim.physics_params import PAD_ONSET_MM
from sim.scene import GrasperScene
from sim.task import TaskSpec

PAPER_PRESSURES_PSIG = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 1.0, 1.5, 1.8, 2.5)
PROBE_HALF_SIZE_M = 0.00635
"""Half the side of the flat probe (the paper's 12.7 mm indenter)."""
PROBE_HALF_LENGTH_M = 0.01
START_GAP_M = 0.001
CLAMP_FORCE_N = 1e5
"""The tester's clamp: the carriages hold against any probe force (the gantry's own caps
are a few newtons, and the probe would push the whole grasper away)."""
ENGAGED_MM = 1.5 * PAD_ONSET_MM
"""Below this face travel the simulated pad is still ramping its force in (a contact onset
of the simulation, not part of Eq. 7): such readings are left out."""
REGULATED = JawPressureModel(cavity_depth_mm=1e12)
"""A cavity open to the regulator: its pressure stays at the set-point whatever the indentation."""
Reading = dict[str, float]


@dataclass(frozen=True, slots=True)
class ProbePlan:
    pressures_psig: tuple[float, ...] = PAPER_PRESSURES_PSIG
    depth_mm: float = 5.0
    step_mm: float = 0.5
    speed_mm_s: float = 2.0
    hold_s: float = 0.4
    jaw_index: int = 0
    noise_n: float = 0.0
    """Gaussian noise of the load cell (seeded); the simulation itself is deterministic."""
    seed: int = 0

    def depths_mm(self) -> list[float]:
        count = int(np.floor(self.depth_mm / self.step_mm + 1e-9))
        return [round(self.step_mm * (k + 1), 6) for k in range(count)]


class JawProbe:
    """One simulated jaw on the load tester; ``run`` yields the readings."""

    def __init__(self, jaw: JawCalibration | None = None, plan: ProbePlan | None = None) -> None:
        self.plan = plan or ProbePlan()
        self.scene = GrasperScene(TaskSpec(), pneumatics=False, jaw=jaw, pressure_model=REGULATED)
        c, scene = self.client, self.scene
        self.pad = scene.pad_joints[self.plan.jaw_index]
        for joint, position in zip(scene.carriage_joints, scene.carriage_position(), strict=True):
            c.setJointMotorControl2(
                scene.gantry,
                joint,
                c.POSITION_CONTROL,
                targetPosition=position,
                force=CLAMP_FORCE_N,
            )
        state = c.getLinkState(scene.gantry, self.pad, computeForwardKinematics=True)
        self._face = np.array(state[4])
        self._orientation = state[5]
        rotation = np.array(c.getMatrixFromQuaternion(self._orientation)).reshape(3, 3)
        self._outward = rotation[:, 0]
        half = [PROBE_HALF_LENGTH_M, PROBE_HALF_SIZE_M, PROBE_HALF_SIZE_M]
        shape = c.createCollisionShape(c.GEOM_BOX, halfExtents=half)
        self.probe = c.createMultiBody(0.0, shape, -1, self._probe_at(-START_GAP_M))
        self._noise = np.random.default_rng(self.plan.seed)
        self._pressure: float | None = None
        self._depth_m = -START_GAP_M

    @property
    def client(self) -> Any:  # pybullet's client is untyped
        return self.scene.client

    def _probe_at(self, depth_m: float) -> list[float]:
        """Probe centre when its tip is ``depth_m`` beyond the face's rest position."""
        centre = self._face + self._outward * (depth_m - PROBE_HALF_LENGTH_M)
        return [float(v) for v in centre]

    def _step(self, depth_m: float) -> None:
        self.client.resetBasePositionAndOrientation(
            self.probe, self._probe_at(depth_m), self._orientation
        )
        self.scene.advance(self.scene.dt)

    def _force_n(self) -> float:
        contacts = self.client.getContactPoints(self.probe, self.scene.gantry, -1, self.pad)
        return float(sum(point[9] for point in contacts))

    def _indentation_mm(self) -> float:
        return 1000.0 * float(self.client.getJointState(self.scene.gantry, self.pad)[0])

    def _set_pressure(self, pressure_psig: float) -> None:
        lag = self.scene.jaw_base[self.plan.jaw_index]
        lag.setpoint = lag.pressure = pressure_psig

    def measure(self, pressure_psig: float, depth_mm: float) -> Reading | None:
        """One point: the jaw at ``pressure_psig``, the probe held at ``depth_mm``.

        From the previous point at the same pressure and a shallower depth the probe goes
        on in; otherwise (a new pressure, or a point measured again) it backs off first and
        the jaw settles at the new pressure. ``None`` when the face has not engaged yet."""
        plan, dt = self.plan, self.scene.dt
        per_step_m = plan.speed_mm_s / 1000 * dt
        hold_steps = max(1, round(plan.hold_s / dt))
        target = depth_mm / 1000
        if pressure_psig != self._pressure or target < self._depth_m:
            while self._depth_m > -START_GAP_M:  # back off before the next pressure
                self._depth_m = max(self._depth_m - per_step_m * 4, -START_GAP_M)
                self._step(self._depth_m)
            self._set_pressure(pressure_psig)
            self._pressure = pressure_psig
            for _ in range(hold_steps):
                self._step(self._depth_m)
        while self._depth_m < target:
            self._depth_m = min(self._depth_m + per_step_m, target)
            self._step(self._depth_m)
        for _ in range(hold_steps):
            self._step(self._depth_m)
        indentation = self._indentation_mm()
        if indentation < ENGAGED_MM:
            return None
        force = self._force_n() + float(self._noise.normal(0.0, plan.noise_n))
        return {
            "pressure_psig": pressure_psig,
            "indentation_mm": indentation,
            "force_n": max(force, 0.0),
        }

    def run(self) -> list[Reading]:
        """Every pressure, every depth: ``{pressure_psig, indentation_mm, force_n}``."""
        plan = self.plan
        points = ((p, d) for p in plan.pressures_psig for d in plan.depths_mm())
        return [r for p, d in points if (r := self.measure(p, d)) is not None]

    def close(self) -> None:
        self.scene.close()


def probe_jaw(jaw: JawCalibration | None = None, plan: ProbePlan | None = None) -> list[Reading]:
    """Run the whole indentation protocol on a fresh simulated jaw."""
    probe = JawProbe(jaw, plan)
    try:
        return probe.run()
    finally:
        probe.close()
