"""How an experiment grasps: mode, force sensing, controller version and harm, validated.

``GraspSettings.from_dict`` reads the fields of an experiment's configuration named in
``GRASP_FIELDS`` (absent ones take their defaults, as in experiments stored before these
settings existed):

- ``grasp_mode``: a mode name of ``controllers.grasp_modes.GRASP_MODES`` or an object
  ``{"name": ..., <parameter>: value}`` with the parameters of ``GraspMode``;
- ``force_sensing``: one of ``sim.rig.FORCE_SENSING`` (``contact``, ``proxy``);
- ``controller``: a version name (``grasper controllers list``) or a ``.npz`` path, or
  ``{"name": ..., "sha256": ...}``; ``pinned()`` resolves it and fixes the weights'
  sha256, or checks that a stored one still matches;
- ``crush_force_n``: ``[low, high]`` N, each episode's crush force drawn uniformly from it
  and its mass capped to what friction holds under it (``sim.sweep.fragile_object``, the
  same fragile objects as ``grasper sim --sweep N --fragile``); the shape, size, friction
  and positions of the tasks do not change;
- ``yield_force_n``: N above which every object dents (4 N/mm).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from typing import Any

from controllers.errors import ControllerError
from controllers.grasp_modes import GRASP_MODES, GraspMode
from controllers.versions import DEFAULT_VERSION, resolve
from controllers.weights_io import load_layers
from experiments.errors import InvalidExperiment
from sim.errors import TaskError
from sim.objects import preset
from sim.rig import FORCE_SENSING
from sim.sweep import Harm

GRASP_FIELDS = ("grasp_mode", "force_sensing", "controller", "crush_force_n", "yield_force_n")
"""Second word of the seed of an episode's crush-force draw (its first is the task seed)."""
MODE_PARAMETERS = tuple(f.name for f in fields(GraspMode) if f.name != "name")


def _mode(value: Any) -> GraspMode:
    data = {"name": value} if isinstance(value, str) else value
    if not isinstance(data, dict) or not isinstance(data.get("name"), str):
        raise InvalidExperiment(
            "grasp_mode", f"must be a mode name or {{name, parameters}}, got {value!r}"
        )
    if data["name"] not in GRASP_MODES:
        raise InvalidExperiment(
            "grasp_mode", f"must be one of {', '.join(GRASP_MODES)}, got {data['name']!r}"
        )
    unknown = set(data) - {"name", *MODE_PARAMETERS}
    if unknown:
        raise InvalidExperiment(
            "grasp_mode", f"unknown parameters {', '.join(sorted(unknown))}; a mode takes"
            f" {', '.join(MODE_PARAMETERS)}",
        )  # fmt: skip
    for name in MODE_PARAMETERS:
        if name in data and not _is_number(data[name]):
            raise InvalidExperiment(f"grasp_mode.{name}", f"must be a number, got {data[name]!r}")
    try:
        return GraspMode(**data)
    except ControllerError as exc:
        raise InvalidExperiment("grasp_mode", str(exc)) from None


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _force(name: str, value: Any) -> float:
    """A harm force in the bounds the simulated objects accept."""
    if not _is_number(value):
        raise InvalidExperiment(name, f"must be a number of newtons, got {value!r}")
    cube = preset("cube")
    try:
        if name == "crush_force_n":
            cube.with_overrides(crush_force_n=float(value)).validate()
        else:
            cube.with_overrides(yield_force_n=float(value)).validate()
    except TaskError as exc:
        raise InvalidExperiment(name, str(exc)) from None
    return float(value)


def _crush(value: Any) -> tuple[float, float] | None:
    if value is None:
        return None
    if _is_number(value):
        value = [value, value]
    if not isinstance(value, list | tuple) or len(value) != 2:
        raise InvalidExperiment("crush_force_n", f"must be [low, high] N, got {value!r}")
    lo, hi = (_force("crush_force_n", v) for v in value)
    if lo > hi:
        raise InvalidExperiment("crush_force_n", f"must have low <= high, got [{lo}, {hi}]")
    return lo, hi


def _controller(value: Any) -> tuple[str, str | None]:
    data = {"name": value} if isinstance(value, str) else value
    if not isinstance(data, dict):
        data = {}
    name, digest = data.get("name"), data.get("sha256")
    if not isinstance(name, str) or not 0 < len(name) <= 500:
        raise InvalidExperiment(
            "controller", f"must be a version name, a .npz path or {{name, sha256}}, got {value!r}"
        )
    if digest is not None and not (isinstance(digest, str) and len(digest) == 64):
        raise InvalidExperiment("controller.sha256", f"must be 64 hex digits, got {digest!r}")
    return name, digest


@dataclass(frozen=True, slots=True)
class GraspSettings:
    mode: GraspMode = field(default_factory=GraspMode)
    force_sensing: str = "contact"
    controller: str = DEFAULT_VERSION
    controller_sha256: str | None = None
    crush_force_n: tuple[float, float] | None = None
    yield_force_n: float | None = None

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> GraspSettings:
        """The settings of a configuration; ``InvalidExperiment`` names the field at fault."""
        sensing = data.get("force_sensing", "contact")
        if sensing not in FORCE_SENSING:
            raise InvalidExperiment(
                "force_sensing", f"must be one of {', '.join(FORCE_SENSING)}, got {sensing!r}"
            )
        name, digest = _controller(data.get("controller", DEFAULT_VERSION))
        yield_force = data.get("yield_force_n")
        return cls(
            mode=_mode(data.get("grasp_mode", "original")),
            force_sensing=sensing,
            controller=name,
            controller_sha256=digest,
            crush_force_n=_crush(data.get("crush_force_n")),
            yield_force_n=None if yield_force is None else _force("yield_force_n", yield_force),
        )

    def to_dict(self) -> dict[str, Any]:
        return {
            "grasp_mode": self.mode.to_dict(),
            "force_sensing": self.force_sensing,
            "controller": self.controller_dict(),
            "crush_force_n": None if self.crush_force_n is None else list(self.crush_force_n),
            "yield_force_n": self.yield_force_n,
        }

    def controller_dict(self) -> dict[str, Any]:
        return {"name": self.controller, "sha256": self.controller_sha256}

    def pinned(self) -> GraspSettings:
        """These settings with the controller's weights found and their sha256 fixed;
        ``InvalidExperiment`` if the version is unknown, its weights changed since, or
        they fail their checksum or specification check (as a trial refuses them)."""
        try:
            path = resolve(self.controller)
        except ControllerError as exc:
            raise InvalidExperiment("controller", str(exc)) from None
        except ValueError as exc:  # a name the file system refuses (a NUL byte)
            raise InvalidExperiment("controller", f"not a usable name: {exc}") from None
        try:
            # Checks the weights against their record's checksum and the specification.
            digest = load_layers(path)[1]
        except ControllerError as exc:
            raise InvalidExperiment("controller", str(exc)) from None
        except (OSError, ValueError) as exc:
            why = getattr(exc, "strerror", None) or str(exc)
            raise InvalidExperiment("controller", f"cannot read {path}: {why}") from None
        if self.controller_sha256 not in (None, digest):
            raise InvalidExperiment(
                "controller",
                f"the weights of {self.controller!r} now have sha256 {digest}, the experiment"
                f" was made with {self.controller_sha256}",
            )
        return replace(self, controller_sha256=digest)

    @property
    def harm(self) -> Harm:
        """(crush force or its range, yield force) of every task (``sim.sweep.random_task``)."""
        crush = self.crush_force_n
        if crush is not None and crush[0] == crush[1]:
            return crush[0], self.yield_force_n
        return crush, self.yield_force_n
