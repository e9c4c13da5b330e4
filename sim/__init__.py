"""The PyBullet simulation of the gantry and soft grasper, and the closed-loop episode runner.

Public API (see docs/simulation.md):

- ``TaskSpec``, ``ObjectSpec``, ``PRESETS`` / ``preset``: tasks and the object library,
  validated by ``TaskSpec.validate()`` (errors in ``sim.errors``);
- ``SimRig``: the simulated ``devices.rig.Rig``;
- ``SimWorld``: the ``devices.world.VirtualWorld`` behind the virtual firmwares;
- ``run_episode`` -> ``EpisodeResult`` (with ``StepRecord``s, ``PhaseSpan``s): the
  closed-loop runner for any rig.
"""

from sim.episode import EpisodeResult, PhaseSpan, StepRecord, run_episode
from sim.errors import (
    InvalidObject,
    InvalidPosition,
    ObjectDoesNotFit,
    SimulationDiverged,
    TaskError,
    UnknownPreset,
)
from sim.objects import PRESETS, ObjectSpec, preset
from sim.rig import SimRig
from sim.task import TaskSpec
from sim.virtual_world import SimWorld

__all__ = [
    "PRESETS",
    "EpisodeResult",
    "InvalidObject",
    "InvalidPosition",
    "ObjectDoesNotFit",
    "ObjectSpec",
    "PhaseSpan",
    "SimRig",
    "SimWorld",
    "SimulationDiverged",
    "StepRecord",
    "TaskError",
    "TaskSpec",
    "UnknownPreset",
    "preset",
    "run_episode",
]
