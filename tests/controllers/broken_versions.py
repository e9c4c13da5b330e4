"""Controller versions that must be refused: weights edited after their record was written
(checksum mismatch) and a set whose record shows it fails the specification, installed
side by side with a copy of the default that must still run."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np

from controllers.weights_io import DEFAULT_WEIGHTS

REFUSALS = {
    "tampered": r"tampered\.npz is corrupt: sha256 \w+\.\.\. does not match",
    "failing": r"failing\.npz fails its specification check: phase_accuracy is 0\.5",
}
"""Each broken version's name and the message (a regex) that refuses it."""


def install(directory: Path) -> dict[str, Path]:
    """``lab-copy`` (a good copy of the default), ``tampered`` and ``failing`` in
    ``directory``, by name."""
    directory.mkdir(parents=True, exist_ok=True)
    paths = {}
    for name in ("lab-copy", *REFUSALS):
        paths[name] = directory / f"{name}.npz"
        shutil.copy(DEFAULT_WEIGHTS, paths[name])
        shutil.copy(DEFAULT_WEIGHTS.with_suffix(".json"), paths[name].with_suffix(".json"))
    with np.load(paths["tampered"]) as data:
        arrays = {key: data[key] for key in data.files}
    first = sorted(arrays)[0]
    arrays[first] = arrays[first] * 1.01
    np.savez(paths["tampered"], **arrays)  # type: ignore[arg-type]
    record_file = paths["failing"].with_suffix(".json")
    record = json.loads(record_file.read_text())
    record["end_to_end"]["phase_accuracy"] = 0.5
    record_file.write_text(json.dumps(record))
    return paths
