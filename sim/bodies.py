"""Building the bodies of a task's world in a PyBullet client.

- the platform: a fixed slab over the whole bed, its top at ``task.platform_z``;
- the pedestal (when the object starts above the platform): a fixed block of the object's
  footprint under it;
- the object: a box, upright cylinder or sphere of the task's mass and friction;
- the target marker: a visual-only disc on the platform;
- the gantry and grasper from ``sim.grasper_urdf`` (joints looked up by name).
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from devices.rig import DEFAULT_WORKSPACE
from sim.geometry import GrasperGeometry
from sim.grasper_urdf import gantry_urdf
from sim.physics_params import PLACEMENT_JITTER_M, PLACEMENT_JITTER_YAW_DEG, ROLLING_FRICTION
from sim.pybullet_client import stdout_to_stderr
from sim.task import TaskSpec

Vec3 = tuple[float, float, float]
BED_HALF_WIDTH_M = 0.305
"""The platform slab reaches 5 cm past the 510 mm bed on every side."""


@dataclass(frozen=True, slots=True)
class TaskBodies:
    platform: int
    pedestal: int | None
    object: int


@dataclass(frozen=True, slots=True)
class GantryBody:
    body: int
    carriage_joints: list[int]
    mount_joints: list[int]
    pad_joints: list[int]


def static_box(c: Any, half: Vec3, centre: Vec3) -> int:
    shape = c.createCollisionShape(c.GEOM_BOX, halfExtents=half)
    visual = c.createVisualShape(c.GEOM_BOX, halfExtents=half, rgbaColor=(0.6, 0.6, 0.6, 1))
    body = int(c.createMultiBody(0, shape, visual, centre))
    c.changeDynamics(body, -1, lateralFriction=1.0)
    return body


def object_body(c: Any, task: TaskSpec, centre: Vec3, yaw: float) -> int:
    obj = task.object
    x, _, z = obj.size
    colour = (0.2, 0.4, 0.9, 1)
    if obj.shape == "box":
        half = (obj.size[0] / 2, obj.size[1] / 2, z / 2)
        shape = c.createCollisionShape(c.GEOM_BOX, halfExtents=half)
        visual = c.createVisualShape(c.GEOM_BOX, halfExtents=half, rgbaColor=colour)
    elif obj.shape == "cylinder":
        shape = c.createCollisionShape(c.GEOM_CYLINDER, radius=x / 2, height=z)
        visual = c.createVisualShape(c.GEOM_CYLINDER, radius=x / 2, length=z, rgbaColor=colour)
    else:
        shape = c.createCollisionShape(c.GEOM_SPHERE, radius=x / 2)
        visual = c.createVisualShape(c.GEOM_SPHERE, radius=x / 2, rgbaColor=colour)
    orientation = c.getQuaternionFromEuler((0, 0, yaw))
    body = int(c.createMultiBody(obj.mass_kg, shape, visual, centre, orientation))
    c.changeDynamics(
        body,
        -1,
        lateralFriction=obj.friction,
        rollingFriction=ROLLING_FRICTION,
        spinningFriction=ROLLING_FRICTION,
    )
    return body


def build_task_bodies(c: Any, task: TaskSpec, rng: np.random.Generator) -> TaskBodies:
    """Platform, pedestal, object (with the seeded placement jitter) and target marker."""
    obj, platform_z = task.object, task.platform_z
    half_bed = BED_HALF_WIDTH_M
    platform = static_box(c, (half_bed, half_bed, 0.01), (0, 0, platform_z - 0.01))
    ox, oy, oz = task.object_position
    pedestal = None
    if task.pedestal_height > 0:
        h = task.pedestal_height
        pedestal = static_box(
            c, (obj.size[0] / 2, obj.size[1] / 2, h / 2), (ox, oy, platform_z + h / 2)
        )
    jx, jy = rng.uniform(-PLACEMENT_JITTER_M, PLACEMENT_JITTER_M, size=2)
    yaw = math.radians(rng.uniform(-PLACEMENT_JITTER_YAW_DEG, PLACEMENT_JITTER_YAW_DEG))
    body = object_body(c, task, (ox + float(jx), oy + float(jy), oz), yaw)
    tx, ty, _ = task.target_position
    marker = c.createVisualShape(
        c.GEOM_CYLINDER, radius=0.006, length=0.001, rgbaColor=(0.9, 0.1, 0.1, 0.8)
    )
    c.createMultiBody(0, -1, marker, (tx, ty, platform_z + 0.0005))
    return TaskBodies(platform=platform, pedestal=pedestal, object=body)


def load_gantry(c: Any, geometry: GrasperGeometry) -> GantryBody:
    """Write the grasper URDF to a temporary file, load it fixed, and name its joints."""
    ws = DEFAULT_WORKSPACE
    reach = tuple(zip(ws.lower, ws.upper, strict=True))
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "gantry_grasper.urdf"
        path.write_text(gantry_urdf(geometry, reach))
        with stdout_to_stderr():
            body = int(c.loadURDF(str(path), useFixedBase=True))
    names = {c.getJointInfo(body, j)[1].decode(): j for j in range(c.getNumJoints(body))}
    return GantryBody(
        body=body,
        carriage_joints=[names["x"], names["y"], names["z"]],
        mount_joints=[names[f"muscle_{k}"] for k in range(3)],
        pad_joints=[names[f"jaw_{k}"] for k in range(3)],
    )
