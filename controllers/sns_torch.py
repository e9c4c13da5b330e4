"""The SNS neuron layer of ``controllers.sns`` as a batched, trainable torch module.

A layer of n neurons receives m inputs (presynaptic activities in [0, 1] through
conductance synapses, or sensor currents through synapses with zero conductance, V = 0)
and optionally its own activity of the previous step (recurrent synapses). Masks fix the
structure: a masked-out synapse stays exactly zero through training.

The trainable parameters are those the paper optimises (tau, the synapses, E_lo, E_hi,
plus the bias b), parameterised so that every value is physical and every scale is reachable with
an Adam step size of a few hundredths: conductances as V = exp(rho) (so 0.1 and 1e5 are
both a few hundred steps away and V > 0 always) with their reversal potentials E
(W = V E: a synapse's sign and strength train separately), time constants as tau = exp(log_tau) for
the neurons that have one (an algebraic neuron, tau = 0, stays algebraic), and the
activation range by its centre and width, E_lo, E_hi = E_mid -/+ exp(log_range) / 2 (so
E_hi > E_lo always, and narrowing the range sharpens a neuron about its switching point
rather than about E_lo, which makes a sharp threshold learnable). ``project_``
clamps the log-parameters into the bounds of ``BOUNDS`` after every optimiser step.
"""

from __future__ import annotations

import math

import numpy as np
import torch
from torch import nn

from controllers.sns import SNSNetwork

BOUNDS = {
    "conductance": (1e-6, 1e6),
    "tau_s": (1e-3, 1e2),
    "range": (1e-6, 1e3),
}
"""Physical bounds kept during training: synaptic conductance V, tau (s), E_hi - E_lo."""


def _t(value: np.ndarray) -> torch.Tensor:
    return torch.as_tensor(np.asarray(value), dtype=torch.float64).clone()


def _log(value: np.ndarray, mask: np.ndarray) -> nn.Parameter:
    """log(value) where ``mask`` (the value must be > 0 there), 0 elsewhere."""
    safe = np.where(mask, np.maximum(np.asarray(value, dtype=np.float64), 1e-300), 1.0)
    return nn.Parameter(_t(np.log(safe)))


class SNSLayer(nn.Module):
    """Batched semi-implicit SNS update (Eqs. 3-6) over input series of shape (B, T, m)."""

    mask_in: torch.Tensor
    mask_rec: torch.Tensor
    mask_v: torch.Tensor
    mask_v_rec: torch.Tensor
    mask_tau: torch.Tensor

    def __init__(
        self,
        *,
        tau: np.ndarray,
        b: np.ndarray,
        W_in: np.ndarray,
        V_in: np.ndarray,
        E_lo: np.ndarray,
        E_hi: np.ndarray,
        dt: float,
        W_rec: np.ndarray | None = None,
        V_rec: np.ndarray | None = None,
        mask_in: np.ndarray | None = None,
        mask_rec: np.ndarray | None = None,
        conductance_mask: np.ndarray | None = None,
    ) -> None:
        super().__init__()
        n = W_in.shape[0]
        w_rec = np.zeros((n, n)) if W_rec is None else W_rec
        v_rec = np.zeros((n, n)) if V_rec is None else V_rec
        m_in = (W_in != 0) | (V_in != 0) if mask_in is None else np.asarray(mask_in, bool)
        m_rec = (w_rec != 0) | (v_rec != 0) if mask_rec is None else np.asarray(mask_rec, bool)
        # Conductance synapses: those given a conductance (inputs that are sensor currents
        # have V = 0 however W trains).
        m_v = (V_in > 0) & m_in if conductance_mask is None else conductance_mask & m_in
        m_v_rec = (v_rec > 0) & m_rec
        self.dt = float(dt)
        self.b = nn.Parameter(_t(b))
        # A conductance synapse trains its reversal potential E (W = V E), a current its
        # gain W; each synapse uses one of the pair, the other stays zero.
        self.W_in = nn.Parameter(_t(W_in * m_in))
        self.W_rec = nn.Parameter(_t(w_rec * m_rec))
        self.rho_in = _log(V_in, m_v)
        self.rho_rec = _log(v_rec, m_v_rec)
        self.log_tau = _log(tau, np.asarray(tau) > 0)
        self.E_mid = nn.Parameter(_t((np.asarray(E_lo) + np.asarray(E_hi)) / 2))
        self.log_range = nn.Parameter(_t(np.log(np.asarray(E_hi) - np.asarray(E_lo))))
        for name, mask in (
            ("mask_in", m_in),
            ("mask_rec", m_rec),
            ("mask_v", m_v),
            ("mask_v_rec", m_v_rec),
            ("mask_tau", np.asarray(tau) > 0),
        ):
            self.register_buffer(name, _t(mask))

    @classmethod
    def from_network(cls, net: SNSNetwork) -> SNSLayer:
        """Wrap a whole network: its inputs are the applied currents I (entering as I / g_m)."""
        n = net.n
        return cls(
            tau=net.tau,
            b=net.E_r,
            W_in=np.diag(1.0 / net.g_m),
            V_in=np.zeros((n, n)),
            W_rec=net.W,
            V_rec=net.V,
            E_lo=net.E_lo,
            E_hi=net.E_hi,
            dt=net.dt,
            mask_in=np.eye(n, dtype=bool),
            mask_rec=(net.V != 0) | (net.W != 0),
        )

    @property
    def weights_in(self) -> torch.Tensor:
        """W of Eq. 5 for the inputs: gains of currents, V E of conductance synapses."""
        return self.W_in * self.mask_in

    @property
    def weights_rec(self) -> torch.Tensor:
        return self.W_rec * self.mask_rec

    @property
    def V_in(self) -> torch.Tensor:
        return torch.exp(self.rho_in) * self.mask_v

    @property
    def V_rec(self) -> torch.Tensor:
        return torch.exp(self.rho_rec) * self.mask_v_rec

    @property
    def tau(self) -> torch.Tensor:
        return torch.exp(self.log_tau) * self.mask_tau

    @property
    def E_lo(self) -> torch.Tensor:
        return self.E_mid - 0.5 * torch.exp(self.log_range)

    @property
    def E_hi(self) -> torch.Tensor:
        return self.E_mid + 0.5 * torch.exp(self.log_range)

    def normalised(self, h: torch.Tensor) -> torch.Tensor:
        """(h - E_lo) / (E_hi - E_lo): the activity before clipping to [0, 1]."""
        return (h - self.E_mid) * torch.exp(-self.log_range) + 0.5

    def potential(self, activity: torch.Tensor) -> torch.Tensor:
        """The potential of a given (unclipped) activity: the inverse of ``normalised``."""
        return self.E_mid + (activity - 0.5) * torch.exp(self.log_range)

    def activity(self, h: torch.Tensor) -> torch.Tensor:
        return torch.clamp(self.normalised(h), 0.0, 1.0)

    def forward(self, x: torch.Tensor, h0: torch.Tensor | None = None) -> torch.Tensor:
        """Potentials (B, T, n) for inputs x (B, T, m), starting from h0 (default: b = rest)."""
        w_in, v_in = self.weights_in, self.V_in
        w_rec, v_rec = self.weights_rec, self.V_rec
        tau = self.tau
        recurrent = bool(self.mask_rec.any())
        num_in = self.b + x @ w_in.T
        den_in = 1.0 + x @ v_in.T
        h = self.b.expand(x.shape[0], -1) if h0 is None else h0
        states = []
        for t in range(x.shape[1]):
            num, den = num_in[:, t], den_in[:, t]
            if recurrent:
                y = self.activity(h)
                num = num + y @ w_rec.T
                den = den + y @ v_rec.T
            h = (tau * h + self.dt * num) / (tau + self.dt * den)
            states.append(h)
        return torch.stack(states, dim=1)

    def constant_input(self, x: torch.Tensor, h0: torch.Tensor, steps: int) -> torch.Tensor:
        """Potentials (B, steps, n) for inputs x (B, m) held constant, from h0: ``forward``
        of the repeated input in closed form (layers without recurrent synapses only).

        Under a constant input the step is affine in h with a fixed point h* = num / den
        and a contraction alpha = tau / (tau + dt den), so h_t = h* + alpha^t (h0 - h*).
        """
        fixed, den = self._fixed_point(x)
        alpha = self.tau / (self.tau + self.dt * den)
        t = torch.arange(1, steps + 1, dtype=x.dtype)[None, :, None]
        return fixed[:, None, :] + alpha[:, None, :] ** t * (h0 - fixed)[:, None, :]

    def fixed_point(self, x: torch.Tensor) -> torch.Tensor:
        """The steady potentials (B, n) under inputs x (B, m) held constant: num / den."""
        return self._fixed_point(x)[0]

    def _fixed_point(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        if bool(self.mask_rec.any()):
            raise ValueError("a closed-form step needs a layer without recurrent synapses")
        num = self.b + x @ self.weights_in.T
        den = 1.0 + x @ self.V_in.T
        return num / den, den

    def numpy_parameters(self) -> dict[str, np.ndarray]:
        """The physical parameters (tau, b, W, V, E_lo, E_hi of the inputs) as numpy arrays."""
        with torch.no_grad():
            values = {
                "tau": self.tau,
                "b": self.b,
                "W": self.weights_in,
                "V": self.V_in,
                "E_lo": self.E_lo,
                "E_hi": self.E_hi,
            }
            return {k: v.detach().numpy().copy() for k, v in values.items()}

    @torch.no_grad()
    def project_(self, tau_max: float | None = None) -> None:
        """Keep the structure and the physical bounds after an optimiser step; ``tau_max``
        (s) tightens the upper bound of the time constants."""
        self.W_in.mul_(self.mask_in)
        self.W_rec.mul_(self.mask_rec)
        tau_lo, tau_hi = BOUNDS["tau_s"]
        for p, (lo, hi) in (
            (self.rho_in, BOUNDS["conductance"]),
            (self.rho_rec, BOUNDS["conductance"]),
            (self.log_tau, (tau_lo, tau_hi if tau_max is None else min(tau_max, tau_hi))),
            (self.log_range, BOUNDS["range"]),
        ):
            p.clamp_(math.log(lo), math.log(hi))
