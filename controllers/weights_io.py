"""Reading and writing trained grasper weights: an ``.npz`` of arrays plus a JSON record.

``grasper.npz`` holds, per layer, ``<layer>/<field>`` arrays (tau, b, W, V, E_lo, E_hi,
mask, neurons, inputs); no pickles, so a file cannot run code when loaded. ``grasper.json``
next to it records the training configuration, the evaluation figures and the sha256 of
the ``.npz``; a mismatch means the pair is corrupt and loading fails. Loading also refuses
a set whose recorded end-to-end figures miss the specification of
``controllers.evaluation`` (or that has no record), unless ``strict=False``.
"""

from __future__ import annotations

import hashlib
import io
import json
import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any, cast

import numpy as np

from controllers.encoding import Thresholds
from controllers.errors import ParameterError, WeightsError
from controllers.evaluation import specification_failures
from controllers.grasper_design import analytic_layers
from controllers.network import Layer

WEIGHTS_DIR = Path(__file__).resolve().parent / "weights"
DEFAULT_WEIGHTS = WEIGHTS_DIR / "grasper.npz"
_FIELDS = ("tau", "b", "W", "V", "E_lo", "E_hi", "mask")


def metadata_path(weights: Path) -> Path:
    return weights.with_suffix(".json")


def sha256_of(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def save_layers(layers: list[Layer], path: Path, metadata: dict[str, Any]) -> str:
    """Write the weights and their JSON record; return the weights' sha256."""
    arrays: dict[str, np.ndarray] = {}
    for layer in layers:
        for name in _FIELDS:
            arrays[f"{layer.name}/{name}"] = getattr(layer, name)
        arrays[f"{layer.name}/neurons"] = np.array(layer.neurons)
        arrays[f"{layer.name}/inputs"] = np.array(layer.inputs)
    buf = io.BytesIO()
    np.savez(buf, **cast(dict[str, Any], arrays))
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(buf.getvalue())
    digest = sha256_of(path)
    record = {**metadata, "weights_file": path.name, "sha256": digest}
    metadata_path(path).write_text(json.dumps(record, indent=2, sort_keys=True) + "\n")
    return digest


def read_metadata(path: Path) -> dict[str, Any]:
    meta_file = metadata_path(path)
    if not meta_file.exists():
        return {}
    try:
        record = json.loads(meta_file.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise WeightsError(f"weights metadata {meta_file} is unreadable: {exc}") from None
    if not isinstance(record, dict):
        raise WeightsError(f"weights metadata {meta_file} is not a JSON object")
    return record


def load_layers(path: Path, strict: bool = True) -> tuple[list[Layer], str]:
    """Load and check weights against the network's structure; return (layers, sha256).

    ``strict`` also requires the record and its figures to meet the specification."""
    if not path.is_file():
        raise WeightsError(f"weights file {path} does not exist (run `grasper train` to create it)")
    digest = sha256_of(path)
    expected = read_metadata(path).get("sha256")
    if expected is not None and expected != digest:
        raise WeightsError(
            f"weights file {path} is corrupt: sha256 {digest[:12]}... does not match "
            f"{str(expected)[:12]}... recorded in {metadata_path(path).name}"
        )
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {key: data[key] for key in data.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise WeightsError(f"weights file {path} is not a readable .npz: {exc}") from None
    layers = [_layer_from_arrays(reference, arrays, path) for reference in analytic_layers()]
    if strict:
        _check_specification(path)
    return layers, digest


def _check_specification(path: Path) -> None:
    record = read_metadata(path)
    if "sha256" not in record:
        raise WeightsError(
            f"weights file {path} has no record {metadata_path(path).name} with its checksum "
            "and evaluation figures; write weights with `grasper train`"
        )
    figures = record.get("end_to_end")
    failures = specification_failures(figures if isinstance(figures, dict) else {})
    if failures:
        raise WeightsError(
            f"weights file {path} fails its specification check: " + "; ".join(failures)
        )


def _layer_from_arrays(reference: Layer, arrays: dict[str, np.ndarray], path: Path) -> Layer:
    name = reference.name
    missing = [f for f in (*_FIELDS, "neurons", "inputs") if f"{name}/{f}" not in arrays]
    if missing:
        raise WeightsError(f"weights file {path} lacks layer {name!r} fields {missing}")
    neurons = tuple(str(v) for v in arrays[f"{name}/neurons"])
    inputs = tuple(str(v) for v in arrays[f"{name}/inputs"])
    if neurons != reference.neurons or inputs != reference.inputs:
        raise WeightsError(
            f"weights file {path}: layer {name!r} does not match this network's neurons/inputs"
        )

    def field(key: str) -> np.ndarray:
        return np.asarray(arrays[f"{name}/{key}"], dtype=np.float64)

    try:
        layer = Layer(
            name,
            neurons,
            inputs,
            tau=field("tau"),
            b=field("b"),
            W=field("W"),
            V=field("V"),
            E_lo=field("E_lo"),
            E_hi=field("E_hi"),
            mask=np.asarray(arrays[f"{name}/mask"], dtype=bool),
        )
    except ParameterError as exc:
        raise WeightsError(f"weights file {path}: {exc}") from None
    if not np.array_equal(layer.mask, reference.mask):
        raise WeightsError(f"weights file {path}: layer {name!r} has a different synapse mask")
    return layer


def thresholds_of(metadata: Mapping[str, object]) -> Thresholds:
    """The thresholds a weight set was made for: its record's ``thresholds``, else
    ``training.thresholds`` (records of older versions), else the defaults."""
    recorded = metadata.get("thresholds")
    if not isinstance(recorded, Mapping):
        training = metadata.get("training")
        recorded = training.get("thresholds") if isinstance(training, Mapping) else None
    return Thresholds(**recorded) if isinstance(recorded, Mapping) else Thresholds()
