"""vfdrake: virtual fixtures with manual and autonomous error compensation, on Drake.

The reference implementation of the control scheme of Castillo-Cruces & Wahrburg,
"Virtual fixtures with autonomous error compensation for human-robot cooperative tasks"
(Robotica, 2009), as Drake systems.

Conventions (docs/guides/conventions.md): spatial vectors in Drake order, rotational first (twist
``[w; v]``, wrench ``[tau; f]``); frames in monogram notation (W world = robot base,
E flange, S sensor, C tool centre point, T target, H hand); SI units everywhere.

Public names are imported lazily, so that ``import vfdrake`` (and the ``vfdrake``
command's ``--help``) does not pay for importing pydrake until a name is used.
"""

from vfdrake._lazy import lazy_exports

__version__ = "0.1.0"

# public name -> module that defines it
_EXPORTS = {
    # core: pure maths
    "VirtualFixture": "vfdrake.core.fixtures",
    "projection_matrices": "vfdrake.core.fixtures",
    "pose_error": "vfdrake.core.fixtures",
    "deviation_error": "vfdrake.core.fixtures",
    "ControllerFault": "vfdrake.core.safety",
    "SafetyGovernor": "vfdrake.core.safety",
    "CompensationMode": "vfdrake.core.admittance",
    "AdmittanceLaw": "vfdrake.core.admittance",
    "CompensationLaw": "vfdrake.core.compensation_law",
    "WrenchStatus": "vfdrake.core.status",
    # config
    "AdmittanceParams": "vfdrake.config",
    "DifferentialIKParams": "vfdrake.config",
    "SafetyParams": "vfdrake.config",
    "PlaneWall": "vfdrake.config",
    "BoxWall": "vfdrake.config",
    "FTSensorParams": "vfdrake.config",
    "FTPreprocessorParams": "vfdrake.config",
    "SensorFaultParams": "vfdrake.config",
    "ExternalWrenchObserverParams": "vfdrake.config",
    "RobotParams": "vfdrake.config.robot",
    "ToolParams": "vfdrake.config",
    "JointVelocityServoParams": "vfdrake.config",
    "HandParams": "vfdrake.config",
    "MotionParams": "vfdrake.config",
    "FixtureParams": "vfdrake.config",
    "PathParams": "vfdrake.config.guidance",
    "RegionParams": "vfdrake.config.guidance",
    "VisualizationParams": "vfdrake.config",
    "validate": "vfdrake.config",
    # robots
    "AddPA10": "vfdrake.robots.pa10",
    "PA10Model": "vfdrake.robots.pa10",
    "MakePA10Plant": "vfdrake.robots.pa10",
    "MakePA10PlantConfig": "vfdrake.robots.pa10",
    "PAPER_X_WT": "vfdrake.robots.pa10",
    "SolveStartConfiguration": "vfdrake.robots.pa10",
    "identify_tool": "vfdrake.robots.tool_identification",
    "AddRobot": "vfdrake.robots.arm",
    "RobotModel": "vfdrake.robots.arm",
    # systems
    "AddCooperativeController": "vfdrake.systems.controller.cooperative_controller",
    "register_compensation": "vfdrake.systems.controller.compensations",
    "compensation_names": "vfdrake.systems.controller.compensations",
    "compensations": "vfdrake.systems.controller.compensations",
    "CompensationRegistry": "vfdrake.systems.controller.compensations",
    "LawCompensator": "vfdrake.systems.controller.law_compensator",
    "CompensatorBase": "vfdrake.systems.controller.compensator_base",
    # sim
    "Scenario": "vfdrake.sim.scenario",
    "LoadScenario": "vfdrake.sim.scenario",
    "ParseScenario": "vfdrake.sim.scenario",
    "MakePA10Station": "vfdrake.sim.station",
    "PA10Station": "vfdrake.sim.station",
    "MakeStation": "vfdrake.sim.station",
    "Station": "vfdrake.sim.station",
    "MakeSimulationStation": "vfdrake.sim.station",
    "SimulationStation": "vfdrake.sim.station",
    # hardware
    "MakeHardwareStation": "vfdrake.hardware.station",
    "HardwareStation": "vfdrake.hardware.station",
    # visualization
    "AddRunVisualization": "vfdrake.visualization.diagrams",
    "AddStationVisualization": "vfdrake.visualization.diagrams",
    "export_replay": "vfdrake.visualization.replay",
    # experiments
    "simulate": "vfdrake.experiments.runner",
    "TrialResult": "vfdrake.experiments.runner",
    "run_live": "vfdrake.experiments.runner",
    "ReproductionFailed": "vfdrake.experiments.reproduce",
    "SweepConfig": "vfdrake.experiments.sweep",
    "load_sweep": "vfdrake.experiments.sweep",
    "run_sweep": "vfdrake.experiments.sweep",
}

__all__ = sorted(_EXPORTS)


__getattr__, __dir__ = lazy_exports("vfdrake", _EXPORTS)
