"""``GrasperController``: the trained SNS of docs/controller.md behind a small control API.

    ctl = GrasperController.load()          # shipped default (or a version name, a path)
    ctl.reset()                             # phase I
    cmd = ctl.step([x_g, y_g, z_g, x_o, y_o, z_o, x_t, y_t, z_t, F1, F2, F3])
    cmd.x_c, cmd.y_c, cmd.z_c, cmd.jaw_c    # metres, metres, metres, mm of contraction
    ctl.phase, ctl.phase_name, ctl.activities, ctl.weights_sha256

One ``step`` is one control period (dt = 0.1 s). On the first step after ``reset`` the
motor neurons start from the observed grasper position with the jaw open (a
proprioceptive initial state), so the first commands do not jump toward the encoding's
origin. ``BatchedGrasperController`` steps B independent controllers at once.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from controllers.encoding import (
    ENCODABLE_LOWER,
    ENCODABLE_UPPER,
    JAW_MAX_MM,
    POSITION_ORIGIN,
    POSITION_SPAN_M,
    READINGS,
    encode,
)
from controllers.errors import ObservationError, ParameterError
from controllers.grasp_modes import GraspMode
from controllers.grasper_design import COMMANDS, DT_S, MOTOR
from controllers.network import Layer
from controllers.runtime import CompiledNetwork
from controllers.versions import resolve
from controllers.weights_io import load_layers, read_metadata, thresholds_of

PHASE_NAMES = COMMANDS
"""Phase k (1..9) is PHASE_NAMES[k - 1], the name of its command neuron; 9 = done."""
_X0, _Y0, _Z0 = (float(v) for v in POSITION_ORIGIN)

_LOWER = np.concatenate([np.tile(ENCODABLE_LOWER, 3), np.full(3, -np.inf)])
_UPPER = np.concatenate([np.tile(ENCODABLE_UPPER, 3), np.full(3, np.inf)])
_XY_LO, _XY_HI = float(ENCODABLE_LOWER[0]), float(ENCODABLE_UPPER[0])
_Z_LO, _Z_HI = float(ENCODABLE_LOWER[2]), float(ENCODABLE_UPPER[2])
_SHAPE_HINT = "[x_g, y_g, z_g, x_o, y_o, z_o, x_t, y_t, z_t, F1, F2, F3]"


@dataclass(frozen=True, slots=True)
class ControllerInput:
    """The 12 controller inputs as a typed record (metres, newtons)."""

    grasper: tuple[float, float, float]
    object: tuple[float, float, float]
    target: tuple[float, float, float]
    forces: tuple[float, float, float]

    def as_list(self) -> list[float]:
        return [*self.grasper, *self.object, *self.target, *self.forces]


class MotorCommand(NamedTuple):
    """The four motor neurons decoded: gantry position (m) and radial contraction (mm)."""

    x_c: float
    y_c: float
    z_c: float
    jaw_c: float


ObservationLike = ControllerInput | Sequence[float] | NDArray[np.floating]


def check_readings(values: NDArray[np.float64]) -> None:
    """Raise ObservationError unless every row of (..., 12) readings is finite and encodable."""
    finite = np.isfinite(values).reshape(-1, 12).all(0)
    if not finite.all():
        bad = ", ".join(READINGS[i] for i in np.flatnonzero(~finite))
        raise ObservationError(f"observation contains NaN or infinite values (in {bad})")
    outside = ((values < _LOWER) | (values > _UPPER)).reshape(-1, 12).any(0)
    if outside.any():
        names = ", ".join(READINGS[i] for i in np.flatnonzero(outside))
        raise ObservationError(
            f"positions outside the controller's encodable box x, y in [-0.3, 0.3] m, "
            f"z in [-0.55, 0.05] m ({names}); readings are metres in the controller frame"
        )


def as_readings(observation: ObservationLike) -> list[float]:
    """Validate one observation and return its 12 readings as floats."""
    if isinstance(observation, ControllerInput):
        vals = observation.as_list()
    elif isinstance(observation, np.ndarray):
        if observation.shape != (12,):
            raise ObservationError(
                f"observation must be {_SHAPE_HINT}, got shape {observation.shape}"
            )
        vals = observation.tolist()
    else:
        try:
            vals = list(observation)
        except TypeError:
            raise ObservationError(f"observation must be a sequence {_SHAPE_HINT}") from None
        if len(vals) != 12:
            raise ObservationError(
                f"observation must have 12 values {_SHAPE_HINT}, got {len(vals)}"
            )
    v = vals
    try:
        ok = (
            _XY_LO <= v[0] <= _XY_HI
            and _XY_LO <= v[1] <= _XY_HI
            and _Z_LO <= v[2] <= _Z_HI
            and _XY_LO <= v[3] <= _XY_HI
            and _XY_LO <= v[4] <= _XY_HI
            and _Z_LO <= v[5] <= _Z_HI
            and _XY_LO <= v[6] <= _XY_HI
            and _XY_LO <= v[7] <= _XY_HI
            and _Z_LO <= v[8] <= _Z_HI
            and math.isfinite(v[9] + v[10] + v[11])
        )
    except TypeError:
        raise ObservationError(f"observation must be 12 numbers {_SHAPE_HINT}") from None
    if not ok:
        try:
            arr = np.asarray(vals, dtype=np.float64)
        except (TypeError, ValueError):
            raise ObservationError(f"observation must be 12 numbers {_SHAPE_HINT}") from None
        check_readings(arr)
    return vals


def head(block: slice, n: int) -> slice:
    """The first ``n`` neurons of a layer's block (a grasp mode appends its own after them)."""
    return slice(block.start, block.start + n)


class GrasperController:
    """One SNS grasper controller: reset, then one ``step`` per control period."""

    def __init__(
        self,
        layers: list[Layer],
        weights_sha256: str,
        metadata: dict[str, object],
        grasp_mode: GraspMode | None = None,
    ):
        self.grasp_mode = grasp_mode if grasp_mode is not None else GraspMode()
        self.layers = self.grasp_mode.apply(layers, thresholds_of(metadata))
        """The layers this controller runs: the loaded weights plus the grasp mode's circuit."""
        self.network = CompiledNetwork(self.layers, DT_S)
        self.weights_sha256 = weights_sha256
        self.metadata = metadata
        net = self.network
        self._y = np.zeros(net.size)
        self._u = np.zeros(net.size)
        self._y[0] = 1.0
        # Per layer: matrix, result buffer, numerator/denominator views, activity view and,
        # for the motor layer, (tau, potentials, scratch). Only the motor layer keeps a
        # potential between steps; every other layer writes its activity directly.
        self._plan = []
        width = max(lay.out.stop - lay.out.start for lay in net.layers)
        ones, zeros = np.ones(width), np.zeros(width)
        for lay in net.layers:
            n = lay.out.stop - lay.out.start
            y_out = self._y[lay.out]
            buf = np.empty(lay.full.shape[0]) if lay.has_den else y_out
            num, den = (buf[:n], buf[n:]) if lay.has_den else (buf, None)
            lag = (lay.tau, self._u[lay.out], np.empty(n)) if lay.dynamic else None
            self._plan.append((lay.full, buf, num, den, y_out, lag, zeros[:n], ones[:n]))
        self._readings = net.slices["readings"]
        self._command = head(net.slices["command"], len(COMMANDS))
        self._motor = head(net.slices["motor"], len(MOTOR))
        self._retries = np.array([net.index[n] for n in net.names if n.startswith("retry_")], int)
        self._y_readings = self._y[self._readings]
        self._y_motor = self._y[self._motor]
        self._neurons = [name for name in net.names if name not in READINGS]
        self._neuron_index = np.array([net.index[name] for name in self._neurons])
        self._fresh = True
        self.reset()

    @classmethod
    def load(
        cls,
        version: str | Path | None = None,
        grasp_mode: GraspMode | None = None,
        strict: bool = True,
    ) -> GrasperController:
        """Load a controller version by name (``grasper controllers list``) or a weights
        file (default: the shipped default set) and add the circuit of ``grasp_mode``
        (default: ``original``, the network unchanged). ``strict=False`` accepts a set that
        fails its specification check (for inspecting a failed training run)."""
        weights = resolve(version)
        layers, digest = load_layers(weights, strict)
        return cls(layers, digest, read_metadata(weights), grasp_mode)

    def reset(self, phase: int = 1) -> None:
        """Back to phase I (or resume at ``phase`` 1..9) with every other neuron at rest."""
        if phase not in range(1, 10):
            raise ParameterError(f"phase must be 1..9, got {phase}")
        self._y[1:] = 0.0
        self._u[1:] = 0.0
        self._y[self._command.start + phase - 1] = 1.0
        self._fresh = True

    def step(self, observation: ObservationLike) -> MotorCommand:
        """Advance one control period and return the motor commands."""
        vals = as_readings(observation)
        y = self._y
        self._y_readings[:] = vals
        if self._fresh:
            self._start_motor(vals)
        for mat, buf, num, den, y_out, lag, zero, one in self._plan:
            mat.dot(y, out=buf)
            if den is not None:
                if lag is None:
                    np.divide(num, den, out=y_out)
                else:
                    tau, u, tmp = lag
                    np.multiply(tau, u, out=tmp)
                    num += tmp
                    np.divide(num, den, out=u)
                    u.clip(zero, one, out=y_out)
                    continue
            y_out.clip(zero, one, out=y_out)
        x, yy, z, jaw = self._y_motor.tolist()
        return MotorCommand(
            _X0 + POSITION_SPAN_M * x,
            _Y0 + POSITION_SPAN_M * yy,
            _Z0 + POSITION_SPAN_M * z,
            JAW_MAX_MM * jaw,
        )

    def _start_motor(self, vals: list[float]) -> None:
        s = encode(np.asarray(vals, dtype=np.float64))
        m = self._motor.start
        self._u[m : m + 3] = s[:3]
        self._u[m + 3] = 0.0
        self._fresh = False

    @property
    def phase(self) -> int:
        """Active phase 1..9: the latest command neuron above half activity (during the one
        overlap step of a hand-over that is the phase being entered)."""
        c = self._y[self._command]
        for k in range(len(c) - 1, -1, -1):
            if c[k] > 0.5:
                return k + 1
        return int(np.argmax(c)) + 1

    @property
    def phase_name(self) -> str:
        return PHASE_NAMES[self.phase - 1]

    @property
    def attempts(self) -> int:
        """Grasp attempts so far: 1, plus one per latched retry neuron (``regrasp`` mode)."""
        return 1 + int(np.count_nonzero(self._y[self._retries] > 0.5))

    @property
    def activities(self) -> dict[str, float]:
        """Every neuron's activity by name: receptor, detector, command, transition, inter,
        gate, motor (the runtime's layout order)."""
        return dict(zip(self._neurons, self._y[self._neuron_index].tolist(), strict=True))
