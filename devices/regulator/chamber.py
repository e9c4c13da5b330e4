"""How a chamber's air follows what its valves connect it to: a first-order lag with a flow cap.

One model serves the simulation (``sim.pneumatics``) and the virtual regulator, so that
the virtual rig's muscle and jaws fill as slowly as the simulated ones and a trial over
the virtual firmwares meets the object when the simulated trial does. The pressure moves
toward its goal with time constant ``tau_inflate_s`` when rising and ``tau_deflate_s``
when falling, at most ``max_rate_psi_s`` (the valves pass a limited flow). Defaults:

- closure muscle: tau 2.0 s inflating, 1.5 s deflating, at most 2 psi/s: a full
  contraction (9.53 psig) takes about 5 s and the jaws let go of an object about 2 s after
  the release command. The paper saw this on its rig (contact made and lost more slowly
  than in its instantaneous simulation, the lift starting before the muscle was fully
  pressurised).
- jaws: tau 0.3 s both ways, at most 3 psi/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class LagParameters:
    tau_inflate_s: float
    tau_deflate_s: float
    max_rate_psi_s: float

    def approach(self, pressure: float, goal: float, dt: float) -> float:
        """The pressure ``dt`` seconds later, moving from ``pressure`` toward ``goal``."""
        error = goal - pressure
        tau = self.tau_inflate_s if error > 0 else self.tau_deflate_s
        change = error * (1.0 - math.exp(-dt / tau))
        cap = self.max_rate_psi_s * dt
        return pressure + min(max(change, -cap), cap)


MUSCLE_LAG = LagParameters(tau_inflate_s=2.0, tau_deflate_s=1.5, max_rate_psi_s=2.0)
JAW_LAG = LagParameters(tau_inflate_s=0.3, tau_deflate_s=0.3, max_rate_psi_s=3.0)
