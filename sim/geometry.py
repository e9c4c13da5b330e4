"""Dimensions of the simulated grasper and the object sizes they can handle.

The closure muscle is a ring of radius 46.5 mm (deflated) that contracts radially by up to
19 mm (SPEC 3). Each of the three jaws (120 deg apart) is 12.5 mm thick, so its face lies
34 mm from the axis when the muscle is deflated and 15 mm at full contraction. The jaw
face is a rigid pad 20 mm wide and 14 mm tall whose indentation ``l`` is a prismatic joint
(see ``sim.scene``); its cavity is a closed volume whose pressure rises with ``l``
(``JawPressureModel``).

Graspable objects follow from these numbers and from the controller's hover height
h = 3 cm (docs/controller.md):

- fits: the object's circumradius in x-y is at most the open face radius minus 2.5 mm, so
  the pads descend around it at any yaw;
- grips: its inradius in x-y is at least the closed face radius plus the indentation at
  which all three jaws report the 15 N grip force, plus 0.5 mm;
- height: at least the pad height plus 2 mm, so the pads stay above the platform when the
  grasper reaches the object's centre; at most ``2 (h - pad_height/2 - 3 mm)`` so that the
  pads pass 3 mm above the object while the grasper hovers towards it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from devices.calibration import JawCalibration

HOVER_HEIGHT_M = 0.03
"""The controller's hover/lift height h (docs/controller.md)."""
GRIP_FORCE_N = 15.0
"""The controller's grip threshold: all three jaw forces above it (docs/controller.md)."""
ATMOSPHERE_PSI = 14.696


@dataclass(frozen=True, slots=True)
class JawPressureModel:
    """Jaw cavity pressure as a function of indentation: isothermal compression.

    With the valves closed the cavity holds a fixed amount of air; pressing the face in by
    ``l`` shrinks the volume ``A d`` to ``A (d - l)``, so the absolute pressure scales by
    ``d / (d - l)``. With the effective cavity depth d = 20 mm a jaw closed at 1 psig reads
    3.8 psig at 3 mm, where Eq. 7 gives 15.7 N: the hardware's 5 N/psig proxy would read
    13.9 N there, so the two force paths agree to about 10 %.
    """

    cavity_depth_mm: float = 20.0

    def pressure(self, base_psig: float, indentation_mm: float) -> float:
        l_mm = min(max(indentation_mm, 0.0), 0.95 * self.cavity_depth_mm)
        d = self.cavity_depth_mm
        return (base_psig + ATMOSPHERE_PSI) * d / (d - l_mm) - ATMOSPHERE_PSI


@dataclass(frozen=True, slots=True)
class GrasperGeometry:
    muscle_radius_mm: float = 46.5
    max_contraction_mm: float = 19.0
    jaw_thickness_mm: float = 12.5
    pad_width_mm: float = 20.0
    pad_height_mm: float = 14.0
    pad_depth_mm: float = 6.0
    """Radial thickness of the rigid pad body (its face is what touches the object)."""
    max_indentation_mm: float = 10.0
    """Hard stop of the pad joint: the jaw is squeezed flat."""
    jaw_angles_deg: tuple[float, float, float] = (0.0, 120.0, 240.0)

    @property
    def open_face_radius_mm(self) -> float:
        return self.muscle_radius_mm - self.jaw_thickness_mm

    @property
    def closed_face_radius_mm(self) -> float:
        return self.open_face_radius_mm - self.max_contraction_mm

    @property
    def jaw_angles_rad(self) -> tuple[float, float, float]:
        a, b, c = (math.radians(v) for v in self.jaw_angles_deg)
        return (a, b, c)


def grip_indentation_mm(
    jaw: JawCalibration, pressure_model: JawPressureModel, base_psig: float = 1.0
) -> float:
    """Smallest indentation at which a jaw closed at ``base_psig`` reports the grip force."""
    lo, hi = 0.0, 0.9 * pressure_model.cavity_depth_mm
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if jaw.force(pressure_model.pressure(base_psig, mid), mid) > GRIP_FORCE_N:
            hi = mid
        else:
            lo = mid
    return hi


@dataclass(frozen=True, slots=True)
class GraspableRange:
    """Size limits of graspable objects, millimetres (see the module docstring)."""

    max_circumradius_mm: float
    min_inradius_mm: float
    min_height_mm: float
    max_height_mm: float

    @classmethod
    def of(
        cls,
        geometry: GrasperGeometry,
        jaw: JawCalibration,
        pressure_model: JawPressureModel,
    ) -> GraspableRange:
        grip = grip_indentation_mm(jaw, pressure_model)
        hover_clearance_mm = 1000 * HOVER_HEIGHT_M - geometry.pad_height_mm / 2 - 3.0
        return cls(
            max_circumradius_mm=geometry.open_face_radius_mm - 2.5,
            min_inradius_mm=geometry.closed_face_radius_mm + grip + 0.5,
            min_height_mm=geometry.pad_height_mm + 2.0,
            max_height_mm=2 * hover_clearance_mm,
        )


DEFAULT_GEOMETRY = GrasperGeometry()
DEFAULT_PRESSURE_MODEL = JawPressureModel()
DEFAULT_RANGE = GraspableRange.of(DEFAULT_GEOMETRY, JawCalibration(), DEFAULT_PRESSURE_MODEL)
