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
    "VirtualFixture": "vfdrake.fixtures",
    "projection_matrices": "vfdrake.fixtures",
    "pose_error": "vfdrake.fixtures",
    "deviation_error": "vfdrake.fixtures",
    "AdmittanceParams": "vfdrake.params",
    "DifferentialIKParams": "vfdrake.params",
    "SafetyParams": "vfdrake.params",
    "PlaneWall": "vfdrake.params",
    "BoxWall": "vfdrake.params",
    "ControllerFault": "vfdrake.safety",
    "SafetyGovernor": "vfdrake.safety",
    "CompensationMode": "vfdrake.admittance",
    "AddCooperativeController": "vfdrake.controller",
    "AddPA10": "vfdrake.pa10",
    "PA10Model": "vfdrake.pa10",
    "MakePA10Plant": "vfdrake.pa10",
    "PAPER_X_WT": "vfdrake.pa10",
    "SolveStartConfiguration": "vfdrake.pa10",
    "MakePA10Station": "vfdrake.station",
    "simulate": "vfdrake.experiments",
    "TrialResult": "vfdrake.experiments",
    "ReproductionFailed": "vfdrake.experiments",
    "SweepConfig": "vfdrake.sweep",
    "load_sweep": "vfdrake.sweep",
    "run_sweep": "vfdrake.sweep",
    "PA10Station": "vfdrake.station",
    "Scenario": "vfdrake.scenario",
    "LoadScenario": "vfdrake.scenario",
    "ParseScenario": "vfdrake.scenario",
    "FTSensorParams": "vfdrake.mini45",
    "FTPreprocessorParams": "vfdrake.systems.ft_preprocessing",
    "ToolParams": "vfdrake.tool_identification",
    "identify_tool": "vfdrake.tool_identification",
    "VisualizationParams": "vfdrake.visualization",
    "AddRunVisualization": "vfdrake.visualization",
    "AddStationVisualization": "vfdrake.visualization",
    "export_replay": "vfdrake.visualization",
    "run_live": "vfdrake.visualization",
}

__all__ = sorted(_EXPORTS)


__getattr__, __dir__ = lazy_exports('vfdrake', _EXPORTS)
