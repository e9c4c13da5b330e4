"""Calibration models of the soft grasper: jaw force (Eq. 7), muscle pressure (Eq. 9), force proxy.

These are physical facts shared by the drivers, the virtual firmwares and the simulation,
so they live in the lowest hardware layer. Each model is a frozen dataclass of its fitted
coefficients so that a lab's own calibration profile can replace the paper's defaults.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from devices.errors import ConfigurationError


@dataclass(frozen=True, slots=True)
class JawCalibration:
    """Jaw reaction force F(P, l) = (a + b P^c) (d^(2P) l^2 + e^P l + f), Eq. 7 of the paper.

    P in psig, l (indentation) in mm, F in newtons. Characterised for P in 0..2.5 psig and
    l in 0..5 mm; outside that range the fit is extrapolated.
    """

    a: float = 0.0416
    b: float = 0.505
    c: float = 1.0647
    d: float = 0.179
    e: float = 0.891
    f: float = 5.4641
    profile_id: str = "paper-eq7"

    def force(self, pressure_psig: float, indentation_mm: float) -> float:
        p = max(pressure_psig, 0.0)
        lval = max(indentation_mm, 0.0)
        gain = self.a + self.b * p**self.c
        return gain * (self.d ** (2 * p) * lval**2 + self.e**p * lval + self.f)

    def stiffness(self, pressure_psig: float, indentation_mm: float) -> float:
        """dF/dl in N/mm (the derivative of Eq. 7; the paper's printed Eq. 8 is wrong)."""
        p = max(pressure_psig, 0.0)
        lval = max(indentation_mm, 0.0)
        gain = self.a + self.b * p**self.c
        return gain * (self.e**p + 2 * self.d ** (2 * p) * lval)


@dataclass(frozen=True, slots=True)
class MuscleCalibration:
    """Closure-muscle pressure for a radius decrease dr (mm), Eq. 9: a polynomial without constant.

    ``coefficients`` are for dr^6 .. dr^1. Valid for 0 <= dr <= ``max_contraction_mm``;
    inputs are clamped to that range. The inverse (pressure -> contraction) is monotone
    interpolation on a dense table, since the polynomial is monotonic on its valid range.
    """

    coefficients: tuple[float, ...] = (3.03e-6, -1.26e-4, 9.37e-4, 0.0217, -0.364, 2.075)
    max_contraction_mm: float = 19.0
    profile_id: str = "paper-eq9"

    def __post_init__(self) -> None:
        grid = np.linspace(0.0, self.max_contraction_mm, 2001)
        values = self._poly(grid)
        if np.any(np.diff(values) <= 0):
            raise ConfigurationError(
                f"muscle calibration {self.profile_id!r} is not monotonic"
                f" on 0..{self.max_contraction_mm} mm"
            )

    def _poly(self, dr: np.ndarray) -> np.ndarray:
        return np.polyval([*self.coefficients, 0.0], dr)

    @property
    def max_pressure_psig(self) -> float:
        return float(self._poly(np.array(self.max_contraction_mm)))

    def pressure_for(self, contraction_mm: float) -> float:
        """Pressure (psig) that gives a radial contraction, clamped to the valid range."""
        dr = min(max(contraction_mm, 0.0), self.max_contraction_mm)
        return float(self._poly(np.array(dr)))

    def contraction_for(self, pressure_psig: float) -> float:
        """Radial contraction (mm) reached at a pressure, clamped to the valid range."""
        grid = np.linspace(0.0, self.max_contraction_mm, 2001)
        return float(np.interp(pressure_psig, self._poly(grid), grid))


@dataclass(frozen=True, slots=True)
class ForceProxy:
    """Contact force from a jaw's pressure rise, as the hardware feeds it to the controller.

    F = gain * (P - baseline) when the rise exceeds ``threshold_psig``, else 0 (SPEC 3).
    """

    gain_n_per_psi: float = 5.0
    threshold_psig: float = 0.2
    baseline_psig: float = 1.0

    def force(self, pressure_psig: float) -> float:
        rise = pressure_psig - self.baseline_psig
        return self.gain_n_per_psi * rise if rise > self.threshold_psig else 0.0

    def pressure_for(self, force_n: float) -> float:
        """Inverse used by the virtual regulator: the jaw pressure that reports ``force_n``."""
        return self.baseline_psig + max(force_n, 0.0) / self.gain_n_per_psi
