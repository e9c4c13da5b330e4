"""Named SNS layers: the parameter record shared by the design, the trainer and the runtime.

A layer's neurons all have g_m = 1 (potentials are in units of the leak), so its synapses
are stored in the RNN form of Eq. 5: ``V = G / g_m`` (conductance) and ``W = G E / g_m``.
Inputs are named: either another layer's neuron (a conductance synapse, V >= 0) or one of
the 12 sensor currents of ``controllers.encoding.READINGS`` (a current, V = 0).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from controllers.errors import ParameterError

FloatArray = NDArray[np.float64]


@dataclass(eq=False)
class Layer:
    """One layer: n named neurons reading m named inputs through masked synapses."""

    name: str
    neurons: tuple[str, ...]
    inputs: tuple[str, ...]
    tau: FloatArray
    b: FloatArray
    W: FloatArray
    V: FloatArray
    E_lo: FloatArray
    E_hi: FloatArray
    mask: NDArray[np.bool_] = field(default_factory=lambda: np.zeros((0, 0), dtype=bool))

    def __post_init__(self) -> None:
        n, m = len(self.neurons), len(self.inputs)
        for label, names in (("neuron", self.neurons), ("input", self.inputs)):
            twice = sorted({x for x in names if names.count(x) > 1})
            if twice:
                raise ParameterError(f"layer {self.name}: {label} names listed twice: {twice}")
        if self.mask.size == 0:
            self.mask = (self.W != 0) | (self.V != 0)
        for label, arr, shape in (
            ("tau", self.tau, (n,)),
            ("b", self.b, (n,)),
            ("E_lo", self.E_lo, (n,)),
            ("E_hi", self.E_hi, (n,)),
            ("W", self.W, (n, m)),
            ("V", self.V, (n, m)),
            ("mask", self.mask, (n, m)),
        ):
            if arr.shape != shape:
                raise ParameterError(
                    f"layer {self.name}: {label} has shape {arr.shape}, not {shape}"
                )
        numeric = (self.tau, self.b, self.E_lo, self.E_hi, self.W, self.V)
        if not all(np.all(np.isfinite(a)) for a in numeric):
            raise ParameterError(f"layer {self.name}: parameters contain NaN or infinite values")
        if np.any(self.E_hi <= self.E_lo):
            raise ParameterError(f"layer {self.name}: E_hi must exceed E_lo")
        if np.any(self.V < 0) or np.any(self.tau < 0):
            raise ParameterError(f"layer {self.name}: conductances and tau must be >= 0")
        if np.any(~self.mask & ((self.W != 0) | (self.V != 0))):
            raise ParameterError(f"layer {self.name}: a synapse lies outside the layer's mask")

    @property
    def n(self) -> int:
        return len(self.neurons)

    @property
    def dynamic(self) -> bool:
        """True for layers with a membrane time constant (tau > 0): the motor layer."""
        return bool(np.any(self.tau > 0))

    def copy(self) -> Layer:
        return Layer(
            self.name,
            self.neurons,
            self.inputs,
            self.tau.copy(),
            self.b.copy(),
            self.W.copy(),
            self.V.copy(),
            self.E_lo.copy(),
            self.E_hi.copy(),
            self.mask.copy(),
        )

    def potentials(self, x: FloatArray, u_prev: FloatArray | None, dt: float) -> FloatArray:
        """One semi-implicit step of the layer for inputs x (..., m); u_prev needed if tau > 0."""
        num = self.b + x @ self.W.T
        den = 1.0 + x @ self.V.T
        if u_prev is None:
            return num / den
        return (self.tau * u_prev + dt * num) / (self.tau + dt * den)

    def activity(self, u: FloatArray) -> FloatArray:
        return np.clip((u - self.E_lo) / (self.E_hi - self.E_lo), 0.0, 1.0)


class LayerBuilder:
    """Collects synapses neuron by neuron while a layer is designed (g_m = 1 everywhere)."""

    def __init__(self, name: str, neurons: list[str], inputs: list[str]) -> None:
        self.name = name
        self.neurons = tuple(neurons)
        self.inputs = tuple(inputs)
        n, m = len(neurons), len(inputs)
        self.W = np.zeros((n, m))
        self.V = np.zeros((n, m))
        self.b = np.zeros(n)
        self.tau = np.zeros(n)
        self.E_lo = np.zeros(n)
        self.E_hi = np.ones(n)
        self._row = {name: i for i, name in enumerate(neurons)}
        self._col = {name: j for j, name in enumerate(inputs)}

    def synapse(self, post: str, pre: str, g: float, e_syn: float) -> None:
        """A conductance synapse from ``pre`` to ``post``: conductance g, reversal E."""
        i, j = self._row[post], self._col[pre]
        self.V[i, j] = g
        self.W[i, j] = g * e_syn

    def current(self, post: str, reading: str, gain: float) -> None:
        """A sensor current into ``post``: adds gain * s(reading) to its potential."""
        self.W[self._row[post], self._col[reading]] = gain

    def neuron(
        self, name: str, bias: float, e_lo: float = 0.0, e_hi: float = 1.0, tau: float = 0.0
    ) -> None:
        i = self._row[name]
        self.b[i], self.E_lo[i], self.E_hi[i], self.tau[i] = bias, e_lo, e_hi, tau

    def mirror(self, name: str, of: str) -> None:
        """Make ``name`` the exact complement of ``of`` (activity 1 - y, E_lo = 0, E_hi = 1).

        Same conductances, reversal potentials 1 - E and bias 1 - b give the potential
        1 - U over the same denominator, and clip(1 - U, 0, 1) = 1 - clip(U, 0, 1).
        """
        i, j = self._row[name], self._row[of]
        self.V[i] = self.V[j]
        self.W[i] = self.V[j] - self.W[j]
        self.b[i] = 1.0 - self.b[j]

    def build(self) -> Layer:
        return Layer(
            self.name,
            self.neurons,
            self.inputs,
            self.tau,
            self.b,
            self.W,
            self.V,
            self.E_lo,
            self.E_hi,
        )
