"""The object library: shapes, sizes, masses and frictions the simulated grasper can pick.

``ObjectSpec`` fields (SI units):

- ``shape``: ``"box"``, ``"cylinder"`` (upright) or ``"sphere"``;
- ``size``: ``(x, y, z)`` extents in metres; a cylinder is ``(diameter, diameter, height)``,
  a sphere ``(diameter, diameter, diameter)``;
- ``mass_kg``; ``friction``: the object/jaw (and object/platform) friction coefficient;
- ``crush_force_n`` (fragile objects): the jaw force that breaks it, ``None``: unbreakable;
- ``yield_force_n``, ``hardening_n_per_mm`` (plastically deformable objects): above the yield
  force a jaw leaves a permanent dent of (F - yield) / hardening mm (``sim.deformation``).

Presets: ``cube`` is the paper's simulated cube (1 kg, 39 x 39 x 34.5 mm, mu 0.75);
``box``, ``cylinder`` and ``sphere`` are mid-range examples; ``fig8-i`` .. ``fig8-vi`` carry
the masses of the paper's Fig. 8 objects (58, 706, 328, 497, 62, 62.9 g). The paper gives
no dimensions for those, so their shapes and sizes are ours, chosen inside the graspable
range of ``sim.geometry``. ``egg`` is fragile (crush force 24 N), ``dough`` deforms plastically
(yield 8 N, hardening 4 N/mm); both are light enough that friction holds them at the grip.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Literal, get_args

from sim.errors import InvalidObject, ObjectDoesNotFit, UnknownPreset
from sim.geometry import DEFAULT_RANGE, GraspableRange

Shape = Literal["box", "cylinder", "sphere"]
SHAPES: tuple[str, ...] = get_args(Shape)
Vec3 = tuple[float, float, float]


@dataclass(frozen=True, slots=True)
class ObjectSpec:
    shape: Shape
    size: Vec3
    mass_kg: float
    friction: float = 0.75
    crush_force_n: float | None = None
    yield_force_n: float | None = None
    hardening_n_per_mm: float = 4.0

    @property
    def height(self) -> float:
        return self.size[2]

    @property
    def circumradius_xy(self) -> float:
        """Largest distance of the object's outline from its axis, metres."""
        if self.shape == "box":
            return 0.5 * math.hypot(self.size[0], self.size[1])
        return 0.5 * self.size[0]

    @property
    def inradius_xy(self) -> float:
        """Smallest distance of the object's outline from its axis, metres."""
        if self.shape == "box":
            return 0.5 * min(self.size[0], self.size[1])
        return 0.5 * self.size[0]

    def validate(self, graspable: GraspableRange = DEFAULT_RANGE) -> None:
        """Raise ``InvalidObject`` or ``ObjectDoesNotFit`` unless the grasper can pick this."""
        if self.shape not in SHAPES:
            raise InvalidObject(f"shape must be one of {', '.join(SHAPES)}, got {self.shape!r}")
        if len(self.size) != 3 or not all(math.isfinite(s) and s > 0 for s in self.size):
            raise InvalidObject(f"size must be three positive lengths in metres, got {self.size}")
        if not (math.isfinite(self.mass_kg) and self.mass_kg > 0):
            raise InvalidObject(f"mass must be positive, got {self.mass_kg} kg")
        if not (math.isfinite(self.friction) and 0.0 <= self.friction <= 2.0):
            raise InvalidObject(f"friction must be within [0, 2], got {self.friction}")
        for label, value in (
            ("crush_force_n", self.crush_force_n),
            ("yield_force_n", self.yield_force_n),
            ("hardening_n_per_mm", self.hardening_n_per_mm),
        ):
            if value is not None and not (math.isfinite(value) and 0 < value <= 1000):
                raise InvalidObject(f"{label} must lie in (0, 1000], got {value}")
        x, y, z = self.size
        if self.shape == "cylinder" and not math.isclose(x, y, rel_tol=1e-6):
            raise InvalidObject(
                f"a cylinder's size is (diameter, diameter, height), got {self.size}"
            )
        if self.shape == "sphere" and not (
            math.isclose(x, y, rel_tol=1e-6) and math.isclose(x, z, rel_tol=1e-6)
        ):
            raise InvalidObject(
                f"a sphere's size is (diameter, diameter, diameter), got {self.size}"
            )
        mm = 1000.0
        if self.circumradius_xy * mm > graspable.max_circumradius_mm:
            raise ObjectDoesNotFit(
                f"object too wide: {self.circumradius_xy * mm:.1f} mm from its axis, the open"
                f" jaws enclose at most {graspable.max_circumradius_mm:.1f} mm"
            )
        if self.inradius_xy * mm < graspable.min_inradius_mm:
            raise ObjectDoesNotFit(
                f"object too narrow: {self.inradius_xy * mm:.1f} mm from its axis, the jaws"
                f" reach the grip force only from {graspable.min_inradius_mm:.1f} mm"
            )
        if not graspable.min_height_mm <= z * mm <= graspable.max_height_mm:
            raise ObjectDoesNotFit(
                f"object height {z * mm:.1f} mm outside {graspable.min_height_mm:.1f}.."
                f"{graspable.max_height_mm:.1f} mm (the jaws must clear the platform when"
                " gripping and clear the object's top while hovering)"
            )

    def with_overrides(
        self,
        *,
        mass_kg: float | None = None,
        size: Vec3 | None = None,
        friction: float | None = None,
        crush_force_n: float | None = None,
        yield_force_n: float | None = None,
    ) -> ObjectSpec:
        return replace(
            self,
            mass_kg=self.mass_kg if mass_kg is None else mass_kg,
            size=self.size if size is None else size,
            friction=self.friction if friction is None else friction,
            crush_force_n=self.crush_force_n if crush_force_n is None else crush_force_n,
            yield_force_n=self.yield_force_n if yield_force_n is None else yield_force_n,
        )


PRESETS: dict[str, ObjectSpec] = {
    "cube": ObjectSpec("box", (0.039, 0.039, 0.0345), 1.0, 0.75),
    "box": ObjectSpec("box", (0.044, 0.040, 0.030), 0.3, 0.75),
    "cylinder": ObjectSpec("cylinder", (0.045, 0.045, 0.036), 0.5, 0.75),
    "sphere": ObjectSpec("sphere", (0.039, 0.039, 0.039), 0.2, 0.75),
    "fig8-i": ObjectSpec("sphere", (0.039, 0.039, 0.039), 0.058, 0.75),
    "fig8-ii": ObjectSpec("cylinder", (0.050, 0.050, 0.038), 0.706, 0.75),
    "fig8-iii": ObjectSpec("box", (0.045, 0.040, 0.035), 0.328, 0.75),
    "fig8-iv": ObjectSpec("cylinder", (0.055, 0.055, 0.032), 0.497, 0.75),
    "fig8-v": ObjectSpec("box", (0.040, 0.040, 0.036), 0.062, 0.75),
    "fig8-vi": ObjectSpec("cylinder", (0.040, 0.040, 0.036), 0.0629, 0.75),
    "egg": ObjectSpec("sphere", (0.040, 0.040, 0.040), 0.06, 0.75, crush_force_n=24.0),
    "dough": ObjectSpec("cylinder", (0.045, 0.045, 0.035), 0.15, 0.75, yield_force_n=8.0),
}
FIG8_PRESETS = ("fig8-i", "fig8-ii", "fig8-iii", "fig8-iv", "fig8-v", "fig8-vi")


def preset(name: str) -> ObjectSpec:
    """The preset called ``name`` (case-insensitive); ``UnknownPreset`` otherwise."""
    try:
        return PRESETS[name.strip().lower()]
    except KeyError:
        raise UnknownPreset(
            f"unknown object preset {name!r}; choose one of {', '.join(PRESETS)}"
        ) from None
