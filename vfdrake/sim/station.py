"""MakePA10Station(scenario): the simulated hands-on PA10 as one Diagram.

Plant (discrete, 1538 Hz) + JointVelocityServo (1538 Hz) + FTSensor (mini45, 1538 Hz) +
FTPreprocessor (200 Hz) + TargetSource + SimulatedSurgeon (hand, 250 Hz) + the cooperative
controller (200 Hz), wired as DESIGN's data flow. The hand's wrench acts on the tool handle
through the plant's ``applied_spatial_force`` input, so the sensor measures it through the
weld's reaction force and the servo feels it, as on the real robot.
"""

import dataclasses

import numpy as np
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlant
from pydrake.systems.framework import Diagram, DiagramBuilder

from vfdrake.config import CONTROLLER_PERIOD, ToolParams, validate, validated
from vfdrake.config.visualization import CAMERA_OFFSET, VisualizationParams
from vfdrake.robots.pa10 import (
    TOOL_TIP_X_EC,
    AddPA10,
    MakePA10PlantConfig,
    SolveStartConfiguration,
)
from vfdrake.sim.hand_motion import VoluntaryMotion
from vfdrake.sim.scenario import Scenario
from vfdrake.sim.surgeon import SimulatedSurgeon
from vfdrake.sim.targets import TargetSource
from vfdrake.systems.controller.cooperative_controller import AddCooperativeController
from vfdrake.systems.drivers.joint_velocity_servo import JointVelocityServo
from vfdrake.systems.sensing.ft_preprocessing import FTPreprocessor
from vfdrake.systems.sensing.ft_sensor import FTSensor

STATION_OUTPUTS = ("robot_state", "e", "e_V", "V_WC_command", "V_WC_limited", "v_command",
                   "wrench", "status", "fault", "F_H_W")
"""The station's vector output ports, all worth logging (see PA10Station)."""



class PA10Station(Diagram):
    """The simulated modiCAS station of a Scenario.

    Output ports (vectors; Drake order, SI units, in W):
        robot_state (12): the plant's [q (rad); v (rad/s)]; X_WC follows with ``X_WC(q)``.
        e (6), e_V (6): the controller's pose and deviation errors [rad; m].
        V_WC_command (6): the compensator's twist of C [rad/s; m/s].
        v_command (6): the controller's joint velocity command, rad/s.
        wrench (6): the F/T chain's [tau; f] of the hand at C, N*m and N.
        status (1): the F/T chain's WrenchStatus code; fault (1): the controller's latch.
        V_WC_limited (6): the twist of C the joint command makes, after every limit.
        F_H_W (6): the true hand wrench [tau; f] at the grasp point, N*m and N.
    Abstract outputs: ``X_WT`` (RigidTransform), the target; ``X_WC`` (RigidTransform),
    the controller's TCP pose; the plant's ``body_poses``; ``query_object``, the
    SceneGraph's, for drawing the real scene (``MeshcatVisualizer.AddToBuilder(builder,
    station.GetOutputPort("query_object"), meshcat)``) or geometry queries.

    Input ports (all optional; a batch run leaves them unconnected):
        X_WH (abstract RigidTransform), V_WH (6): a live hand target and its twist
            [rad/s; m/s] in W, replacing the scenario's motion (SimulatedSurgeon's inputs).
        rearm (1): the controller's: a rising edge above 0.5 re-arms a latched fault (see
            AddCooperativeController); unconnected, nothing is re-armed.

    Attributes:
        scenario: the Scenario it was built from.
        plant, scene_graph: the simulated MultibodyPlant and its SceneGraph.
        model: vfdrake.robots.pa10.PA10Model (frames E, S, C, the sensor weld).
        servo: the JointVelocityServo.
        q0: the start configuration (rad), the plant's default positions.
        X_WC0: the TCP's start pose.
        X_WH0: the hand target's start pose (the grasp frame's pose at q0).
        meshcat: the Meshcat the station draws its scene in, or None.

    Args:
        scenario: the Scenario.
        meshcat: a pydrake Meshcat to draw the scene graph in (the real one: any robot);
            None draws nothing. The camera is set to frame the tool (``SetDefaultCamera``).
        visualization: VisualizationParams (its ``publish_period``, 30 Hz by default).
        compensation: None (the scenario's), or a compensation for AddCooperativeController
            in its place: a registered name or a CompensatorBase instance.
    """

    def __init__(self, scenario: Scenario, meshcat: Meshcat | None = None,
                 visualization: VisualizationParams | None = None, compensation=None):
        super().__init__()
        if not isinstance(scenario, Scenario):
            raise TypeError(
                f"scenario: expected a vfdrake.Scenario, got {type(scenario).__name__}")
        validate(scenario, "")
        if meshcat is not None and not isinstance(meshcat, Meshcat):
            raise TypeError(f"meshcat: expected a pydrake.geometry.Meshcat or None, "
                            f"got {type(meshcat).__name__}")
        visualization = validated(VisualizationParams() if visualization is None
                                  else visualization, VisualizationParams, "visualization")
        self.scenario = scenario
        self.meshcat = meshcat
        builder = DiagramBuilder()
        plant, scene_graph = AddMultibodyPlant(MakePA10PlantConfig(), builder)
        model = AddPA10(plant, TOOL_TIP_X_EC if scenario.tcp == "tool_tip" else None)
        plant.Finalize()
        X_WT = scenario.X_WT.GetDeterministicValue()
        self.X_WC0 = RigidTransform(X_WT.rotation(),
                                    X_WT.translation() + np.asarray(scenario.start_offset))
        self.q0 = SolveStartConfiguration(plant, model.C, self.X_WC0)
        plant.SetDefaultPositions(self.q0)
        self.plant, self.scene_graph, self.model = plant, scene_graph, model
        self._kinematics_context = plant.CreateDefaultContext()

        self.servo = builder.AddNamedSystem("servo", JointVelocityServo(plant, scenario.servo))
        builder.Connect(plant.get_state_output_port(), self.servo.GetInputPort("robot_state"))
        builder.Connect(self.servo.GetOutputPort("torque"), plant.get_actuation_input_port())

        sensor = builder.AddNamedSystem("ft_sensor", FTSensor(
            model.sensor_weld, dataclasses.replace(scenario.sensor, seed=scenario.seed),
            faults=scenario.faults))
        builder.Connect(plant.get_reaction_forces_output_port(),
                        sensor.GetInputPort("reaction_forces"))
        preprocessor = builder.AddNamedSystem("ft_preprocessor", FTPreprocessor(
            plant, model.S, model.C, scenario.preprocessing, tool=_tool_params(plant, model)))
        builder.Connect(sensor.GetOutputPort("ft_samples"), preprocessor.GetInputPort("ft_samples"))
        builder.Connect(plant.get_state_output_port(), preprocessor.GetInputPort("robot_state"))

        target = builder.AddNamedSystem("target", TargetSource(X_WT))
        surgeon = builder.AddNamedSystem("surgeon", self._make_surgeon())
        builder.Connect(plant.get_body_poses_output_port(), surgeon.GetInputPort("body_poses"))
        builder.Connect(plant.get_body_spatial_velocities_output_port(),
                        surgeon.GetInputPort("body_spatial_velocities"))
        builder.Connect(surgeon.GetOutputPort("applied_spatial_force"),
                        plant.get_applied_spatial_force_input_port())

        controller = AddCooperativeController(
            builder, plant, model.C, scenario.fixture.to_fixture(),
            scenario.compensation if compensation is None else compensation,
            scenario.controller, period=CONTROLLER_PERIOD)
        builder.Connect(preprocessor.GetOutputPort("wrench"), controller.GetInputPort("wrench"))
        builder.Connect(preprocessor.GetOutputPort("status"), controller.GetInputPort("status"))
        builder.Connect(target.GetOutputPort("X_WT"), controller.GetInputPort("X_WT"))
        builder.Connect(plant.get_state_output_port(), controller.GetInputPort("robot_state"))
        builder.Connect(controller.GetOutputPort("v_command"), self.servo.GetInputPort("v_command"))

        builder.ExportOutput(plant.get_state_output_port(), "robot_state")
        for name in ("e", "e_V", "V_WC_command", "v_command", "fault"):
            builder.ExportOutput(controller.GetOutputPort(name), name)
        for name in ("wrench", "status"):
            builder.ExportOutput(preprocessor.GetOutputPort(name), name)
        builder.ExportOutput(surgeon.GetOutputPort("F_H_W"), "F_H_W")
        builder.ExportOutput(target.GetOutputPort("X_WT"), "X_WT")
        builder.ExportOutput(plant.get_body_poses_output_port(), "body_poses")
        for name in ("X_WC", "V_WC_limited"):
            builder.ExportOutput(controller.GetOutputPort(name), name)
        builder.ExportOutput(scene_graph.get_query_output_port(), "query_object")
        for name in ("X_WH", "V_WH"):
            builder.ExportInput(surgeon.GetInputPort(name), name)
        builder.ExportInput(controller.GetInputPort("rearm"), "rearm")
        if meshcat is not None:
            MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, MeshcatVisualizerParams(
                publish_period=visualization.publish_period))
            self.SetDefaultCamera(meshcat)
        builder.BuildInto(self)

    def SetDefaultCamera(self, meshcat: Meshcat) -> None:
        """Points ``meshcat``'s camera at the TCP's start position from ``CAMERA_OFFSET``."""
        p_WC0 = self.X_WC0.translation()
        meshcat.SetCameraPose(p_WC0 + np.asarray(CAMERA_OFFSET), p_WC0)

    def _make_surgeon(self):
        """The hand, grasping the tool handle ``grasp_offset`` beyond S, its target moving
        from the grasp pose at q0 with the scenario's motion."""
        scenario, plant, model = self.scenario, self.plant, self.model
        handle = model.S.body()
        p_BG = model.S.GetFixedPoseInBodyFrame() @ np.array([0.0, 0.0, scenario.hand.grasp_offset])
        context = plant.CreateDefaultContext()
        X_WB = handle.EvalPoseInWorld(context)
        X_WG0 = RigidTransform(X_WB.rotation(), X_WB @ p_BG)
        self.X_WH0 = X_WG0
        voluntary = VoluntaryMotion(scenario.motion, X_WG0, point_W=self.X_WC0.translation())
        return SimulatedSurgeon(handle.index(), p_BG, voluntary, scenario.hand, seed=scenario.seed)

    def X_WC(self, q):
        """The TCP pose in W at joint positions q (forward kinematics of the plant)."""
        self.plant.SetPositions(self._kinematics_context, q)
        return self.model.C.CalcPoseInWorld(self._kinematics_context)

    def InitializeContext(self, root_context):
        """Starts the servo holding the arm's weight at q0 (so the arm does not sag at the
        start), in ``root_context``: the root context of this station or of a Diagram that
        contains it, at its default state."""
        plant_context = self.plant.GetMyContextFromRoot(root_context)
        self.servo.SetInitialTorque(root_context,
                                    -self.plant.CalcGravityGeneralizedForces(plant_context))


def _tool_params(plant, model):
    """The tool's mass and COM in S, from the plant's tool_handle body (what a perfect tool
    identification would give)."""
    handle = model.S.body()
    context = plant.CreateDefaultContext()
    X_BS = model.S.GetFixedPoseInBodyFrame()
    p_BScm = handle.CalcCenterOfMassInBodyFrame(context)
    return ToolParams(mass=handle.get_mass(context),
                      p_SScm=list(X_BS.inverse() @ p_BScm))


def MakePA10Station(scenario: Scenario, meshcat: Meshcat | None = None,
                    visualization: VisualizationParams | None = None,
                    compensation=None) -> PA10Station:
    """Returns the PA10Station Diagram of ``scenario`` (a vfdrake.sim.scenario.Scenario),
    drawing its scene graph in ``meshcat`` if given; ``compensation``, if given, replaces the
    scenario's (see PA10Station)."""
    return PA10Station(scenario, meshcat, visualization, compensation)
