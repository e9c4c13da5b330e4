"""``GET /controller/network``: the SNS the trials run, for the network diagram and explorer."""

from __future__ import annotations

from typing import Literal

from fastapi import APIRouter
from pydantic import BaseModel, Field

from server.network_view import network_description

router = APIRouter(tags=["controller"])


class LayerOut(BaseModel):
    name: str
    title: str
    neurons: list[str]
    recorded: bool = Field(description="true if every step logs these neurons' activities")


class SynapseOut(BaseModel):
    pre: str
    post: str
    kind: Literal["excitatory", "inhibitory", "shunting"]
    g: float = Field(description="conductance V = G / g_m (0 for a sensor current)")
    w: float = Field(description="W = G E / g_m")


class PhaseOut(BaseModel):
    number: int
    roman: str
    name: str


class NetworkOut(BaseModel):
    weights_sha256: str
    layers: list[LayerOut] = Field(description="in evaluation order, sensor inputs first")
    synapses: list[SynapseOut]
    phases: list[PhaseOut] = Field(description="phase k is command neuron k; IX is done")
    command_neurons: list[str]


@router.get("/controller/network")
def get_network() -> NetworkOut:
    """Every layer with its neurons, every synapse with its kind, and the phases I-IX."""
    return NetworkOut.model_validate(network_description())
