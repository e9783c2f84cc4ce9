"""Every config of vfdrake: dataclasses with ``Args:`` docstrings, loadable from YAML, checked by
one walk (``validate(obj, path)``, see ``vfdrake.config.checked``).

- ``controller``: AdmittanceParams, DifferentialIKParams, SafetyParams, PlaneWall, BoxWall.
- ``sensing``: FTSensorParams (the mini45), FTPreprocessorParams, ToolParams.
- ``observer``: ExternalWrenchObserverParams (the wrench from joint torques).
- ``robot``: RobotParams, a scenario's arm (imports pydrake for its poses; not re-exported).
- ``drivers``: JointVelocityServoParams.
- ``faults``: SensorFaultParams (a scheduled sensor fault, for rehearsing one).
- ``model_error``: KinematicModelErrorParams (the controller's model of the arm against the
  simulated one).
- ``netft``: NetFTParams (the ATI Net F/T receiver: address, calibration, health),
  RdtFaultParams (a fault the simulated Net F/T injects).
- ``sim``: HandParams, MotionParams, FixtureParams (a scenario's actors).
- ``visualization``: VisualizationParams.
- ``timing``: CONTROLLER_PERIOD and SERVO_PERIOD, the paper's two clocks.
- ``limits``: the bounds several configs share (an hour, 10 m, a 32-bit seed); every numeric
  field is a finite number in the range its ``Args:`` docstring states.
- ``loading``: configs from YAML files, every key checked (imports pydrake; not re-exported).
- ``transform``: the check of a pose (Drake's ``schema.Transform``; imports pydrake).
"""

from vfdrake.config.checked import Checked, validate, validated
from vfdrake.config.controller import (
    MANUAL_COUPLINGS,
    AdmittanceParams,
    BoxWall,
    DifferentialIKParams,
    PlaneWall,
    SafetyParams,
)
from vfdrake.config.drivers import JointVelocityServoParams
from vfdrake.config.faults import SensorFaultParams
from vfdrake.config.model_error import KinematicModelErrorParams
from vfdrake.config.netft import NetFTParams, RdtFaultParams
from vfdrake.config.observer import ExternalWrenchObserverParams
from vfdrake.config.sensing import FTPreprocessorParams, FTSensorParams, ToolParams
from vfdrake.config.sim import MOTION_KINDS, FixtureParams, HandParams, MotionParams
from vfdrake.config.timing import CONTROLLER_PERIOD, SERVO_PERIOD
from vfdrake.config.visualization import VisualizationParams

__all__ = [
    "CONTROLLER_PERIOD",
    "MANUAL_COUPLINGS",
    "MOTION_KINDS",
    "SERVO_PERIOD",
    "AdmittanceParams",
    "BoxWall",
    "Checked",
    "DifferentialIKParams",
    "ExternalWrenchObserverParams",
    "FTPreprocessorParams",
    "FTSensorParams",
    "FixtureParams",
    "HandParams",
    "JointVelocityServoParams",
    "KinematicModelErrorParams",
    "MotionParams",
    "NetFTParams",
    "PlaneWall",
    "RdtFaultParams",
    "SafetyParams",
    "SensorFaultParams",
    "ToolParams",
    "VisualizationParams",
    "validate",
    "validated",
]
