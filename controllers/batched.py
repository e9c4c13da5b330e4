"""``BatchedGrasperController``: B independent grasper controllers stepped together on numpy.

The same folded matrices as ``GrasperController`` act on a feature-major state of shape
(N, B) in float32 (ample for positions encoded in [0, 1]: 0.04 um resolution), reading each
layer's contiguous input slice only. Used for throughput (many simulated trials at once).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from controllers.encoding import (
    ENCODE_GAIN,
    ENCODE_OFFSET,
    JAW_MAX_MM,
    POSITION_ORIGIN,
    POSITION_SPAN_M,
    READINGS,
)
from controllers.errors import ObservationError, ParameterError
from controllers.grasp_modes import GraspMode
from controllers.grasper import check_readings, head
from controllers.grasper_design import COMMANDS, DT_S, MOTOR, phase_of
from controllers.network import Layer
from controllers.runtime import CompiledNetwork
from controllers.versions import resolve
from controllers.weights_io import load_layers, read_metadata, thresholds_of

_DTYPE = np.float32


class BatchedGrasperController:
    """``batch`` independent controllers; ``step`` takes readings (B, 12), returns (B, 4).

    ``layers`` are the network as run, a grasp mode's circuit included (``load`` adds it).
    """

    def __init__(self, layers: list[Layer], batch: int, weights_sha256: str) -> None:
        if batch < 1:
            raise ParameterError(f"batch size must be >= 1, got {batch}")
        self.network = net = CompiledNetwork(layers, DT_S)
        self.batch = batch
        self.weights_sha256 = weights_sha256
        self._y = np.zeros((net.size, batch), dtype=_DTYPE)
        self._u = np.zeros((net.size, batch), dtype=_DTYPE)
        self._plan = []
        for lay in net.layers:
            n = lay.out.stop - lay.out.start
            buf = np.empty((lay.part.shape[0], batch), dtype=_DTYPE)
            tau = lay.tau.astype(_DTYPE)[:, None] if lay.dynamic else None
            self._plan.append(
                (
                    lay.part.astype(_DTYPE),
                    lay.bias.astype(_DTYPE)[:, None],
                    lay.inputs,
                    buf,
                    n if lay.has_den else 0,
                    lay.out,
                    tau,
                )
            )
        self._readings = net.slices["readings"]
        self._command = head(net.slices["command"], len(COMMANDS))
        self._motor = head(net.slices["motor"], len(MOTOR))
        self._fresh = np.ones(batch, dtype=bool)
        self._scale = np.array([POSITION_SPAN_M] * 3 + [JAW_MAX_MM], dtype=np.float64)
        self._origin = np.array([*POSITION_ORIGIN, 0.0])
        self.reset()

    @classmethod
    def load(
        cls, batch: int, version: str | Path | None = None, grasp_mode: GraspMode | None = None
    ) -> BatchedGrasperController:
        """``batch`` controllers of a version name or weights file (default: the default),
        with the circuit of ``grasp_mode`` added (default ``original``)."""
        weights = resolve(version)
        layers, digest = load_layers(weights)
        mode = grasp_mode if grasp_mode is not None else GraspMode()
        return cls(mode.apply(layers, thresholds_of(read_metadata(weights))), batch, digest)

    def reset(self, which: ArrayLike | None = None) -> None:
        """Put all controllers (or the boolean/index selection ``which``) back in phase I."""
        sel = slice(None) if which is None else np.asarray(which)
        self._y[1:, sel] = 0.0
        self._u[1:, sel] = 0.0
        self._y[0, :] = 1.0
        self._y[self._command.start, sel] = 1.0
        self._u[self._command.start, sel] = 1.0
        self._fresh[sel] = True

    def step(self, readings: ArrayLike, validate: bool = True) -> NDArray[np.float64]:
        """One control period for every controller: commands (B, 4) = x_c, y_c, z_c, jaw_c."""
        obs = np.asarray(readings, dtype=np.float64)
        if obs.shape != (self.batch, 12):
            raise ObservationError(f"readings must have shape ({self.batch}, 12), got {obs.shape}")
        if validate:
            check_readings(obs)
        y, u = self._y, self._u
        y[self._readings] = obs.T
        if self._fresh.any():
            m, fresh = self._motor.start, self._fresh
            start = (obs[fresh, :3] * ENCODE_GAIN[:3] + ENCODE_OFFSET[:3]).T
            u[m : m + 3, fresh] = start
            u[m + 3, fresh] = 0.0
            fresh[:] = False
        for mat, bias, inputs, buf, n_den, out, tau in self._plan:
            np.matmul(mat, y[inputs], out=buf)
            buf += bias
            if n_den:
                num, den = buf[:n_den], buf[n_den:]
                if tau is not None:
                    num += tau * u[out]
                np.divide(num, den, out=u[out])
            else:
                u[out] = buf
            np.clip(u[out], 0.0, 1.0, out=y[out])
        motor = y[self._motor].T.astype(np.float64)
        return self._origin + self._scale * motor

    @property
    def neuron_names(self) -> list[str]:
        """The neurons of ``activities``, as the keys of ``GrasperController.activities``."""
        return [name for name in self.network.names if name not in READINGS]

    @property
    def activities(self) -> NDArray[np.float64]:
        """Every neuron's activity, shape (B, neurons), in ``neuron_names`` order."""
        index = [self.network.index[name] for name in self.neuron_names]
        return self._y[index].T.astype(np.float64)

    @property
    def phases(self) -> NDArray[np.int64]:
        """Active phase of each controller (1..9, 9 = done), as ``GrasperController.phase``."""
        return phase_of(self._y[self._command].T.astype(np.float64))
