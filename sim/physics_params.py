"""The tuned constants of the simulated rig, with the reason for each value.

Changing one of these changes the physics; docs/simulation.md explains the models.
"""

from __future__ import annotations

Vec3 = tuple[float, float, float]

PHYSICS_HZ = 240
SOLVER_ITERATIONS = 50
"""PyBullet's default. At 20 the contact solver does not converge on a three-jaw grip: it
leaves a residual force of up to ~20 N on the object, which creeps 5-10 mm sideways
through the grip while the jaws report unbalanced forces (30, 29, 11 N), and a large
object that ends 7-9 mm off centre still leans on an open jaw after the release. At 50
the creep stays within ~2 mm over a whole carry; an episode costs ~10 % more."""

GANTRY_MAX_SPEED_M_S: Vec3 = (0.3, 0.3, 0.005)
"""The CR-10 S5's maximum feedrates (X/Y 300 mm/s, Z 5 mm/s)."""
GANTRY_FORCE_CAP_N: Vec3 = (8.0, 8.0, 60.0)
"""X/Y caps give the loaded carriages a few m/s^2 (a printer's acceleration limit, and the
held object does not slip); Z carries the grasper and any object up to a few kg."""

MUSCLE_FORCE_N_PER_PSI = 2.5
MUSCLE_FORCE_MIN_N = 3.0
"""A jaw mount pushes inward with at most ``max(MIN, PER_PSI * P_muscle)``: 24 N at the
full 9.5 psig. A McKibben ring's force grows with its pressure; a jaw that meets the object
stalls there while the others keep closing, so the grip balances whatever the shape."""
MUSCLE_RING_STIFFNESS_N_PER_M = 1500.0
"""Ovalisation stiffness of the ring: a mount that lags the mean contraction pushes harder
by this much per metre. It centres the object; without it a grip whose mounts all stall
is neutrally balanced and a sphere rolls out of it. A mount ahead of the mean keeps the
muscle's full force: the jaw that must travel furthest (the short side of a box, a small
object pushed off centre) would otherwise be held below the 15 N grip by the ring alone
(9 N less at 6 mm ahead) while the other two pinch the object."""

PAD_DAMPING_N_S_M = 10.0
"""Viscous term of the jaw (the elastomer's damping); explicit, stable at 240 Hz."""
PAD_ONSET_MM = 0.2
"""Eq. 7 is non-zero at l = 0 (the faces bulge when inflated); the pad force ramps in over
the first 0.2 mm so that a free pad does not preload its mount and contact is continuous."""
PAD_STOP_N_PER_M = 5000.0
"""The pad's travel stops (l = 0 and l = ``max_indentation_mm``) are stiff springs: PyBullet
does not reliably enforce URDF limits of torque-controlled joints deep in a chain."""
ROLLING_FRICTION = 0.001
"""Rolling and spinning resistance (m) of object and pads: a soft jaw's contact patch keeps
a sphere from rolling freely between the pads."""

JAW_BASE_PSIG = 1.0
JAW_SETTLE_TOLERANCE_PSI = 0.05
"""Jaw preparation as on the hardware: inflate to 1 psig, hold once within 0.05 psig."""
PRESSURE_NOISE_PSI = 0.005
"""Standard deviation of the simulated pressure sensors (seeded); forces are noise-free."""
PLACEMENT_JITTER_M = 0.001
PLACEMENT_JITTER_YAW_DEG = 3.0
"""Seeded uniform jitter of the object's start (x, y and yaw) around the task position."""
