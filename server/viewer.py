"""The viser 3D view of the rig: bed, gantry bridge, grasper with its jaws, object, target.

viser runs its own server thread on the host the supervisor gives it: always 127.0.0.1,
since the view has no access control of its own. viser silently moves to the next port
when the asked one is taken, so the real port is read back and published in ``GET /rig``.
Updates come from the control loop's thread and are throttled to ``MAX_RATE_HZ``.
"""

from __future__ import annotations

import math
import time
from typing import Any

import viser

from devices.rig import DEFAULT_WORKSPACE, Workspace

MAX_RATE_HZ = 20.0
MUSCLE_RADIUS_M = 0.0465
JAW_THICKNESS_M = 0.0125
JAW_ANGLES_RAD = (0.0, 2 * math.pi / 3, 4 * math.pi / 3)


class GantryViewer:
    def __init__(self, host: str, port: int, workspace: Workspace = DEFAULT_WORKSPACE) -> None:
        self.server = viser.ViserServer(host=host, port=port, verbose=False)
        self.host = host
        self.port = int(self.server.get_port())
        self._last_update = 0.0
        self._object: Any = None
        camera = self.server.initial_camera
        camera.up = (0.0, 0.0, 1.0)
        camera.look_at = (0.07, 0.07, -0.33)
        camera.position = (0.4, -0.45, -0.12)
        self._build(workspace)

    @property
    def url(self) -> str:
        return f"http://{self.host}:{self.port}"

    def _build(self, ws: Workspace) -> None:
        scene = self.server.scene
        (x0, y0, _), (x1, y1, z1) = ws.lower, ws.upper
        self._bed = scene.add_box(
            "/bed",
            color=(90, 90, 90),
            dimensions=(x1 - x0, y1 - y0, 0.004),
            position=((x0 + x1) / 2, (y0 + y1) / 2, -0.335 - 0.0172),
        )
        self._bridge = scene.add_box(
            "/gantry/bridge",
            color=(60, 60, 160),
            dimensions=(x1 - x0, 0.02, 0.02),
            position=((x0 + x1) / 2, 0.0, z1 - 0.05),
        )
        self._stem = scene.add_box(
            "/gantry/stem",
            color=(60, 60, 160),
            dimensions=(0.015, 0.015, 0.1),
            position=(0.0, 0.0, z1 - 0.1),
        )
        self._hub = scene.add_cylinder(
            "/grasper/muscle",
            radius=MUSCLE_RADIUS_M,
            height=0.02,
            color=(200, 120, 40),
            opacity=0.5,
            position=(0.0, 0.0, 0.0),
        )
        self._jaws = [
            scene.add_box(
                f"/grasper/jaw{i + 1}",
                color=(230, 200, 60),
                dimensions=(JAW_THICKNESS_M, 0.02, 0.014),
            )
            for i in range(3)
        ]
        self._target = scene.add_box(
            "/target", color=(40, 180, 80), dimensions=(0.04, 0.04, 0.002), opacity=0.6
        )

    def show_task(self, obj: dict[str, Any], object_position: Any, target_position: Any) -> None:
        """Place the trial's object and target (called when a trial starts)."""
        scene = self.server.scene
        if self._object is not None:
            self._object.remove()
        sx, sy, sz = obj["size"]
        if obj["shape"] == "sphere":
            self._object = scene.add_icosphere("/object", radius=sx / 2, color=(200, 40, 40))
        elif obj["shape"] == "cylinder":
            self._object = scene.add_cylinder(
                "/object", radius=sx / 2, height=sz, color=(200, 40, 40)
            )
        else:
            self._object = scene.add_box("/object", color=(200, 40, 40), dimensions=(sx, sy, sz))
        self._object.position = tuple(object_position)
        tx, ty, tz = target_position
        self._target.position = (tx, ty, tz - sz / 2)
        self._bed.position = (self._bed.position[0], self._bed.position[1], tz - sz / 2 - 0.002)

    def show_step(self, step: dict[str, Any], *, force: bool = False) -> None:
        now = time.monotonic()
        if not force and now - self._last_update < 1.0 / MAX_RATE_HZ:
            return
        self._last_update = now
        x, y, z = step["x_g"], step["y_g"], step["z_g"]
        with self.server.atomic():
            self._bridge.position = (self._bridge.position[0], y, self._bridge.position[2])
            self._stem.position = (x, y, (z + self._bridge.position[2]) / 2)
            self._stem.scale = (1.0, 1.0, max(abs(self._bridge.position[2] - z) / 0.1, 0.01))
            self._hub.position = (x, y, z + 0.015)
            radius = MUSCLE_RADIUS_M - JAW_THICKNESS_M / 2 - step["contraction_mm"] / 1000
            for jaw, angle in zip(self._jaws, JAW_ANGLES_RAD, strict=True):
                jaw.position = (x + radius * math.cos(angle), y + radius * math.sin(angle), z)
                jaw.wxyz = (math.cos(angle / 2), 0.0, 0.0, math.sin(angle / 2))
            if self._object is not None and step.get("obj_x") is not None:
                self._object.position = (step["obj_x"], step["obj_y"], step["obj_z"])

    def stop(self) -> None:
        self.server.stop()
