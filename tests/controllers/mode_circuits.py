"""Helpers for checking grasp-mode circuits layer by layer from chosen inputs."""

from __future__ import annotations

import numpy as np

from controllers import GrasperController
from controllers.encoding import READINGS, encode
from controllers.grasp_modes import GraspMode
from controllers.network import Layer


def mode_layers(mode: GraspMode) -> dict[str, Layer]:
    return {layer.name: layer for layer in GrasperController.load(grasp_mode=mode).layers}


def evaluate(layer: Layer, values: dict[str, float], u_prev: np.ndarray | None = None) -> dict:
    """The layer's activities for inputs given by name (missing inputs are 0); readings
    are given encoded. ``"_u"`` holds the potentials (for the dynamic motor layer)."""
    x = np.array([values.get(name, 0.0) for name in layer.inputs])
    tau = layer.tau if u_prev is not None else None
    u = layer.potentials(x, u_prev if tau is not None else None, 0.1)
    return dict(zip(layer.neurons, layer.activity(u), strict=True)) | {"_u": u}


def encoded_forces(forces: tuple[float, float, float]) -> dict[str, float]:
    s = encode(np.array([0.0] * 9 + list(forces)))
    return dict(zip(READINGS, s.tolist(), strict=True))
