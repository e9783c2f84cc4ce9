"""vfdrake: virtual fixtures with manual and autonomous error compensation, on Drake.

The reference implementation of the control scheme of Castillo-Cruces & Wahrburg,
"Virtual fixtures with autonomous error compensation for human-robot cooperative tasks"
(Robotica, 2009), as Drake systems.

Conventions (see README): spatial vectors in Drake order, rotational first (twist
``[w; v]``, wrench ``[tau; f]``); frames in monogram notation (W world = robot base,
E flange, S sensor, C tool centre point, T target, H hand); SI units everywhere.

Public names are imported lazily, so that ``import vfdrake`` (and the ``vfdrake``
command's ``--help``) does not pay for importing pydrake until a name is used.
"""

from vfdrake._lazy import lazy_exports

__version__ = "0.1.0"

# public name -> module that defines it
_EXPORTS = {
    "VirtualFixture": "vfdrake.core.fixtures",
    "projection_matrices": "vfdrake.core.fixtures",
    "pose_error": "vfdrake.core.fixtures",
    "deviation_error": "vfdrake.core.fixtures",
    "AdmittanceParams": "vfdrake.config",
    "DifferentialIKParams": "vfdrake.config",
    "SafetyParams": "vfdrake.config",
    "PlaneWall": "vfdrake.config",
    "BoxWall": "vfdrake.config",
    "ControllerFault": "vfdrake.core.safety",
    "SafetyGovernor": "vfdrake.core.safety",
    "CompensationMode": "vfdrake.core.admittance",
    "AddCooperativeController": "vfdrake.systems.controller.cooperative_controller",
    "AddPA10": "vfdrake.robots.pa10",
    "PA10Model": "vfdrake.robots.pa10",
    "MakePA10Plant": "vfdrake.robots.pa10",
    "PAPER_X_WT": "vfdrake.robots.pa10",
    "SolveStartConfiguration": "vfdrake.robots.pa10",
    "MakePA10Station": "vfdrake.sim.station",
    "simulate": "vfdrake.experiments.runner",
    "TrialResult": "vfdrake.experiments.runner",
    "ReproductionFailed": "vfdrake.experiments.runner",
    "SweepConfig": "vfdrake.experiments.sweep",
    "load_sweep": "vfdrake.experiments.sweep",
    "run_sweep": "vfdrake.experiments.sweep",
    "PA10Station": "vfdrake.sim.station",
    "Scenario": "vfdrake.sim.scenario",
    "LoadScenario": "vfdrake.sim.scenario",
    "ParseScenario": "vfdrake.sim.scenario",
    "FTSensorParams": "vfdrake.robots.mini45",
    "FTPreprocessorParams": "vfdrake.systems.sensing.ft_preprocessing",
    "ToolParams": "vfdrake.robots.tool_identification",
    "identify_tool": "vfdrake.robots.tool_identification",
    "VisualizationParams": "vfdrake.visualization.scene",
    "AddRunVisualization": "vfdrake.visualization.scene",
    "AddStationVisualization": "vfdrake.visualization.scene",
    "export_replay": "vfdrake.visualization.scene",
    "run_live": "vfdrake.visualization.scene",
}

__all__ = sorted(_EXPORTS)


__getattr__, __dir__ = lazy_exports('vfdrake', _EXPORTS)
