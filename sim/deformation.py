"""Harm done to the object by the jaws: crushing (fragile objects) and permanent dents.

Both are judged from the jaw contact forces the rig reports each control step; the
controller never sees an object's crush force or yield force.

- Fragile (``crush_force_n``): the object breaks the first step any jaw presses on it with
  more than its crush force.
- Plastically deformable (``yield_force_n``, ``hardening_n_per_mm``): a rigid, linearly
  hardening plastic contact under each jaw. A jaw force F above the yield force leaves a
  permanent dent of depth (F - F_yield) / hardening; the dent only grows, set by the
  largest force that jaw has applied so far, and never recovers when the force drops.
  The episode's ``deformation_mm`` is the deepest dent: 0 without contact or below yield.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from sim.objects import ObjectSpec


@dataclass(slots=True)
class ObjectHarm:
    """Tracks crushing and plastic indentation of one object over an episode."""

    crush_force_n: float | None = None
    yield_force_n: float | None = None
    hardening_n_per_mm: float = 1.0
    indentation_mm: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    crushed_by: tuple[int, float] | None = None
    """(jaw 1..3, force N) of the press that broke the object, once it broke."""

    @classmethod
    def of(cls, obj: ObjectSpec | None) -> ObjectHarm:
        if obj is None:
            return cls()
        return cls(obj.crush_force_n, obj.yield_force_n, obj.hardening_n_per_mm)

    def update(self, forces: Sequence[float]) -> None:
        """Account for one step's jaw contact forces (newtons)."""
        if self.yield_force_n is not None:
            for k, f in enumerate(forces):
                depth = (f - self.yield_force_n) / self.hardening_n_per_mm
                if depth > self.indentation_mm[k]:
                    self.indentation_mm[k] = depth
        if self.crush_force_n is not None and self.crushed_by is None:
            worst = max(range(len(forces)), key=lambda k: forces[k])
            if forces[worst] > self.crush_force_n:
                self.crushed_by = (worst + 1, float(forces[worst]))

    @property
    def deformation_mm(self) -> float:
        """The deepest permanent dent, mm (0 for objects that do not deform)."""
        return max(self.indentation_mm)

    def crush_reason(self) -> str | None:
        """Why the object broke (``crushed ...``), or ``None`` while it is whole."""
        if self.crushed_by is None:
            return None
        jaw, force = self.crushed_by
        return (
            f"jaw {jaw} pressed {force:.1f} N, above the object's crush force"
            f" {self.crush_force_n:g} N"
        )
