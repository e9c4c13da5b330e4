"""A pick-and-place task: the object, where it starts, where it goes, and the run settings.

``TaskSpec`` fields (metres in the controller frame: bed centre x = y = 0, gantry origin
z = 0, z negative below; positions are object CENTRES):

- ``object``: an ``ObjectSpec`` (``sim.objects``);
- ``object_position``, ``target_position``: ``(x, y, z)``;
- ``start_position``: the grasper reference point at t = 0 (``default_start`` when the
  user gives none: the CLI and the server share it);
- ``seed``: drives the small placement jitter and the pressure-sensor noise;
- ``pneumatics``: ``True`` for the pneumatic lag model, ``False`` for the paper's
  instantaneous muscle.

The world follows from the task: the platform (bed) surface lies at
``target_z - height/2`` so the placed object rests on it; an object that starts higher
stands on a pedestal block of the missing height (the paper's cube starts 2 cm above its
target). An object below the platform is an error. ``validate()`` raises a ``TaskError``
subclass naming the field before anything is built.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from devices.rig import DEFAULT_WORKSPACE, Workspace
from sim.errors import InvalidObject, InvalidPosition, TaskError
from sim.geometry import DEFAULT_GEOMETRY, DEFAULT_RANGE, HOVER_HEIGHT_M, GraspableRange
from sim.objects import PRESETS, ObjectSpec, Vec3, preset

PAPER_OBJECT_POSITION: Vec3 = (0.0, 0.0, -0.315)
PAPER_TARGET_POSITION: Vec3 = (0.15, 0.15, -0.335)
START_OFFSET_M = 0.10
"""The default start lies this far from the object in x and in y (beyond th1 = 8 cm)."""
PEDESTAL_TOLERANCE_M = 1e-4
"""An object less than this above the platform simply rests on it."""


def default_start(object_position: Vec3, workspace: Workspace = DEFAULT_WORKSPACE) -> Vec3:
    """The grasper's start when none is given: hovering 10 cm beside the object in x and y.

    The paper's start relative to its cube (3 cm above the centre, so the jaws clear it,
    and more than 8 cm away, so phase I happens), mirrored on an axis where it would leave
    the bed.
    """
    x, y, z = object_position
    lo, hi = workspace.lower, workspace.upper
    sx = x - START_OFFSET_M if x - START_OFFSET_M >= lo[0] else x + START_OFFSET_M
    sy = y - START_OFFSET_M if y - START_OFFSET_M >= lo[1] else y + START_OFFSET_M
    return (sx, sy, min(z + HOVER_HEIGHT_M, hi[2]))


DEFAULT_START_POSITION: Vec3 = default_start(PAPER_OBJECT_POSITION)
"""(-0.10, -0.10, -0.285): the paper task's start."""


@dataclass(frozen=True, slots=True)
class TaskSpec:
    object: ObjectSpec = field(default_factory=lambda: PRESETS["cube"])
    object_position: Vec3 = PAPER_OBJECT_POSITION
    target_position: Vec3 = PAPER_TARGET_POSITION
    start_position: Vec3 = DEFAULT_START_POSITION
    seed: int = 0
    pneumatics: bool = True

    @property
    def platform_z(self) -> float:
        """Height of the bed surface: the placed object rests on it."""
        return self.target_position[2] - self.object.height / 2

    @property
    def pedestal_height(self) -> float:
        """Height of the block the object starts on (0 when it starts on the platform)."""
        gap = self.object_position[2] - self.object.height / 2 - self.platform_z
        return gap if gap > PEDESTAL_TOLERANCE_M else 0.0

    def validate(
        self,
        workspace: Workspace = DEFAULT_WORKSPACE,
        graspable: GraspableRange = DEFAULT_RANGE,
    ) -> None:
        """Raise a ``TaskError`` subclass if the task cannot run; return ``None`` if it can."""
        self.object.validate(graspable)
        for name, p in (
            ("object_position", self.object_position),
            ("target_position", self.target_position),
            ("start_position", self.start_position),
        ):
            if len(p) != 3 or not all(math.isfinite(v) for v in p):
                raise InvalidPosition(f"{name} must be three finite numbers, got {p}")
        r = self.object.circumradius_xy
        for name, (x, y, z) in (
            ("object_position", self.object_position),
            ("target_position", self.target_position),
        ):
            lo, hi = workspace.lower, workspace.upper
            if not (lo[0] + r <= x <= hi[0] - r and lo[1] + r <= y <= hi[1] - r):
                raise InvalidPosition(
                    f"{name} ({x:.3f}, {y:.3f}) puts the object off the bed"
                    f" (x, y within [{lo[0] + r:.3f}, {hi[0] - r:.3f}] m for this object)"
                )
            if not (lo[2] <= z and z + HOVER_HEIGHT_M <= hi[2]):
                raise InvalidPosition(
                    f"{name} z = {z:.3f} m is out of the gantry's reach"
                    f" ({lo[2]:.3f} .. {hi[2] - HOVER_HEIGHT_M:.3f} m)"
                )
        if self.object_position[2] - self.object.height / 2 < self.platform_z - 1e-9:
            raise InvalidPosition(
                f"object_position z = {self.object_position[2]:.4f} m is below the platform:"
                f" the platform surface is at target z - height/2 = {self.platform_z:.4f} m"
            )
        if self.pedestal_height > 0:
            clearance = r + DEFAULT_GEOMETRY.muscle_radius_mm / 1000 + 0.005
            dx = self.target_position[0] - self.object_position[0]
            dy = self.target_position[1] - self.object_position[1]
            if max(abs(dx), abs(dy)) < clearance:
                raise InvalidPosition(
                    f"target_position is within {clearance:.3f} m of the object's pedestal"
                    " (the object starts above the platform): move it further away"
                )
        if not workspace.contains(self.start_position):
            raise InvalidPosition(
                f"start_position {self.start_position} is outside the gantry workspace"
            )
        hover_z = self.object_position[2] + HOVER_HEIGHT_M
        if self.start_position[2] < hover_z - 1e-3:
            raise InvalidPosition(
                f"start_position z = {self.start_position[2]:.3f} m is below the hover height"
                f" {hover_z:.3f} m (object z + {HOVER_HEIGHT_M} m): the jaws would hit the object"
            )

    def to_dict(self) -> dict[str, Any]:
        return {
            "object": {
                "shape": self.object.shape,
                "size": list(self.object.size),
                "mass_kg": self.object.mass_kg,
                "friction": self.object.friction,
            },
            "object_position": list(self.object_position),
            "target_position": list(self.target_position),
            "start_position": list(self.start_position),
            "seed": self.seed,
            "pneumatics": self.pneumatics,
        }

    @classmethod
    def from_options(
        cls,
        *,
        object: str | ObjectSpec = "cube",
        mass_kg: float | None = None,
        size: Vec3 | None = None,
        friction: float | None = None,
        object_position: Vec3 = PAPER_OBJECT_POSITION,
        target_position: Vec3 = PAPER_TARGET_POSITION,
        start_position: Vec3 | None = None,
        seed: int = 0,
        pneumatics: bool = True,
        workspace: Workspace = DEFAULT_WORKSPACE,
    ) -> TaskSpec:
        """A validated task from a preset name (or spec) plus overrides, as the CLI takes them.

        Without ``start_position`` the grasper starts at ``default_start(object_position)``.
        """
        base = preset(object) if isinstance(object, str) else object
        obj_pos = _vec3("object_position", object_position)
        start = default_start(obj_pos, workspace) if start_position is None else start_position
        task = cls(
            object=base.with_overrides(mass_kg=mass_kg, size=size, friction=friction),
            object_position=obj_pos,
            target_position=_vec3("target_position", target_position),
            start_position=_vec3("start_position", start),
            seed=int(seed),
            pneumatics=bool(pneumatics),
        )
        task.validate(workspace)
        return task

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> TaskSpec:
        """Inverse of ``to_dict``; ``object`` may also be a preset name. Raises ``TaskError``."""
        known = {"object", "object_position", "target_position", "start_position", "seed",
                 "pneumatics"}  # fmt: skip
        unknown = set(data) - known
        if unknown:
            raise TaskError(f"unknown task fields: {', '.join(sorted(unknown))}")
        raw = data.get("object", "cube")
        if isinstance(raw, dict):
            try:
                spec = ObjectSpec(
                    shape=raw["shape"],
                    size=_vec3("object.size", raw["size"]),
                    mass_kg=float(raw["mass_kg"]),
                    friction=float(raw.get("friction", 0.75)),
                )
            except (KeyError, TypeError, ValueError) as exc:
                raise InvalidObject(
                    f"object needs shape, size [x, y, z], mass_kg (and friction): {exc}"
                ) from None
        elif isinstance(raw, str):
            spec = preset(raw)
        else:
            raise InvalidObject("object must be a preset name or {shape, size, mass_kg, friction}")
        defaults = cls()
        return cls.from_options(
            object=spec,
            object_position=data.get("object_position", defaults.object_position),
            target_position=data.get("target_position", defaults.target_position),
            start_position=data.get("start_position"),
            seed=data.get("seed", 0),
            pneumatics=data.get("pneumatics", True),
        )


def _vec3(name: str, value: Any) -> Vec3:
    try:
        x, y, z = (float(v) for v in value)
    except (TypeError, ValueError):
        raise InvalidPosition(f"{name} must be three numbers (metres), got {value!r}") from None
    return (x, y, z)
