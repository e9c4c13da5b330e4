"""The ``grasper train --plot`` figure: every layer's loss and validation error per epoch."""

from __future__ import annotations

from pathlib import Path
from typing import Any


def plot_training(record: dict[str, Any], path: Path) -> None:
    """Two panels (training loss; validation error: fraction wrong or RMS mm) per layer."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    layers: dict[str, Any] = record["layers"]
    fig, (ax_loss, ax_err) = plt.subplots(1, 2, figsize=(11, 4.2), constrained_layout=True)
    for name, info in layers.items():
        loss = info["train_loss"]
        ax_loss.semilogy(range(1, len(loss) + 1), [max(v, 1e-12) for v in loss], label=name)
        err = info["val_error"]
        ax_err.semilogy(range(len(err)), [max(v, 1e-6) for v in err], label=name)
    ax_loss.set(xlabel="epoch", ylabel="mean training loss", title="training loss")
    ax_err.set(
        xlabel="epoch",
        ylabel="fraction wrong (logic layers) / RMS error, mm (gate, motor)",
        title="validation error (floored at 1e-6)",
    )
    ax_err.legend(fontsize=8, loc="upper right")
    training = record.get("training") or {}
    fig.suptitle(
        f"grasper train: init {training.get('init')}, seed {training.get('seed')}, "
        f"{training.get('epochs')} epochs"
    )
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
