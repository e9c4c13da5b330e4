"""A non-recurrent baseline: the controller specification run directly, without neurons.

``ReferenceController`` steps ``layer_targets.reference_step``: exact thresholds (no
activation ramps), the phase sequence as a plain state machine (which any controller of
this task needs: the phase is its only memory) and the steady motor equations sent as they
are, with no motor time constant. It computes what the SNS is specified to compute but has
none of its dynamics, so it is the feed-forward reference the noise benchmark compares the
SNS with (``bench/noise.py``). It fits the episode runner's controller protocol.
"""

from __future__ import annotations

import numpy as np

from controllers.encoding import Thresholds
from controllers.grasper import PHASE_NAMES, MotorCommand, ObservationLike, as_readings
from controllers.grasper_design import COMMANDS
from controllers.layer_targets import Columns, reference_step


class ReferenceController:
    """The specification as a controller: reset, then one ``step`` per control period."""

    def __init__(self, thresholds: Thresholds | None = None) -> None:
        self.thresholds = thresholds if thresholds is not None else Thresholds()
        self.metadata: dict[str, object] = {"thresholds": self.thresholds.as_dict()}
        self._prev: Columns = {}
        self._phase = 1
        self.reset()

    def reset(self, phase: int = 1) -> None:
        self._prev = {c: np.array([1.0 if k == phase - 1 else 0.0]) for k, c in enumerate(COMMANDS)}
        self._phase = phase

    def step(self, observation: ObservationLike) -> MotorCommand:
        readings = np.array([as_readings(observation)], dtype=np.float64)
        self._prev, phase, cmd = reference_step(readings, self._prev, self.thresholds)
        self._phase = int(phase[0])
        x, y, z, jaw = cmd[0].tolist()
        return MotorCommand(x, y, z, jaw)

    @property
    def phase(self) -> int:
        return self._phase

    @property
    def phase_name(self) -> str:
        return PHASE_NAMES[self._phase - 1]

    @property
    def activities(self) -> dict[str, float]:
        """The command states (0 or 1) by name: the only state this controller has."""
        return {c: float(v[0]) for c, v in self._prev.items()}
