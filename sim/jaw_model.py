"""The force law of a simulated jaw: Eq. 7 at its closed cavity's pressure, ramped in at contact.

A jaw's cavity is closed once it has been inflated (``JawPressureModel``), so its pressure
rises as the face is pressed in by ``l``; the face pushes back with Eq. 7 at that pressure
(``JawCalibration``). Eq. 7 is not zero at l = 0 (inflated faces bulge: 3 N at 1 psig), so
the force ramps in linearly over the first ``onset_mm`` of indentation: a free pad does
not preload its mount, and the force starts from zero at first contact.

The scene applies ``force`` to the pad joint and reports the same value as the jaw's
contact force, so small forces (and the 0.5 N release threshold) mean what they say.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from devices.calibration import JawCalibration
from sim.geometry import DEFAULT_PRESSURE_MODEL, JawPressureModel
from sim.physics_params import PAD_ONSET_MM


@dataclass(frozen=True, slots=True)
class JawModel:
    calibration: JawCalibration = field(default_factory=JawCalibration)
    cavity: JawPressureModel = DEFAULT_PRESSURE_MODEL
    onset_mm: float = PAD_ONSET_MM

    def pressure(self, held_psig: float, indentation_mm: float) -> float:
        """Cavity pressure (psig) of a jaw held at ``held_psig`` and pressed in by l mm."""
        return self.cavity.pressure(held_psig, indentation_mm)

    def onset(self, indentation_mm: float) -> float:
        """0 at l <= 0, rising linearly to 1 at ``onset_mm``."""
        return min(max(indentation_mm / self.onset_mm, 0.0), 1.0)

    def force(self, held_psig: float, indentation_mm: float) -> float:
        """Inward force (N) of the face: Eq. 7 at the cavity pressure, times the onset ramp."""
        ramp = self.onset(indentation_mm)
        if ramp == 0.0:
            return 0.0
        pressure = self.cavity.pressure(held_psig, indentation_mm)
        return ramp * self.calibration.force(pressure, indentation_mm)
