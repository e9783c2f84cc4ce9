"""vfdrake's LeafSystems, one per module.

Each system documents its ports (size, frame, units) in its class docstring.
Names are imported lazily (see ``vfdrake/__init__.py``).
"""

from vfdrake._lazy import lazy_exports

# public name -> module that defines it
_EXPORTS = {
    # controller/: the cooperative controller's blocks
    "VFProjector": "vfdrake.systems.controller.vf_projector",
    "CompensatorBase": "vfdrake.systems.controller.compensator_base",
    "ManualCompensator": "vfdrake.systems.controller.manual_compensator",
    "AutonomousCompensator": "vfdrake.systems.controller.autonomous_compensator",
    "HybridCompensator": "vfdrake.systems.controller.hybrid_compensator",
    "LawCompensator": "vfdrake.systems.controller.law_compensator",
    "DifferentialIK": "vfdrake.systems.controller.diff_ik",
    "TcpPose": "vfdrake.systems.controller.tcp_pose",
    "PathFixture": "vfdrake.systems.controller.path_fixture",
    "RegionFixture": "vfdrake.systems.controller.region_fixture",
    # sensing/: the F/T chain
    "FTSensor": "vfdrake.systems.sensing.ft_sensor",
    "FTPreprocessor": "vfdrake.systems.sensing.ft_preprocessing",
    "ExternalWrenchObserver": "vfdrake.systems.sensing.external_wrench_observer",
    # drivers/: joint velocity control
    "JointVelocityServo": "vfdrake.systems.drivers.joint_velocity_servo",
    "InverseDynamicsDriver": "vfdrake.systems.drivers.inverse_dynamics_driver",
    # the seeded blocks' seed, as Context state (SetRandomContext draws it)
    "MakeSeedSource": "vfdrake.systems.seed_source",
    "seed_of": "vfdrake.systems.seed_source",
    # the trial's actors and drawing, kept here for code written against the flat layout
    "SimulatedSurgeon": "vfdrake.sim.surgeon",
    "TargetSource": "vfdrake.sim.targets",
    "FixtureVisualizer": "vfdrake.visualization.fixture_visualizer",
}

__all__ = sorted(_EXPORTS)


__getattr__, __dir__ = lazy_exports("vfdrake.systems", _EXPORTS)
