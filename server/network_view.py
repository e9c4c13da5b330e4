"""The controller's network as data for the dashboard: layers, neurons and synapses.

Built once from the shipped weights (``controllers``' own layer records), so the diagram
and the neuron explorer always show the network the trials run. A synapse's kind follows
from its reversal potential ``E = W / V`` relative to rest (Eq. 5's RNN form): above rest
excitatory, below inhibitory, at rest shunting; the 12 sensor inputs are currents
(``V = 0``) whose sign is that of ``W``.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any

from controllers import PHASE_NAMES
from controllers.encoding import READINGS
from controllers.weights_io import DEFAULT_WEIGHTS, load_layers

ROMAN = ("I", "II", "III", "IV", "V", "VI", "VII", "VIII", "IX")
LAYER_TITLES = {
    "receptor": "receptors",
    "detector": "detectors",
    "transition": "transition",
    "command": "command",
    "inter": "interneurons",
    "gate": "gates",
    "motor": "motor",
}


def synapse_kind(w: float, v: float) -> str:
    if v == 0.0:
        return "excitatory" if w > 0 else "inhibitory"
    if w == 0.0:
        return "shunting"
    return "excitatory" if w > 0 else "inhibitory"


@lru_cache(maxsize=1)
def network_description() -> dict[str, Any]:
    """Layers in evaluation order (sensor inputs first), synapses, phases and weights hash."""
    layers, digest = load_layers(DEFAULT_WEIGHTS)
    out_layers: list[dict[str, Any]] = [
        {"name": "sensors", "title": "sensor inputs", "neurons": list(READINGS), "recorded": False}
    ]
    synapses: list[dict[str, Any]] = []
    for layer in layers:
        out_layers.append(
            {
                "name": layer.name,
                "title": LAYER_TITLES.get(layer.name, layer.name),
                "neurons": list(layer.neurons),
                "recorded": True,
            }
        )
        for i, post in enumerate(layer.neurons):
            for j, pre in enumerate(layer.inputs):
                if not layer.mask[i, j]:
                    continue
                w, v = float(layer.W[i, j]), float(layer.V[i, j])
                if w == 0.0 and v == 0.0:
                    continue
                synapses.append(
                    {"pre": pre, "post": post, "kind": synapse_kind(w, v), "g": v, "w": w}
                )
    return {
        "weights_sha256": digest,
        "layers": out_layers,
        "synapses": synapses,
        "phases": [
            {"number": k, "roman": ROMAN[k - 1], "name": name}
            for k, name in enumerate(PHASE_NAMES, start=1)
        ],
        "command_neurons": list(PHASE_NAMES[:-1]),
    }
