"""Named controller versions: weight sets with their record, shipped or trained by the user.

A version is a ``<name>.npz`` weights file with its ``<name>.json`` record (sha256,
training configuration, evaluation figures, specification check). Shipped versions live
in ``controllers/weights/`` (``grasper`` is the hand-derived design and the default);
``grasper train`` writes new ones to the user's controller directory
(``$GRASPER_CONTROLLERS_DIR``, else ``$XDG_DATA_HOME/sns-grasper/controllers``, else
``~/.local/share/sns-grasper/controllers``). ``resolve`` turns a version name or a path
into a weights file.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from controllers.errors import WeightsError
from controllers.evaluation import specification_failures
from controllers.weights_io import DEFAULT_WEIGHTS, WEIGHTS_DIR, read_metadata, sha256_of

DEFAULT_VERSION = DEFAULT_WEIGHTS.stem


def user_dir() -> Path:
    """Where ``grasper train`` writes new versions by default."""
    explicit = os.environ.get("GRASPER_CONTROLLERS_DIR")
    if explicit:
        return Path(explicit)
    data = os.environ.get("XDG_DATA_HOME") or str(Path.home() / ".local" / "share")
    return Path(data) / "sns-grasper" / "controllers"


@dataclass(frozen=True)
class Version:
    name: str
    path: Path
    shipped: bool
    record: dict[str, Any]

    def status(self) -> str:
        """What loading this version would say: ``ok``, ``no record``, ``corrupt`` (the
        weights' sha256 differs from the record's) or ``fails specification`` (the
        record's end-to-end figures miss it)."""
        recorded = self.record.get("sha256")
        if recorded is None:
            return "no record"
        if sha256_of(self.path) != recorded:
            return "corrupt"
        figures = self.record.get("end_to_end")
        return "ok" if not specification_failures(figures or {}) else "fails specification"

    def summary(self) -> dict[str, Any]:
        """What ``grasper controllers list --json`` prints for this version."""
        status = self.status()
        return {
            "name": self.name,
            "shipped": self.shipped,
            "default": self.shipped and self.name == DEFAULT_VERSION,
            "path": str(self.path),
            "origin": self.record.get("origin", "unknown"),
            "sha256": self.record.get("sha256"),
            "training": self.record.get("training"),
            "end_to_end": self.record.get("end_to_end", {}),
            "status": status,
            "specification_passed": status == "ok",
            "created_utc": self.record.get("created_utc"),
        }


def list_versions() -> list[Version]:
    """Shipped versions first (the default leading), then the user's, by name."""
    found: list[Version] = []
    for directory, shipped in ((WEIGHTS_DIR, True), (user_dir(), False)):
        if not directory.is_dir():
            continue
        for path in sorted(directory.glob("*.npz")):
            try:
                record = read_metadata(path)
            except WeightsError:
                record = {"origin": "unreadable record"}
            found.append(Version(path.stem, path, shipped, record))
    found.sort(key=lambda v: (not v.shipped, v.name != DEFAULT_VERSION, v.name))
    return found


def resolve(name_or_path: str | Path | None) -> Path:
    """The weights file of a version name (shipped first, then the user's) or a path."""
    if name_or_path is None:
        return DEFAULT_WEIGHTS
    text = str(name_or_path)
    candidate = Path(text)
    if isinstance(name_or_path, Path) or text.endswith(".npz") or os.sep in text:
        return candidate
    for directory in (WEIGHTS_DIR, user_dir()):
        path = directory / f"{text}.npz"
        if path.is_file():
            return path
    names = ", ".join(v.name for v in list_versions()) or "none"
    raise WeightsError(
        f"no controller version named {text!r} (known: {names}); "
        "pass a version name from `grasper controllers list` or a path to a .npz file"
    )
