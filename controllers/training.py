"""Layer-wise supervised training of the grasper SNS by BPTT (Table 1 of the paper).

Each layer is trained alone on randomly sampled constant input series (its inputs are the
specified outputs of the layers before it, ``controllers.sampling``) against its specified
outputs (``controllers.layer_targets``), with Adam on the mean squared error. Layers start
from the hand-derived conductances of ``controllers.grasper_design`` (``init="analytic"``,
then fine-tuned) or from random conductances inside the same synapse masks
(``init="random"``). The epoch with the lowest validation loss is kept (epoch 0 = start).

For an algebraic layer (tau = 0) under a constant, teacher-forced input series every step
of a window is identical (h_t depends on the inputs only), so its window loss equals one
step's and the trainer evaluates it once: the same loss and gradient, without 49 copies.
The motor layer (tau > 0) is unrolled over the full window from random initial states
against the first-order lag the specification asks for.

Binary layers use the MSE between activity and label, measured on the potential past the
edge of the activation range (a saturated neuron on the wrong side still gets a gradient).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Literal

import numpy as np
import torch

from controllers.encoding import READINGS, Thresholds
from controllers.evaluation import evaluate
from controllers.grasper_design import DT_S, analytic_layers
from controllers.layer_targets import motor_trajectory
from controllers.network import Layer
from controllers.sampling import layer_arrays, layer_columns
from controllers.sns_torch import SNSLayer
from controllers.weights_io import save_layers

BINARY_LAYERS = ("receptor", "detector", "transition", "command", "inter")
Init = Literal["analytic", "random"]


@dataclass(frozen=True)
class TrainingConfig:
    """Table 1 defaults: dt 0.1 s, 10000 examples, window 50, batch 200, 50 epochs."""

    dt: float = DT_S
    examples: int = 10000
    window: int = 50
    batch: int = 200
    epochs: int = 50
    lr: float = 1e-4
    seed: int = 0
    init: Init = "analytic"
    layers: tuple[str, ...] = (
        "receptor",
        "detector",
        "transition",
        "command",
        "inter",
        "gate",
        "motor",
    )
    thresholds: Thresholds = field(default_factory=Thresholds)
    held_out: int = 4000
    """Examples for validation (epoch selection) and as many again for the test figures."""

    def as_dict(self) -> dict[str, object]:
        d = asdict(self)
        d["thresholds"] = self.thresholds.as_dict()
        d["layers"] = list(self.layers)
        return d


@dataclass
class LayerReport:
    name: str
    losses: list[float]
    best_epoch: int
    metrics: dict[str, float]
    seconds: float


ProgressFn = Callable[[str, int, float], None]


def to_module(layer: Layer, dt: float) -> SNSLayer:
    conductance_mask = layer.mask & ~np.isin(np.array(layer.inputs), READINGS)[None, :]
    return SNSLayer(
        tau=layer.tau,
        b=layer.b,
        W_in=layer.W,
        V_in=layer.V,
        E_lo=layer.E_lo,
        E_hi=layer.E_hi,
        dt=dt,
        mask_in=layer.mask,
        conductance_mask=conductance_mask,
    )


def from_module(module: SNSLayer, like: Layer) -> Layer:
    out = like.copy()
    with torch.no_grad():
        out.W = (module.W_in * module.mask_in).numpy().copy()
        out.V = (module.V_in * module.mask_v).numpy().copy()
        out.b = module.b.numpy().copy()
    return out


def randomise(layer: Layer, rng: np.random.Generator) -> Layer:
    """Random conductances and reversal potentials inside the layer's masks."""
    out = layer.copy()
    m = layer.mask
    current = np.isin(np.array(layer.inputs), READINGS)[None, :]
    g = rng.uniform(0.5, 1.5, m.shape) * m * ~current
    e = rng.normal(0.0, 3.0, m.shape)
    out.V = g
    out.W = np.where(current, rng.normal(0.0, 1.0, m.shape) * m, g * e)
    out.b = rng.normal(0.0, 1.0, layer.n)
    return out


def _loss(name: str, module: SNSLayer, u: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
    norm = (u - module.E_lo) / (module.E_hi - module.E_lo)
    if name in BINARY_LAYERS:
        err = torch.where(y > 0.5, torch.clamp(norm - 1.0, max=0.0), torch.clamp(norm, min=0.0))
    else:
        err = torch.clamp(norm, 0.0, 1.0) - y
    return (err**2).mean()


class _Data:
    def __init__(self, layer: Layer, cfg: TrainingConfig, n: int, rng: np.random.Generator):
        cols = layer_columns(n, rng, cfg.thresholds)
        x, y = layer_arrays(layer.inputs, layer.neurons, layer.name, cols)
        self.x = torch.as_tensor(x)
        if layer.dynamic:
            h0 = rng.uniform(0.0, 1.0, (n, layer.n))
            self.h0: torch.Tensor | None = torch.as_tensor(h0)
            self.y = torch.as_tensor(motor_trajectory(y, h0, cfg.window, cfg.dt))
            self.steady = torch.as_tensor(y)
        else:
            self.h0, self.y, self.steady = None, torch.as_tensor(y), torch.as_tensor(y)

    def run(self, module: SNSLayer, idx: torch.Tensor | slice, window: int) -> torch.Tensor:
        h0 = None if self.h0 is None else self.h0[idx]
        steps = window if self.h0 is not None else 1
        x = self.x[idx].unsqueeze(1).expand(-1, steps, -1)
        u = module(x, h0)
        return u if self.h0 is not None else u[:, 0]


def train_layer(
    layer: Layer, cfg: TrainingConfig, rng: np.random.Generator, progress: ProgressFn | None
) -> tuple[Layer, LayerReport]:
    start = time.perf_counter()
    torch.manual_seed(int(rng.integers(2**31)))
    train = _Data(layer, cfg, cfg.examples, rng)
    val = _Data(layer, cfg, cfg.held_out, rng)
    test = _Data(layer, cfg, cfg.held_out, rng)
    module = to_module(layer, cfg.dt)
    opt = torch.optim.Adam([module.W_in, module.V_in, module.b], lr=cfg.lr)

    def val_loss() -> float:
        with torch.no_grad():
            return float(_loss(layer.name, module, val.run(module, slice(None), cfg.window), val.y))

    best, best_epoch = val_loss(), 0
    best_state = {k: v.clone() for k, v in module.state_dict().items()}
    losses = [best]
    for epoch in range(1, cfg.epochs + 1):
        perm = torch.randperm(cfg.examples)
        for i in range(0, cfg.examples, cfg.batch):
            idx = perm[i : i + cfg.batch]
            opt.zero_grad()
            loss = _loss(layer.name, module, train.run(module, idx, cfg.window), train.y[idx])
            loss.backward()
            opt.step()
            module.project_()
        current = val_loss()
        losses.append(current)
        if current < best:
            best, best_epoch = current, epoch
            best_state = {k: v.clone() for k, v in module.state_dict().items()}
        if progress is not None:
            progress(layer.name, epoch, current)
    module.load_state_dict(best_state)
    trained = from_module(module, layer)
    metrics = layer_metrics(trained, test, cfg)
    return trained, LayerReport(
        layer.name, losses, best_epoch, metrics, time.perf_counter() - start
    )


def layer_metrics(layer: Layer, data: _Data, cfg: TrainingConfig) -> dict[str, float]:
    """Held-out figures: accuracy for logic layers, errors in mm for the position layers."""
    x = data.x.numpy()
    if layer.dynamic:
        h = data.h0.numpy() if data.h0 is not None else np.zeros((len(x), layer.n))
        for _ in range(10 * cfg.window):
            h = layer.potentials(x, h, cfg.dt)
        act = layer.activity(h)
    else:
        act = layer.activity(layer.potentials(x, None, cfg.dt))
    label = data.steady.numpy()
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
    cfg: TrainingConfig, progress: ProgressFn | None = None
) -> tuple[list[Layer], list[LayerReport]]:
    """Train the configured layers (the others keep their analytic parameters)."""
    torch.set_num_threads(1)
    rng = np.random.default_rng(cfg.seed)
    layers, reports = [], []
    for layer in analytic_layers(cfg.thresholds):
        if layer.name not in cfg.layers:
            layers.append(layer)
            continue
        start = randomise(layer, rng) if cfg.init == "random" else layer
        trained, report = train_layer(start, cfg, rng, progress)
        layers.append(trained)
        reports.append(report)
    return layers, reports


def train_and_save(
    cfg: TrainingConfig,
    output: Path,
    progress: ProgressFn | None = None,
    eval_examples: int = 20000,
) -> dict[str, object]:
    """Train, evaluate end to end, write weights + JSON record; return the record."""
    start = time.perf_counter()
    layers, reports = train_all(cfg, progress)
    wall = time.perf_counter() - start
    record: dict[str, object] = {
        "training": cfg.as_dict(),
        "training_wall_s": round(wall, 2),
        "torch": torch.__version__,
        "created_utc": datetime.now(UTC).isoformat(timespec="seconds"),
        "layers": {
            r.name: {
                "held_out": r.metrics,
                "best_epoch": r.best_epoch,
                "initial_val_loss": r.losses[0],
                "best_val_loss": min(r.losses),
                "seconds": round(r.seconds, 2),
            }
            for r in reports
        },
        "end_to_end": evaluate(layers, cfg.thresholds, n=eval_examples, seed=cfg.seed + 1),
    }
    record["sha256"] = save_layers(layers, output, record)
    return record
