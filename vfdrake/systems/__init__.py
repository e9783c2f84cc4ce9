"""vfdrake's LeafSystems, one per module.

Each system documents its ports (size, frame, units) in its class docstring.
Names are imported lazily (see ``vfdrake/__init__.py``).
"""

from vfdrake._lazy import lazy_exports

# public name -> module that defines it
_EXPORTS = {
    "JointVelocityServo": "vfdrake.systems.servo",
    "JointVelocityServoParams": "vfdrake.systems.servo",
    "VFProjector": "vfdrake.systems.vf_projector",
    "ManualCompensator": "vfdrake.systems.manual_compensator",
    "AutonomousCompensator": "vfdrake.systems.autonomous_compensator",
    "HybridCompensator": "vfdrake.systems.hybrid_compensator",
    "DifferentialIK": "vfdrake.systems.diff_ik",
    "TcpPose": "vfdrake.systems.tcp_pose",
    "FTSensor": "vfdrake.systems.ft_sensor",
    "FTPreprocessor": "vfdrake.systems.ft_preprocessing",
    "SimulatedSurgeon": "vfdrake.systems.surgeon",
    "TargetSource": "vfdrake.systems.targets",
    "FixtureVisualizer": "vfdrake.systems.fixture_visualizer",
}

__all__ = sorted(_EXPORTS)


__getattr__, __dir__ = lazy_exports('vfdrake.systems', _EXPORTS)
