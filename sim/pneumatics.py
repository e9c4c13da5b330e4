"""Pneumatic dynamics the paper left out: the muscle and jaw pressures lag their set-points.

Each chamber follows ``devices.regulator.chamber``: a first-order lag toward its set-point
with a flow cap, the same model the virtual regulator uses (muscle: tau 2.0 s inflating,
1.5 s deflating, at most 2 psi/s; jaws: tau 0.3 s, at most 3 psi/s). With these values the
paper's cube task takes 28 s of sim time against the paper's 37.1 s (the gantry keeps the
CR-10's 5 mm/s on Z; the instantaneous model gives 20 s). The jaws inflate to 1 psig once
at connect and are then held closed, as on the hardware.

``PneumaticLag(enabled=False)`` is the paper's instantaneous model: the pressure equals
its set-point at once.
"""

from __future__ import annotations

from devices.regulator.chamber import LagParameters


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
        self.pressure = self.params.approach(self.pressure, self.setpoint, dt)
        return self.pressure
