"""The SNS neuron layer of ``controllers.sns`` as a batched, trainable torch module.

A layer of n neurons receives m inputs (presynaptic activities in [0, 1] through
conductance synapses, or sensor currents through synapses with zero conductance, V = 0)
and optionally its own activity of the previous step (recurrent synapses). Masks fix the
structure: a masked-out synapse stays exactly zero through training, and conductances
are clamped to V >= 0 after every optimiser step so the parameters stay physical.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from controllers.sns import SNSNetwork


def _param(value: np.ndarray) -> nn.Parameter:
    return nn.Parameter(torch.as_tensor(np.asarray(value), dtype=torch.float64).clone())


def _buffer(value: np.ndarray) -> torch.Tensor:
    return torch.as_tensor(np.asarray(value), dtype=torch.float64).clone()


class SNSLayer(nn.Module):
    """Batched semi-implicit SNS update (Eqs. 3-6) over input series of shape (B, T, m)."""

    tau: torch.Tensor
    E_lo: torch.Tensor
    E_hi: torch.Tensor
    mask_in: torch.Tensor
    mask_rec: torch.Tensor
    mask_v: torch.Tensor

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
        self.dt = float(dt)
        self.b = _param(b)
        self.W_in = _param(W_in)
        self.V_in = _param(V_in)
        self.W_rec = _param(w_rec)
        self.V_rec = _param(v_rec)
        self.register_buffer("tau", _buffer(tau))
        self.register_buffer("E_lo", _buffer(E_lo))
        self.register_buffer("E_hi", _buffer(E_hi))
        default_in = (W_in != 0) | (V_in != 0)
        default_rec = (w_rec != 0) | (v_rec != 0)
        self.register_buffer("mask_in", _buffer(default_in if mask_in is None else mask_in))
        self.register_buffer("mask_rec", _buffer(default_rec if mask_rec is None else mask_rec))
        # Inputs that are sensor currents have no conductance (V = 0) however W trains.
        v_mask = self.mask_in.numpy() if conductance_mask is None else conductance_mask
        self.register_buffer("mask_v", _buffer(v_mask))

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

    def activity(self, h: torch.Tensor) -> torch.Tensor:
        return torch.clamp((h - self.E_lo) / (self.E_hi - self.E_lo), 0.0, 1.0)

    def forward(self, x: torch.Tensor, h0: torch.Tensor | None = None) -> torch.Tensor:
        """Potentials (B, T, n) for inputs x (B, T, m), starting from h0 (default: b = rest)."""
        w_in, v_in = self.W_in * self.mask_in, self.V_in * self.mask_v
        w_rec, v_rec = self.W_rec * self.mask_rec, self.V_rec * self.mask_rec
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
            h_hat = num / den
            z = self.dt * den / (self.tau + self.dt * den)
            h = h + z * (h_hat - h)
            states.append(h)
        return torch.stack(states, dim=1)

    @torch.no_grad()
    def project_(self) -> None:
        """Keep the structure and physics after an optimiser step: mask, then V >= 0."""
        for p, mask in ((self.W_in, self.mask_in), (self.V_in, self.mask_v)):
            p.mul_(mask)
        for p, mask in ((self.W_rec, self.mask_rec), (self.V_rec, self.mask_rec)):
            p.mul_(mask)
        self.V_in.clamp_(min=0.0)
        self.V_rec.clamp_(min=0.0)
