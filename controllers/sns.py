"""Non-spiking SNS neurons (Eq. 1) and their semi-implicit RNN form (Eqs. 3-6), on numpy.

Neuron i obeys ``C_i dU_i/dt = g_m,i (E_r,i - U_i) + sum_j G_ij y_j (E_ij - U_i) + I_i``
with the activation ``y = (clip(U, E_lo, E_hi) - E_lo) / (E_hi - E_lo)``. Dividing by g_m
gives tau = C/g_m, V = G/g_m, W = G E/g_m, b = E_r + I/g_m and the step

    tau_hat = tau / (1 + V y)     z = dt / (tau_hat + dt)
    h_hat = (b + W y) / (1 + V y) h = (1 - z) h + z h_hat

which keeps the exact steady state of Eq. 1, is unconditionally stable and turns a neuron
with tau = 0 into an algebraic map. This module is the autograd-free path; the same maths
on torch for batched training lives in ``controllers.sns_torch``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from controllers.errors import ParameterError

FloatArray = NDArray[np.float64]


def activation(u: FloatArray, e_lo: FloatArray, e_hi: FloatArray) -> FloatArray:
    """Piecewise-linear activity in [0, 1] (SPEC section 1, not the misprinted Eq. 2)."""
    return np.clip((u - e_lo) / (e_hi - e_lo), 0.0, 1.0)


def _finite(name: str, value: ArrayLike, shape: tuple[int, ...]) -> FloatArray:
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"{name} must be numeric: {exc}") from None
    if arr.ndim == 0 and len(shape) == 1:
        arr = np.full(shape, float(arr))
    if arr.shape != shape:
        raise ParameterError(f"{name} must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"{name} contains NaN or infinite values")
    return arr


@dataclass(frozen=True, eq=False)
class SNSNetwork:
    """A network of n non-spiking neurons in RNN form; build it with ``from_conductances``."""

    tau: FloatArray
    """Membrane time constants C_m / g_m, seconds (0 = algebraic neuron)."""
    W: FloatArray
    """Normalised synaptic weights G_ij E_ij / g_m,i, shape (n, n)."""
    V: FloatArray
    """Normalised synaptic conductances G_ij / g_m,i, shape (n, n)."""
    E_r: FloatArray
    g_m: FloatArray
    E_lo: FloatArray
    E_hi: FloatArray
    dt: float

    @property
    def n(self) -> int:
        return int(self.tau.shape[0])

    @classmethod
    def from_conductances(
        cls,
        C_m: ArrayLike,
        g_m: ArrayLike,
        E_r: ArrayLike,
        E_lo: ArrayLike,
        E_hi: ArrayLike,
        G: ArrayLike,
        E_syn: ArrayLike,
        dt: float,
    ) -> SNSNetwork:
        """Convert Eq. 1 parameters to the RNN form; G[i, j] is the synapse from j to i.

        Per-neuron arguments are vectors of length n (a scalar is broadcast); G and E_syn
        are n x n, a zero conductance meaning "no synapse" (its E_syn is then ignored).
        """
        g_arr = np.asarray(G, dtype=np.float64) if not isinstance(G, np.ndarray) else G
        if g_arr.ndim != 2 or g_arr.shape[0] != g_arr.shape[1]:
            raise ParameterError(f"G must be a square n x n matrix, got shape {g_arr.shape}")
        n = g_arr.shape[0]
        g_mat = _finite("G", g_arr, (n, n))
        e_syn = _finite("E_syn", E_syn, (n, n))
        c_m = _finite("C_m", C_m, (n,))
        g_leak = _finite("g_m", g_m, (n,))
        e_r = _finite("E_r", E_r, (n,))
        e_lo = _finite("E_lo", E_lo, (n,))
        e_hi = _finite("E_hi", E_hi, (n,))
        if np.any(c_m < 0):
            raise ParameterError(f"membrane capacitance C_m must be >= 0, got {c_m.min():g}")
        if np.any(g_leak <= 0):
            raise ParameterError(f"leak conductance g_m must be > 0, got {g_leak.min():g}")
        if np.any(g_mat < 0):
            raise ParameterError(f"synaptic conductances G must be >= 0, got {g_mat.min():g}")
        bad = np.flatnonzero(e_hi <= e_lo)
        if bad.size:
            raise ParameterError(f"E_hi must exceed E_lo for every neuron (violated at {bad})")
        if not (np.isfinite(dt) and dt > 0):
            raise ParameterError(f"time step dt must be a positive number, got {dt}")
        v = g_mat / g_leak[:, None]
        w = np.where(g_mat > 0, g_mat * e_syn, 0.0) / g_leak[:, None]
        return cls(c_m / g_leak, w, v, e_r, g_leak, e_lo, e_hi, float(dt))

    def activity(self, u: FloatArray) -> FloatArray:
        return activation(u, self.E_lo, self.E_hi)

    def step(self, u: FloatArray, current: FloatArray) -> FloatArray:
        """One semi-implicit step from potentials ``u`` (shape (..., n)) under ``current``."""
        y = self.activity(u)
        denom = 1.0 + y @ self.V.T
        h_hat = (self.E_r + current / self.g_m + y @ self.W.T) / denom
        z = self.dt * denom / (self.tau + self.dt * denom)
        return u + z * (h_hat - u)

    def simulate(self, current: ArrayLike) -> FloatArray:
        """Potentials after each of T steps for applied currents I of shape (T, n) or (T, B, n).

        The state starts at rest (U = E_r); row t is the state after applying I[t].
        """
        i_arr = np.asarray(current, dtype=np.float64)
        if i_arr.ndim not in (2, 3) or i_arr.shape[-1] != self.n:
            raise ParameterError(
                f"applied currents must have shape (T, {self.n}) or (T, B, {self.n}), "
                f"got {i_arr.shape}"
            )
        if not np.all(np.isfinite(i_arr)):
            raise ParameterError("applied currents contain NaN or infinite values")
        u = np.broadcast_to(self.E_r, i_arr.shape[1:]).copy()
        out = np.empty_like(i_arr)
        for t in range(i_arr.shape[0]):
            u = self.step(u, i_arr[t])
            out[t] = u
        return out

    def derivative(self, u: FloatArray, current: FloatArray) -> FloatArray:
        """dU/dt of Eq. 1 (for reference integrators); requires C_m > 0 for every neuron."""
        y = self.activity(u)
        syn = y @ self.W.T - u * (y @ self.V.T)
        return (self.E_r - u + current / self.g_m + syn) / self.tau

    def stepper(self, dtype: type[np.floating] = np.float64) -> SNSStepper:
        """An in-place stepper for control loops: same maths, no allocation per step.

        ``dtype=np.float32`` halves the memory traffic of large dense networks.
        """
        return SNSStepper(self, dtype)


class SNSStepper:
    """Steps one SNSNetwork in place; ``step(I)`` returns the new potentials (a live view).

    The rows of W and V are stacked (one matrix-vector product per step) and the step is
    written as U' = (tau U + dt (b + W y)) / (tau + dt (1 + V y)), which equals Eqs. 3-6.
    """

    def __init__(self, net: SNSNetwork, dtype: type[np.floating] = np.float64) -> None:
        n = net.n
        r = net.E_hi - net.E_lo

        def cast(a: FloatArray) -> NDArray[np.floating]:
            return np.ascontiguousarray(a, dtype=dtype)

        self._a, self._c = cast(1.0 / r), cast(-net.E_lo / r)
        self._m = cast(np.vstack([net.W, net.V]) * net.dt)
        self._num0 = cast(net.dt * net.E_r)
        self._den0 = cast(net.tau + net.dt)
        self._gain = cast(net.dt / net.g_m)
        self._tau = cast(net.tau)
        self._e_r = cast(net.E_r)
        self.u = self._e_r.copy()
        self._y = np.empty(n, dtype)
        self._nd = np.empty(2 * n, dtype)
        self._num, self._den = self._nd[:n], self._nd[n:]
        self._tmp = np.empty(n, dtype)
        self._one, self._zero = np.ones(n, dtype), np.zeros(n, dtype)

    def reset(self) -> None:
        self.u[:] = self._e_r

    def step(self, current: FloatArray) -> NDArray[np.floating]:
        y, tmp, num = self._y, self._tmp, self._num
        np.multiply(self.u, self._a, out=y)
        y += self._c
        np.minimum(y, self._one, out=y)
        np.maximum(y, self._zero, out=y)
        np.matmul(self._m, y, out=self._nd)
        num += self._num0
        np.multiply(current, self._gain, out=tmp)
        num += tmp
        np.multiply(self.u, self._tau, out=tmp)
        num += tmp
        self._den += self._den0
        np.divide(num, self._den, out=self.u)
        return self.u
