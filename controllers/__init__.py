"""SNS controllers: non-spiking neurons (Eqs. 1, 3-6) and the trained grasper network.

This package imports nothing of the project. Its public API:

- ``controllers.sns.SNSNetwork``: a generic SNS from conductances (numpy);
  ``controllers.sns_torch.SNSLayer.from_network`` makes it trainable
- ``GrasperController`` / ``BatchedGrasperController``: the grasper controller of
  docs/controller.md, loaded by controller version (``controllers.versions``)
- ``GraspMode`` (``controllers.grasp_modes``): the grasp mode whose circuit a controller
  adds (``GrasperController.load(grasp_mode=GraspMode("force-inhibit"))``)
- ``controllers.scripted``: a kinematic stand-in rig that runs a pick-and-place open loop
- ``controllers.errors``: the package's exception tree
"""

from controllers.batched import BatchedGrasperController
from controllers.errors import ControllerError, ObservationError, ParameterError, WeightsError
from controllers.grasp_modes import GRASP_MODES, GraspMode
from controllers.grasper import PHASE_NAMES, ControllerInput, GrasperController, MotorCommand

__all__ = [
    "GRASP_MODES",
    "PHASE_NAMES",
    "BatchedGrasperController",
    "ControllerError",
    "ControllerInput",
    "GraspMode",
    "GrasperController",
    "MotorCommand",
    "ObservationError",
    "ParameterError",
    "WeightsError",
]
