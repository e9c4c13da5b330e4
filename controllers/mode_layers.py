"""Editing loaded layers for a grasp mode: add neurons and inputs, rebuild, swap layers in."""

from __future__ import annotations

from collections.abc import Sequence

from controllers.network import Layer, LayerBuilder


def extend(layer: Layer, neurons: Sequence[str] = (), inputs: Sequence[str] = ()) -> LayerBuilder:
    """A builder holding ``layer``'s parameters with extra (empty) neurons and inputs.

    An input the layer already reads keeps its one column: the runtime places every input
    by name, so a second column of the same name would silently replace the first's."""
    new_inputs = [name for name in dict.fromkeys(inputs) if name not in layer.inputs]
    lb = LayerBuilder(layer.name, [*layer.neurons, *neurons], [*layer.inputs, *new_inputs])
    n, m = layer.n, len(layer.inputs)
    lb.W[:n, :m], lb.V[:n, :m] = layer.W, layer.V
    lb.b[:n], lb.tau[:n] = layer.b, layer.tau
    lb.E_lo[:n], lb.E_hi[:n] = layer.E_lo, layer.E_hi
    return lb


def rebuild(lb: LayerBuilder, old: Layer) -> Layer:
    """Build ``lb``, keeping ``old``'s synapse mask (trained zeros stay trainable)."""
    layer = lb.build()
    mask = (layer.W != 0) | (layer.V != 0)
    mask[: old.n, : len(old.inputs)] |= old.mask
    return Layer(layer.name, layer.neurons, layer.inputs, layer.tau, layer.b, layer.W,
                 layer.V, layer.E_lo, layer.E_hi, mask)  # fmt: skip


def replace_layers(layers: list[Layer], *new: Layer) -> list[Layer]:
    """``layers`` with each layer of ``new`` in place of the one of the same name."""
    by_name = {layer.name: layer for layer in new}
    return [by_name.get(layer.name, layer) for layer in layers]
