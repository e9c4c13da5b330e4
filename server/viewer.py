"""The viser 3D view of the rig, built from the simulation's own URDF and geometry.

The gantry and grasper are ``sim.grasper_urdf.gantry_urdf`` loaded through yourdfpy and
``viser.extras.ViserUrdf`` (the same file PyBullet loads, so the view and the physics
cannot drift apart); the platform, the muscle ring at its current radius, the object and
the target follow ``sim``'s dimensions. A GUI panel shows the trial, the phase, the
command neurons and the four pressures, and a time slider replays a stored trial.

viser runs its own server thread on the host the supervisor gives it: always 127.0.0.1,
since the view has no access control of its own. viser silently moves to the next port
when the asked one is taken, so the real port is read back and published in ``GET /rig``.
Updates come from the rig links' threads (one per rig process) and are throttled to
``MAX_RATE_HZ``; a live step always wins over a replay.
"""

from __future__ import annotations

import bisect
import io
import threading
import time
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import viser
import yourdfpy
from viser.extras import ViserUrdf

from controllers import GrasperController
from devices.rig import DEFAULT_WORKSPACE, Workspace
from server.viewer_panel import ViewerPanel
from sim.bodies import BED_HALF_WIDTH_M
from sim.geometry import DEFAULT_GEOMETRY
from sim.grasper_urdf import gantry_urdf

MAX_RATE_HZ = 20.0
RING_MM = 3.0


@dataclass
class ViewerState:
    """What the scene shows now, for the dashboard (``GET /viewer``) and the tests."""

    mode: str = "idle"
    trial_id: int | None = None
    t: float | None = None
    grasper: tuple[float, float, float] | None = None
    contraction_mm: float | None = None
    source: str = "server"
    revision: int = 0
    duration_s: float | None = None


class GantryViewer:
    def __init__(self, host: str, port: int, workspace: Workspace = DEFAULT_WORKSPACE) -> None:
        self.server = viser.ViserServer(host=host, port=port, verbose=False)
        self.host = host
        self.port = int(self.server.get_port())
        self.state = ViewerState()
        self._lock = threading.RLock()
        self._last_update = 0.0
        self._object: Any = None
        self._replay: list[dict[str, Any]] = []
        self._replay_t: list[float] = []
        self._names: list[str] = []
        self._live_names = list(GrasperController.load().activities)
        camera = self.server.initial_camera
        camera.up = (0.0, 0.0, 1.0)
        camera.look_at = (0.07, 0.07, -0.33)
        camera.position = (0.4, -0.45, -0.12)
        self._build(workspace)
        self.panel = ViewerPanel(self.server, self._on_slider)

    @property
    def url(self) -> str:
        return f"http://{self.host}:{self.port}"

    def _build(self, ws: Workspace) -> None:
        scene = self.server.scene
        reach = tuple(zip(ws.lower, ws.upper, strict=True))
        urdf = yourdfpy.URDF.load(io.StringIO(gantry_urdf(DEFAULT_GEOMETRY, reach)))
        self._urdf = ViserUrdf(self.server, urdf, root_node_name="/gantry")
        self._joints = list(self._urdf.get_actuated_joint_names())
        x0, x1, z1 = ws.lower[0], ws.upper[0], ws.upper[2]
        self._bed = scene.add_box(
            "/platform",
            color=(150, 150, 150),
            dimensions=(2 * BED_HALF_WIDTH_M, 2 * BED_HALF_WIDTH_M, 0.02),
            position=(0.0, 0.0, -0.335 - 0.0172 - 0.01),
        )
        self._bridge = scene.add_box(
            "/frame/bridge",
            color=(60, 60, 160),
            dimensions=(x1 - x0, 0.02, 0.02),
            position=((x0 + x1) / 2, 0.0, z1 - 0.05),
        )
        self._stem = scene.add_box(
            "/frame/stem", color=(60, 60, 160), dimensions=(0.015, 0.015, 0.1)
        )
        self._ring = scene.add_cylinder(
            "/muscle",
            radius=DEFAULT_GEOMETRY.muscle_radius_mm / 1000,
            height=0.012,
            color=(200, 120, 40),
            opacity=0.45,
        )
        self._target = scene.add_cylinder(
            "/target", radius=0.006, height=0.001, color=(230, 30, 30), opacity=0.8
        )
        self._pose((0.0, 0.0, z1 - 0.1), 0.0)

    def show_task(self, obj: dict[str, Any], object_position: Any, target_position: Any) -> None:
        """Place the trial's object, the target marker and the platform under them."""
        scene = self.server.scene
        if self._object is not None:
            self._object.remove()
        sx, sy, sz = obj["size"]
        colour = (200, 40, 40)
        if obj["shape"] == "sphere":
            self._object = scene.add_icosphere("/object", radius=sx / 2, color=colour)
        elif obj["shape"] == "cylinder":
            self._object = scene.add_cylinder("/object", radius=sx / 2, height=sz, color=colour)
        else:
            self._object = scene.add_box("/object", color=colour, dimensions=(sx, sy, sz))
        self._object.position = tuple(object_position)
        tx, ty, tz = target_position
        platform_z = tz - sz / 2
        self._target.position = (tx, ty, platform_z + 0.0005)
        self._bed.position = (0.0, 0.0, platform_z - 0.01)

    def _pose(self, grasper: tuple[float, float, float], contraction_mm: float) -> None:
        x, y, z = grasper
        cfg = {"x": x, "y": y, "z": z}
        for k in range(3):
            cfg[f"muscle_{k}"] = contraction_mm / 1000
        self._urdf.update_cfg(np.array([cfg.get(name, 0.0) for name in self._joints]))
        top = self._bridge.position[2]
        self._bridge.position = (self._bridge.position[0], y, top)
        self._stem.position = (x, y, (z + top) / 2)
        self._stem.scale = (1.0, 1.0, max(abs(top - z) / 0.1, 0.01))
        radius = DEFAULT_GEOMETRY.muscle_radius_mm / 1000 - contraction_mm / 1000
        self._ring.position = (x, y, z)
        self._ring.scale = (radius / (DEFAULT_GEOMETRY.muscle_radius_mm / 1000),) * 2 + (1.0,)

    def _show(self, step: dict[str, Any], names: list[str] | None) -> None:
        grasper = (step["x_g"], step["y_g"], step["z_g"])
        with self.server.atomic():
            self._pose(grasper, step["contraction_mm"])
            if self._object is not None and step.get("obj_x") is not None:
                self._object.position = (step["obj_x"], step["obj_y"], step["obj_z"])
        self.panel.show(self.state.trial_id, step, names)
        self.state.t = step["t"]
        ring = self._ring.position
        self.state.grasper = (float(ring[0]), float(ring[1]), float(ring[2]))
        self.state.contraction_mm = step["contraction_mm"]
        self.state.revision += 1

    def show_step(self, step: dict[str, Any], *, force: bool = False) -> None:
        """A live step from the control loop (throttled unless ``force``)."""
        now = time.monotonic()
        if not force and now - self._last_update < 1.0 / MAX_RATE_HZ:
            return
        self._last_update = now
        with self._lock:
            if self.state.mode != "live":
                self.state = ViewerState(mode="live", revision=self.state.revision)
            self._show(step, self._live_names)

    def load_replay(
        self, trial_id: int, steps: list[dict[str, Any]], names: list[str], task: dict[str, Any]
    ) -> None:
        """Show a stored trial; ``seek`` and the GUI slider then move through it."""
        with self._lock:
            if task:
                self.show_task(task["object"], task["object_position"], task["target_position"])
            self._replay, self._replay_t, self._names = steps, [s["t"] for s in steps], names
            duration = self._replay_t[-1] if steps else 0.0
            self.state = ViewerState(
                mode="replay", trial_id=trial_id, duration_s=duration, revision=self.state.revision
            )
            self.panel.set_range(duration)

    def seek(self, t: float, source: str = "dashboard") -> None:
        """Move the replay to the last step at or before ``t``."""
        with self._lock:
            if self.state.mode != "replay" or not self._replay:
                return
            k = max(bisect.bisect_right(self._replay_t, t) - 1, 0)
            self.state.source = source
            self._show(self._replay[k], self._names)
            if source != "viewer":
                self.panel.set_time(self._replay_t[k])

    def _on_slider(self, t: float) -> None:
        self.seek(t, source="viewer")

    def snapshot(self) -> dict[str, Any]:
        with self._lock:
            return asdict(self.state)

    def stop(self) -> None:
        self.server.stop()
