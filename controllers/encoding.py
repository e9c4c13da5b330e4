"""Task constants of the grasper controller and the affine encoding of its 12 inputs.

Readings enter the network as sensor currents proportional to an affine scaling of the
reading (they add to b = E_r + I / g_m in Eq. 5, so they act linearly). Every position
axis uses the same span so that differences keep their metric meaning:

    s = (p - POSITION_ORIGIN[axis]) / POSITION_SPAN_M   in [0, 1] over the encodable box
    s = F / FORCE_SPAN_N                                 for the jaw forces

The encodable box, x, y in [-0.3, 0.3] m and z in [-0.55, 0.05] m, holds the 510 x 510 x
510 mm workspace with a margin, including the lift and retract points h above it. Motor
neuron activities decode with the same map (Jaw_c: activity * 19 mm).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Final

import numpy as np
from numpy.typing import NDArray

from controllers.errors import ParameterError

TH1_M: Final = 0.08
"""Far threshold (Chebyshev distance), metres."""
TH2_M: Final = 0.01
"""Near threshold (Chebyshev distance), metres."""
HOVER_M: Final = 0.03
"""Lift / hover height h above the object and the target, metres."""
F_GRIP_N: Final = 15.0
"""Contact established when every jaw force exceeds this, newtons."""
F_RELEASE_N: Final = 0.5
"""Contact released when the total jaw force is below this, newtons."""
JAW_MAX_MM: Final = 19.0
"""Measured radial travel of the closure muscle: Jaw_c = 19 mm when the jaw closes."""


POSITION_ORIGIN: Final = np.array([-0.3, -0.3, -0.55])
POSITION_SPAN_M: Final = 0.6
FORCE_SPAN_N: Final = 30.0

POSITION_RAMP_M: Final = 0.0005
"""Width of a distance receptor's activation ramp, centred on its threshold."""
GRIP_RAMP_N: Final = 0.2
"""Width of a grip receptor's ramp, centred on F_grip."""
CONTACT_RAMP_N: Final = 0.1
"""Width of the contact receptor's ramp, centred on F_release (total force)."""

READINGS: Final = ("x_g", "y_g", "z_g", "x_o", "y_o", "z_o", "x_t", "y_t", "z_t", "F1", "F2", "F3")
"""Order of the 12 controller inputs (metres, newtons)."""

WORKSPACE_LOWER: Final = np.array([-0.255, -0.255, -0.51])
WORKSPACE_UPPER: Final = np.array([0.255, 0.255, 0.0])
"""The CR-10 S5 workspace in the controller frame (bed centre x = y = 0, gantry origin z = 0)."""

ENCODABLE_LOWER: Final = POSITION_ORIGIN
ENCODABLE_UPPER: Final = POSITION_ORIGIN + POSITION_SPAN_M

ENCODE_GAIN: Final = np.concatenate(
    [np.full(9, 1.0 / POSITION_SPAN_M), np.full(3, 1.0 / FORCE_SPAN_N)]
)
ENCODE_OFFSET: Final = np.concatenate([-np.tile(POSITION_ORIGIN, 3) / POSITION_SPAN_M, np.zeros(3)])
"""s = ENCODE_GAIN * reading + ENCODE_OFFSET, in READINGS order."""

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class Thresholds:
    """The task thresholds baked into a trained network (recorded in its metadata)."""

    th1_m: float = TH1_M
    th2_m: float = TH2_M
    hover_m: float = HOVER_M
    grip_n: float = F_GRIP_N
    release_n: float = F_RELEASE_N

    def __post_init__(self) -> None:
        if not 0 < self.th2_m < self.th1_m < 0.3:
            raise ParameterError(f"thresholds need 0 < th2 < th1 < 0.3 m, got {self}")
        if not 0 < self.hover_m <= 0.05:
            raise ParameterError(f"hover height h must lie in (0, 0.05] m, got {self.hover_m}")
        if not (0 < self.release_n < 3 * self.grip_n and self.grip_n < FORCE_SPAN_N):
            raise ParameterError(f"forces need 0 < release < 3 grip and grip < 30 N, got {self}")

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


def encode(readings: FloatArray) -> FloatArray:
    """Sensor currents s (..., 12) for readings (..., 12) in metres and newtons."""
    return np.asarray(readings, dtype=np.float64) * ENCODE_GAIN + ENCODE_OFFSET
