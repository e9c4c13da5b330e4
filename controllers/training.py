"""Layer-wise supervised training of the grasper SNS by BPTT (Table 1 of the paper).

Each layer is trained alone on randomly sampled constant input series (its inputs are the
specified outputs of the layers before it, ``controllers.sampling``) against its specified
outputs (``controllers.layer_targets``), with Adam and a step size held, then decayed
exponentially. Layers start from random conductances inside the synapse masks of the
design (``init="random"``, the paper's setting) or from the hand-derived conductances of
``controllers.grasper_design`` (``init="analytic"``, then fine-tuned). The last epoch is
kept (the step size has decayed by then). The threshold layers start from conductances
of 0.3..3, the gate and motor layers, whose specified maps are affine, from 0.001..0.01.

What is trained: tau (the motor layer; every other layer is algebraic by specification),
W, V, b, E_lo and E_hi, in the log parameterisation of ``controllers.sns_torch``.

For an algebraic layer (tau = 0) under a constant, teacher-forced input series every step
of a window is identical (h_t depends on the inputs only), so its window loss equals one
step's and the trainer evaluates it once: the same loss and gradient, without 49 copies.
The motor layer (tau > 0) runs the full window (in closed form,
``SNSLayer.constant_input``) from random initial states against the first-order lag the
specification asks for, and its loss adds the window's limit (the fixed point) against
the steady target: a neuron whose time constant grew too long early on barely leaves its
initial state within the window, and only that term still teaches it its steady map.

The loss is the squared error of the activity before clipping, made one-sided past the
edge of the activation range: a label of 0 asks for a normalised potential <= 0, a label
of 1 for >= 1, a label inside (0, 1) for exactly that value. A saturated neuron on the
wrong side therefore still gets a gradient, and one driven past the edge on the right side
is not pulled back.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Literal

import numpy as np
import torch

from controllers.encoding import READINGS, Thresholds
from controllers.grasper_design import DT_S, analytic_layers
from controllers.layer_targets import motor_trajectory
from controllers.network import Layer
from controllers.sampling import Mix, layer_arrays, layer_columns
from controllers.sns_torch import SNSLayer

BINARY_LAYERS = ("receptor", "detector", "transition", "command", "inter")
LAYER_NAMES = (*BINARY_LAYERS, "gate", "motor")
Init = Literal["analytic", "random"]


@dataclass(frozen=True)
class TrainingConfig:
    """Table 1 defaults: dt 0.1 s, 10000 examples, window 50, batch 200, 50 epochs."""

    dt: float = DT_S
    examples: int = 10000
    window: int = 50
    batch: int = 200
    epochs: int = 50
    lr: float = 0.2
    """Adam's initial step size; it decays exponentially to ``lr * lr_final``."""
    lr_final: float = 1e-4
    analog_beta2: float = 0.99
    """Adam's second-moment decay in the gate and motor layers (the threshold layers keep
    torch's 0.999): its memory of the large gradients of the first epoch lasts about
    1 / (1 - beta2) steps, and at 0.999 (20 epochs) it held a wrongly signed gain almost
    still for 15 epochs (seed 0's z_c)."""
    hold: float = 0.9
    """Fraction of the steps at the initial step size before the decay starts."""
    edge: float = 0.5
    """Fraction of training samples drawn beside a threshold (``controllers.sampling``)."""
    corners: float = 0.2
    """Fraction of the gate and motor layers' samples at workspace corners."""
    wide: float = 0.5
    """Fraction of the gate and motor layers' grasper positions drawn over the whole
    encodable box (the margin around the workspace included) rather than the workspace."""
    tau_max: float = 2.0
    """Upper bound (s) of a trained time constant: the specified ones are 0.1-0.3 s, and a
    tau this long still covers 91 % of the way to the fixed point within the 50-step
    window, so the window's loss keeps teaching the steady map (a longer tau, reached
    while the map was still wrong, froze the window near its initial state)."""
    binary_conductance: tuple[float, float] = (0.3, 3.0)
    analog_conductance: tuple[float, float] = (1e-3, 1e-2)
    """Log-uniform ranges of the random initial conductances: threshold layers, gate and
    motor layers (whose specified maps are affine: small conductances start them so)."""
    seed: int = 0
    init: Init = "random"
    layers: tuple[str, ...] = LAYER_NAMES
    thresholds: Thresholds = field(default_factory=Thresholds)
    held_out: int = 4000
    """Examples for validation (the error per epoch) and as many again for the test figures."""

    def as_dict(self) -> dict[str, object]:
        d = asdict(self)
        d["thresholds"] = self.thresholds.as_dict()
        d["layers"] = list(self.layers)
        return d


@dataclass
class LayerReport:
    name: str
    losses: list[float]
    """Mean training loss of every epoch."""
    errors: list[float]
    """Validation error at the start (index 0) and after every epoch: the fraction of
    wrong outputs (binary layers) or the RMS steady error in mm (gate, motor)."""
    metrics: dict[str, float]
    seconds: float


ProgressFn = Callable[[str, int, float], None]


def _currents(layer: Layer) -> np.ndarray:
    return np.isin(np.array(layer.inputs), READINGS)[None, :]


def to_module(layer: Layer, dt: float) -> SNSLayer:
    return SNSLayer(
        tau=layer.tau,
        b=layer.b,
        W_in=layer.W,
        V_in=layer.V,
        E_lo=layer.E_lo,
        E_hi=layer.E_hi,
        dt=dt,
        mask_in=layer.mask,
        conductance_mask=layer.mask & ~_currents(layer),
    )


def from_module(module: SNSLayer, like: Layer) -> Layer:
    p = module.numpy_parameters()
    return Layer(
        like.name,
        like.neurons,
        like.inputs,
        tau=p["tau"],
        b=p["b"],
        W=p["W"],
        V=p["V"],
        E_lo=p["E_lo"],
        E_hi=p["E_hi"],
        mask=like.mask.copy(),
    )


def randomise(
    layer: Layer, rng: np.random.Generator, conductance: tuple[float, float] = (0.3, 3.0)
) -> Layer:
    """Random parameters inside the layer's masks: conductances log-uniform on the range
    given, reversal potentials and current gains normal, activation ranges log-uniform on
    0.3..3 and, for neurons with a time constant, tau log-uniform on 0.05..2 s."""
    m = layer.mask
    synapses = m & ~_currents(layer)
    lo, hi = np.log(conductance[0]), np.log(conductance[1])
    g = np.exp(rng.uniform(lo, hi, m.shape)) * synapses
    e = rng.normal(0.0, 3.0, m.shape)
    w = np.where(synapses, g * e, rng.normal(0.0, 1.0, m.shape))
    e_lo = rng.normal(0.0, 0.3, layer.n)
    span = np.exp(rng.uniform(np.log(0.3), np.log(3.0), layer.n))
    tau = np.where(layer.tau > 0, np.exp(rng.uniform(np.log(0.05), np.log(2.0), layer.n)), 0.0)
    return Layer(
        layer.name,
        layer.neurons,
        layer.inputs,
        tau=tau,
        b=rng.normal(0.0, 1.0, layer.n),
        W=w * m,
        V=g,
        E_lo=e_lo,
        E_hi=e_lo + span,
        mask=m.copy(),
    )


def one_sided_loss(module: SNSLayer, u: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
    """Mean squared error of the normalised potential, one-sided at labels 0 and 1.

    Past an edge the error is the distance to that edge in units of the activation range
    held fixed for the step (detached), so widening the range to shrink the error of a
    misclassified example is no descent direction; narrowing it about the switching point
    always is.
    """
    width = torch.exp(module.log_range).detach()
    below = (u - module.E_lo) / width
    above = (u - module.E_hi) / width
    err = torch.where(
        y >= 1.0,
        torch.clamp(above, max=0.0),
        torch.where(y <= 0.0, torch.clamp(below, min=0.0), module.normalised(u) - y),
    )
    return (err**2).mean()


class _Data:
    def __init__(
        self, layer: Layer, cfg: TrainingConfig, n: int, rng: np.random.Generator, held_out: bool
    ):
        # Threshold layers train beside their thresholds; the analog ones over the whole
        # workspace; held-out figures use the evaluation's distribution.
        binary = layer.name in BINARY_LAYERS
        if held_out:
            mix = Mix()
        elif binary:
            mix = Mix(edge=cfg.edge)
        else:
            mix = Mix(near=0.0, corners=cfg.corners, wide=cfg.wide)
        cols = layer_columns(n, rng, cfg.thresholds, mix)
        x, y = layer_arrays(layer.inputs, layer.neurons, layer.name, cols)
        self.x = torch.as_tensor(x)
        self.steady = torch.as_tensor(y)
        self.binary = binary
        self.h0: torch.Tensor | None = None
        self.y = self.steady
        if layer.dynamic:
            # Initial activities; the module maps them to potentials with its E_lo, E_hi.
            h0 = rng.uniform(0.0, 1.0, (n, layer.n))
            self.h0 = torch.as_tensor(h0)
            self.y = torch.as_tensor(motor_trajectory(y, h0, cfg.window, cfg.dt))

    def loss(self, module: SNSLayer, idx: torch.Tensor | slice, window: int) -> torch.Tensor:
        x = self.x[idx]
        if self.h0 is None:
            u = module(x.unsqueeze(1))[:, 0]
        else:
            u = module.constant_input(x, module.potential(self.h0[idx]), window)
            # The window's limit too: with a time constant grown too long the window
            # barely leaves h0, and only this term still teaches the steady map.
            steady = module.fixed_point(x)
            return one_sided_loss(module, u, self.y[idx]) + one_sided_loss(
                module, steady, self.steady[idx]
            )
        return one_sided_loss(module, u, self.y[idx])

    @torch.no_grad()
    def error(self, module: SNSLayer) -> float:
        """Validation figure: fraction of wrong binary outputs, or RMS error in mm."""
        x = self.x.unsqueeze(1)
        if self.h0 is None:
            act, label = module.activity(module(x)[:, 0]), self.steady
        else:
            u = module.constant_input(self.x, module.potential(self.h0), self.y.shape[1])
            act, label = module.activity(u), self.y
        if self.binary:
            return float(((act > 0.5) != (label > 0.5)).double().mean())
        return float(torch.sqrt(((act - label) ** 2).mean()) * 600.0)


def train_layer(
    layer: Layer, cfg: TrainingConfig, rng: np.random.Generator, progress: ProgressFn | None
) -> tuple[Layer, LayerReport]:
    start = time.perf_counter()
    torch.manual_seed(int(rng.integers(2**31)))
    train = _Data(layer, cfg, cfg.examples, rng, held_out=False)
    val = _Data(layer, cfg, cfg.held_out, rng, held_out=True)
    test = _Data(layer, cfg, cfg.held_out, rng, held_out=True)
    module = to_module(layer, cfg.dt)
    # Log-parameters are scale-free (a step is a relative change). In a threshold layer
    # they keep their step size, so activation ranges keep narrowing towards sharp
    # switches; elsewhere they decay with the additive parameters (W, b, E_mid), whose
    # steps must become ever finer to place thresholds and slopes: the step size is held
    # for the first part of training and then decays exponentially to lr * lr_final.
    logs = [module.rho_in, module.rho_rec, module.log_tau, module.log_range]
    additive = [module.W_in, module.W_rec, module.b, module.E_mid]
    binary = layer.name in BINARY_LAYERS
    betas = (0.9, 0.999 if binary else cfg.analog_beta2)
    opt = torch.optim.Adam([{"params": additive}, {"params": logs}], lr=cfg.lr, betas=betas)
    steps = cfg.epochs * math.ceil(cfg.examples / cfg.batch)
    hold = cfg.hold * steps

    def decay(k: int) -> float:
        return float(cfg.lr_final ** min(max(k - hold, 0.0) / max(steps - hold, 1.0), 1.0))

    sched = torch.optim.lr_scheduler.LambdaLR(opt, [decay, (lambda k: 1.0) if binary else decay])

    losses: list[float] = []
    errors = [val.error(module)]
    for epoch in range(1, cfg.epochs + 1):
        perm = torch.randperm(cfg.examples)
        total = 0.0
        for i in range(0, cfg.examples, cfg.batch):
            opt.zero_grad()
            loss = train.loss(module, perm[i : i + cfg.batch], cfg.window)
            loss.backward()
            opt.step()
            sched.step()
            module.project_(cfg.tau_max)
            total += float(loss.detach()) * len(perm[i : i + cfg.batch])
        losses.append(total / cfg.examples)
        errors.append(val.error(module))
        if progress is not None:
            progress(layer.name, epoch, errors[-1])
    trained = from_module(module, layer)
    metrics = layer_metrics(trained, test.x.numpy(), test.steady.numpy(), cfg)
    return trained, LayerReport(layer.name, losses, errors, metrics, time.perf_counter() - start)


def layer_metrics(
    layer: Layer, x: np.ndarray, label: np.ndarray, cfg: TrainingConfig
) -> dict[str, float]:
    """Held-out figures: accuracy for logic layers, steady errors in mm for the others."""
    if layer.dynamic:
        h = np.zeros((len(x), layer.n))
        for _ in range(10 * cfg.window):
            h = layer.potentials(x, h, cfg.dt)
        act = layer.activity(h)
    else:
        act = layer.activity(layer.potentials(x, None, cfg.dt))
    if layer.name in BINARY_LAYERS:
        return {"accuracy": float(((act > 0.5) == (label > 0.5)).mean())}
    scale = np.full(layer.n, 600.0)
    if layer.name == "motor":
        scale[-1] = 19.0
    err = np.abs(act - label) * scale
    pos = err[:, :3] if layer.name == "motor" else err
    out = {"max_error_mm": float(pos.max()), "p99_error_mm": float(np.percentile(pos, 99))}
    if layer.name == "motor":
        out["jaw_max_error_mm"] = float(err[:, 3].max())
    return out


def train_all(
    cfg: TrainingConfig,
    progress: ProgressFn | None = None,
    network: list[Layer] | None = None,
) -> tuple[list[Layer], list[LayerReport]]:
    """Train the configured layers of ``network`` (default: the grasper's hand-derived
    layers, e.g. with a grasp mode's circuit added); the others keep their parameters.
    Every neuron of a trained layer needs a target in ``controllers.layer_targets``."""
    torch.set_num_threads(1)
    rng = np.random.default_rng(cfg.seed)
    layers, reports = [], []
    for layer in network if network is not None else analytic_layers(cfg.thresholds):
        if layer.name not in cfg.layers:
            layers.append(layer)
            continue
        binary = layer.name in BINARY_LAYERS
        init_g = cfg.binary_conductance if binary else cfg.analog_conductance
        start = randomise(layer, rng, init_g) if cfg.init == "random" else layer
        trained, report = train_layer(start, cfg, rng, progress)
        layers.append(trained)
        reports.append(report)
    return layers, reports
