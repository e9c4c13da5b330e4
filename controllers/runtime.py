"""The grasper network compiled for fast autograd-free stepping on numpy.

All activities live in one vector (feature-major, shape (N,) or (N, B)) laid out as
``[1, receptor, detector, command, transition, inter, readings, gate, motor]``, so every
layer reads one contiguous slice; the leading 1 carries the biases. The readings are kept
raw (metres, newtons) and their affine encoding is folded into the matrices. A layer's rows are
pre-folded so that one matrix product gives its normalised numerator and denominator:

    u' = (tau u'_prev + dt (num - E_lo den) / (E_hi - E_lo)) / (tau + dt den)

(for tau = 0: u' = (num - E_lo den) / ((E_hi - E_lo) den)), and the activity is
clip(u', 0, 1). This is exactly Eqs. 3-6; ``Layer.potentials`` is the plain reference.
Layers run in order, so a change of the readings reaches the motor neurons in the same
control step; the command layer reads its own slice before overwriting it, which makes
that input the previous step's activity.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from controllers.encoding import ENCODE_GAIN, ENCODE_OFFSET, READINGS
from controllers.network import Layer

LAYOUT = ("receptor", "detector", "command", "transition", "inter", "readings", "gate", "motor")


@dataclass(frozen=True, eq=False)
class CompiledLayer:
    name: str
    out: slice
    inputs: slice
    full: NDArray[np.float64]
    """Rows [numerator'; denominator'] over the whole vector (bias in column 0)."""
    part: NDArray[np.float64]
    """The same rows restricted to ``inputs`` (for batches), bias kept separately."""
    bias: NDArray[np.float64]
    tau: NDArray[np.float64]
    has_den: bool
    dynamic: bool


class CompiledNetwork:
    """Index plan and folded matrices of the seven grasper layers."""

    def __init__(self, layers: list[Layer], dt: float) -> None:
        by_name = {layer.name: layer for layer in layers}
        self.names: list[str] = []
        self.index: dict[str, int] = {}
        self.slices: dict[str, slice] = {}
        pos = 1
        for block in LAYOUT:
            neurons = READINGS if block == "readings" else by_name[block].neurons
            self.slices[block] = slice(pos, pos + len(neurons))
            for name in neurons:
                self.index[name] = pos
                pos += 1
            self.names.extend(neurons)
        self.size = pos
        self.dt = dt
        self.layers = [self._compile(layer) for layer in layers]

    def _compile(self, layer: Layer) -> CompiledLayer:
        n = layer.n
        cols = np.array([self.index[name] for name in layer.inputs])
        r = layer.E_hi - layer.E_lo
        scale = np.full(n, self.dt if layer.dynamic else 1.0)
        # Readings are stored raw; their affine encoding s = a r + c is folded in here.
        a = np.array(
            [ENCODE_GAIN[READINGS.index(x)] if x in READINGS else 1.0 for x in layer.inputs]
        )
        c = np.array(
            [ENCODE_OFFSET[READINGS.index(x)] if x in READINGS else 0.0 for x in layer.inputs]
        )
        w = (layer.W - layer.E_lo[:, None] * layer.V) / r[:, None] * scale[:, None]
        v = layer.V * scale[:, None]
        num = np.zeros((n, self.size))
        den = np.zeros((n, self.size))
        num[:, 0] = (layer.b - layer.E_lo) / r * scale + w @ c
        num[:, cols] = w * a
        den[:, 0] = scale + layer.tau + v @ c
        den[:, cols] = v * a
        has_den = bool(np.any(layer.V != 0) or layer.dynamic)
        full = np.vstack([num, den]) if has_den else num
        lo, hi = int(cols.min()), int(cols.max()) + 1
        return CompiledLayer(
            name=layer.name,
            out=self.slices[layer.name],
            inputs=slice(lo, hi),
            full=full,
            part=np.ascontiguousarray(full[:, lo:hi]),
            bias=full[:, 0].copy(),
            tau=layer.tau.copy(),
            has_den=has_den,
            dynamic=layer.dynamic,
        )
