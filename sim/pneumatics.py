"""Pneumatic dynamics the paper left out: the muscle and jaw pressures lag their set-points.

A chamber's pressure moves toward its set-point as a first-order lag (time constant
``tau_inflate_s`` when rising, ``tau_deflate_s`` when falling) whose rate is capped at
``max_rate_psi_s`` (the regulator's valves pass a limited flow). Defaults:

- closure muscle: tau 2.0 s inflating, 1.5 s deflating, at most 2 psi/s, so a full
  contraction (9.53 psig) takes about 5 s and the jaws let go of an object about 2 s
  after the release command. The paper saw exactly this on the rig (contact made and lost
  more slowly than in its instantaneous simulation, the lift starting before the muscle
  was fully pressurised); with these values the paper's cube task takes 28 s of sim time
  against the paper's 37.1 s (the gantry keeps the CR-10's 5 mm/s on Z; the instantaneous
  model gives 20 s);
- jaws: tau 0.3 s both ways, at most 3 psi/s; they inflate to 1 psig once at connect and
  are then held closed, as on the hardware.

``PneumaticLag(enabled=False)`` is the paper's instantaneous model: the pressure equals
its set-point at once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class LagParameters:
    tau_inflate_s: float
    tau_deflate_s: float
    max_rate_psi_s: float


MUSCLE_LAG = LagParameters(tau_inflate_s=2.0, tau_deflate_s=1.5, max_rate_psi_s=2.0)
JAW_LAG = LagParameters(tau_inflate_s=0.3, tau_deflate_s=0.3, max_rate_psi_s=3.0)


class PressureLag:
    """One chamber's pressure, advanced in physics steps toward a set-point."""

    def __init__(self, params: LagParameters, enabled: bool = True, pressure: float = 0.0):
        self.params = params
        self.enabled = enabled
        self.pressure = pressure
        self.setpoint = pressure

    def step(self, dt: float) -> float:
        if not self.enabled:
            self.pressure = self.setpoint
            return self.pressure
        error = self.setpoint - self.pressure
        tau = self.params.tau_inflate_s if error > 0 else self.params.tau_deflate_s
        change = error * (1.0 - math.exp(-dt / tau))
        cap = self.params.max_rate_psi_s * dt
        self.pressure += min(max(change, -cap), cap)
        return self.pressure
