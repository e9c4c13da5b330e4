"""Eq. 1 written from the raw neuron and synapse parameters, for reference integrations.

Nothing here reads the fields of ``controllers.sns.SNSNetwork`` (tau, W, V): the right-hand
side and the semi-implicit step below are the paper's equations in C_m, g_m, E_r, G and
E_syn, so a wrong conversion in the code under test cannot cancel out.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from controllers.sns import SNSNetwork

FloatArray = np.ndarray


@dataclass(frozen=True)
class RawNetwork:
    """The parameters of Eq. 1; G[i, j] is the conductance of the synapse from j to i."""

    C_m: FloatArray
    g_m: FloatArray
    E_r: FloatArray
    E_lo: FloatArray
    E_hi: FloatArray
    G: FloatArray
    E_syn: FloatArray

    @property
    def n(self) -> int:
        return len(self.C_m)

    def network(self, dt: float) -> SNSNetwork:
        return SNSNetwork.from_conductances(
            self.C_m, self.g_m, self.E_r, self.E_lo, self.E_hi, self.G, self.E_syn, dt
        )

    def activity(self, u: FloatArray) -> FloatArray:
        return np.clip((u - self.E_lo) / (self.E_hi - self.E_lo), 0.0, 1.0)

    def rhs(self, u: FloatArray, current: FloatArray) -> FloatArray:
        """dU/dt: (g_m (E_r - U) + sum_j G_ij y_j (E_ij - U) + I) / C_m."""
        y = self.activity(u)
        synaptic = np.array(
            [sum(self.G[i, j] * y[j] * (self.E_syn[i, j] - u[i]) for j in range(self.n))
             for i in range(self.n)]
        )  # fmt: skip
        return (self.g_m * (self.E_r - u) + synaptic + current) / self.C_m

    def semi_implicit_step(self, u: FloatArray, current: FloatArray, dt: float) -> FloatArray:
        """Eqs. 3-6 multiplied out by g_m: the synaptic and leak currents taken at the new U."""
        y = self.activity(u)
        gy = self.G @ y
        drive = self.g_m * self.E_r + (self.G * self.E_syn) @ y + current
        return (self.C_m * u + dt * drive) / (self.C_m + dt * (self.g_m + gy))

    def integrate(self, current: FloatArray, t_end: float, times: FloatArray) -> FloatArray:
        sol = solve_ivp(
            lambda _t, u: self.rhs(u, current),
            (0.0, t_end),
            self.E_r,
            t_eval=times,
            rtol=1e-10,
            atol=1e-12,
            method="LSODA",
        )
        assert sol.success, sol.message
        return np.asarray(sol.y.T)


def random_raw(seed: int, n: int = 6, *, unit_leak: bool = False) -> tuple[RawNetwork, FloatArray]:
    """A random network (half the synapses present, mixed signs) and a constant current."""
    rng = np.random.default_rng(seed)
    g_m = np.ones(n) if unit_leak else rng.uniform(0.5, 2.0, n)
    e_lo = rng.uniform(-0.5, 0.0, n)
    raw = RawNetwork(
        C_m=rng.uniform(0.05, 0.5, n),
        g_m=g_m,
        E_r=rng.uniform(-0.2, 0.2, n),
        E_lo=e_lo,
        E_hi=e_lo + rng.uniform(0.5, 1.5, n),
        G=rng.uniform(0.0, 1.0, (n, n)) * (rng.random((n, n)) < 0.5),
        E_syn=rng.uniform(-2.0, 3.0, (n, n)),
    )
    return raw, rng.uniform(-0.5, 1.5, n) * g_m
