"""MakeSimulationStation(scenario) (first named MakePA10Station): the simulated hands-on robot
of a scenario as one Diagram; its hardware twin is ``vfdrake.hardware.station``.

Plant (discrete, 1538 Hz) + the joint velocity driver (1538 Hz) + the wrench source + the
fixed target X_WT + SimulatedSurgeon (hand, 200 Hz) + the cooperative controller (200 Hz),
wired as DESIGN's data flow, for the scenario's ``robot:`` (the paper's PA10 by default, or any arm,
``vfdrake.robots.arm.AddRobot``). The driver is the scenario's ``robot.driver``
(JointVelocityServo or InverseDynamicsDriver); the wrench source its ``robot.wrench_source``:
FTSensor (mini45, 1538 Hz) + FTPreprocessor (200 Hz) on the tool handle, or
ExternalWrenchObserver on the joint torques. The hand's wrench acts on the handle through the
plant's ``applied_spatial_force`` input, so the sensor measures it through the weld's
reaction force (or the observer through the joint torques) and the driver feels it, as on the
real robot. ``MakeStation`` and ``Station`` are the same as ``MakePA10Station`` and
``PA10Station`` (DESIGN's names, from the paper's robot).
"""

import dataclasses
import warnings

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Adder, ConstantValueSource, ConstantVectorSource

from vfdrake.config import CONTROLLER_PERIOD, validate, validated
from vfdrake.config.visualization import CAMERA_OFFSET, VisualizationParams
from vfdrake.core.fixtures import VirtualFixture
from vfdrake.robots.arm import AddRobot, SolveRobotStart
from vfdrake.robots.pa10 import MakePA10PlantConfig
from vfdrake.sim.clocks import check_clocks
from vfdrake.sim.hand_motion import PathMotion, VoluntaryMotion
from vfdrake.sim.scenario import Scenario
from vfdrake.sim.surgeon import SimulatedSurgeon
from vfdrake.systems.controller.cooperative_controller import AddCooperativeController
from vfdrake.systems.controller.path_fixture import PathFixture
from vfdrake.systems.controller.region_fixture import RegionFixture
from vfdrake.systems.drivers.inverse_dynamics_driver import InverseDynamicsDriver
from vfdrake.systems.drivers.joint_velocity_servo import JointVelocityServo
from vfdrake.systems.seed_source import MakeSeedSource
from vfdrake.systems.sensing.external_wrench_observer import ExternalWrenchObserver
from vfdrake.systems.sensing.ft_preprocessing import FTPreprocessor
from vfdrake.systems.sensing.ft_sensor import FTSensor

STATION_OUTPUTS = ("robot_state", "e", "e_V", "V_WC_command", "V_WC_limited", "v_command",
                   "wrench", "status", "fault", "F_H_W")
"""The station's vector output ports, all worth logging (see PA10Station)."""

DRIVERS = {"joint_velocity_servo": JointVelocityServo, "inverse_dynamics": InverseDynamicsDriver}
"""RobotParams.driver -> the driver class (both take plant, JointVelocityServoParams, joints)."""


class SimulationStation(Diagram):
    """The simulated hands-on station of a Scenario: the paper's modiCAS PA10, or the arm of
    its ``robot:`` field.

    The vector outputs are in Drake order, SI units, in W.

    Output ports:
        robot_state (nq + nv; 12 for the PA10): the plant's [q (rad); v (rad/s)], every
            joint (a gripper's too); X_WC follows with ``X_WC(q)``.
        e (6), e_V (6): the controller's pose and deviation errors [rad; m].
        V_WC_command (6): the compensator's twist of C [rad/s; m/s].
        v_command (m): the controller's joint velocity command, rad/s, for the m controlled
            joints (``model.joints``, the robot's ``joints``; 6 for the PA10).
        wrench (6): the wrench source's [tau; f] of the hand at C, N*m and N: the F/T
            chain's (``wrench_source: ft_sensor``) or the ExternalWrenchObserver's.
        status (1): the wrench source's WrenchStatus code; fault (1): the controller's latch.
        V_WC_limited (6): the twist of C the joint command makes, after every limit.
        F_H_W (6): the true hand wrench [tau; f] at the grasp point, N*m and N.
        seed (1): the trial's seed (``vfdrake.systems.seed_source.seed_of`` of it), which
            seeds the hand's tremor and imprecision and the sensor's noise.
    With a scenario ``path``: ``progress`` (2), the PathFixture's [arc length (m);
    fraction]; with a ``region``: ``signed_distance`` (1), m, the TCP's (< 0 inside).
    Attribute ``guided_fixture``: that PathFixture or RegionFixture, or None.
    Abstract outputs: ``X_WT`` (RigidTransform), the target (a guided fixture's moves);
    ``X_WC`` (RigidTransform), the controller's TCP pose; the plant's ``body_poses``;
    ``query_object``, the SceneGraph's, for drawing the real scene
    (``MeshcatVisualizer.AddToBuilder(builder, station.GetOutputPort("query_object"),
    meshcat)``) or geometry queries.

    Input ports (all optional; a batch run leaves them unconnected):
        X_WH (abstract RigidTransform), V_WH (6): a live hand target and its twist
            [rad/s; m/s] in W, replacing the scenario's motion (SimulatedSurgeon's inputs).
        rearm (1): the controller's: a rising edge above 0.5 re-arms a latched fault (see
            AddCooperativeController); unconnected, nothing is re-armed.

    The Context is the trial: a default Context (``CreateDefaultContext``,
    ``SetDefaultContext``, a plain ``Simulator(station)``) starts at q0 with the driver
    holding the arm's weight (``SetDefaultHold`` at build time) and the scenario's ``seed``,
    reproducing ``vfdrake run``'s numbers; ``SetRandomContext(context, generator)`` (e.g.
    MonteCarloSimulation) draws a new seed into the ``seed`` source's state (the plant's
    start stays q0); a Context may start at any time t0 (the sensor and the hand count from
    the Simulator's initialization). The plant's parameters are read from the Context; the
    controller's and the F/T chain's model and the start hold from the plants' defaults at
    build time.

    Attributes:
        scenario: the Scenario it was built from.
        plant, scene_graph: the simulated MultibodyPlant and its SceneGraph.
        model: vfdrake.robots.arm.RobotModel (frames E, C, and S with the sensor weld when
            the F/T tool is mounted; the controlled joints).
        servo: the joint velocity driver, a JointVelocityServo or an InverseDynamicsDriver
            (``robot.driver``), on the controlled joints; it holds every other actuated
            joint (a gripper's fingers) where it starts.
        q0: the start configuration (rad), the plant's default positions.
        X_WC0: the TCP's start pose (the target plus ``start_offset``, or where
            ``robot.start_positions`` put it).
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
        # one clock each (vfdrake.sim.clocks): the plant steps at the servo's period
        plant, scene_graph = AddMultibodyPlant(MakePA10PlantConfig(scenario.servo.period),
                                               builder)
        check_clocks(scenario, plant.time_step(), CONTROLLER_PERIOD)
        model = AddRobot(plant, scenario.robot, self.scenario.X_EC())
        plant.Finalize()
        self.plant, self.scene_graph, self.model = plant, scene_graph, model
        self._kinematics_context = plant.CreateDefaultContext()
        # The driver's gains and the start IK's guess are the home pose (the plant's default
        # positions until q0 replaces them; the PA10's PA10_NOMINAL_Q).
        driver = DRIVERS[scenario.robot.driver](plant, scenario.servo, joints=model.joints)
        X_WT = scenario.X_WT.GetDeterministicValue()
        self.q0, self.X_WC0 = self._solve_start(X_WT)
        plant.SetDefaultPositions(self.q0)
        driver.SetDefaultHold(plant.CreateDefaultContext())

        self.servo = builder.AddNamedSystem("servo", driver)
        builder.Connect(plant.get_state_output_port(), self.servo.GetInputPort("estimated_state"))
        builder.Connect(self.servo.GetOutputPort("actuation"), plant.get_actuation_input_port())
        self.controller_plant, self.controller_model = self._controller_model()
        measured_state = self._measured_state(builder)
        wrench_source = self._add_wrench_source(builder, measured_state)

        # The fixed target as a C++ source: every Python LeafSystem in a diagram costs ~3 us
        # per plant step by its presence alone (see docs/performance.md), and a TargetSource
        # with a zero twist only ever outputs X_WT.
        # With a path or a region, their fixture is the target source.
        guided = self._guided_fixture(X_WT)
        target = builder.AddNamedSystem("guided_fixture", guided) if guided else (
            builder.AddNamedSystem("target", ConstantValueSource(
                AbstractValue.Make(RigidTransform(X_WT)))))
        X_WT_port = target.GetOutputPort("X_WT") if guided else target.get_output_port()
        seed = builder.AddNamedSystem("seed", MakeSeedSource(scenario.seed))
        if builder.HasSubsystemNamed("ft_sensor"):
            builder.Connect(seed.get_output_port(), builder.GetMutableSubsystemByName(
                "ft_sensor").GetInputPort("seed"))
        surgeon = builder.AddNamedSystem("surgeon", self.MakeSurgeon())
        builder.Connect(seed.get_output_port(), surgeon.GetInputPort("seed"))
        builder.Connect(plant.get_body_poses_output_port(), surgeon.GetInputPort("body_poses"))
        builder.Connect(plant.get_body_spatial_velocities_output_port(),
                        surgeon.GetInputPort("body_spatial_velocities"))
        builder.Connect(surgeon.GetOutputPort("applied_spatial_force"),
                        plant.get_applied_spatial_force_input_port())

        controller = AddCooperativeController(
            builder, self.controller_plant, self.controller_model.C,
            scenario.fixture.to_fixture(),
            scenario.compensation if compensation is None else compensation,
            scenario.controller, period=CONTROLLER_PERIOD, joints=self.controller_model.joints)
        builder.Connect(wrench_source.GetOutputPort("wrench"), controller.GetInputPort("wrench"))
        builder.Connect(wrench_source.GetOutputPort("status"), controller.GetInputPort("status"))
        builder.Connect(X_WT_port, controller.GetInputPort("X_WT"))
        if guided is not None:
            self._connect_guided_fixture(builder, guided, controller)
        builder.Connect(measured_state, controller.GetInputPort("estimated_state"))
        builder.Connect(controller.GetOutputPort("v_command"), self.servo.GetInputPort("v_command"))

        builder.ExportOutput(plant.get_state_output_port(), "robot_state")
        for name in ("e", "e_V", "V_WC_command", "v_command", "fault"):
            builder.ExportOutput(controller.GetOutputPort(name), name)
        for name in ("wrench", "status"):
            builder.ExportOutput(wrench_source.GetOutputPort(name), name)
        builder.ExportOutput(surgeon.GetOutputPort("F_H_W"), "F_H_W")
        builder.ExportOutput(seed.get_output_port(), "seed")
        builder.ExportOutput(X_WT_port, "X_WT")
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

    def _guided_fixture(self, X_WT):
        """The scenario's PathFixture or RegionFixture (None without either): rotations
        free as ``fixture.angular``, orientation target X_WT's rotation. Sets
        ``self.guided_fixture``."""
        scenario = self.scenario
        rotations = VirtualFixture(angular=scenario.fixture.angular,
                                   frame=scenario.fixture.frame)
        self.guided_fixture = None
        if scenario.path.enabled:
            path = scenario.path.to_path(X_WT.rotation())
            self.guided_fixture = PathFixture(
                path, rotations, CONTROLLER_PERIOD, scenario.path.window,
                initial_s=path.closest_global(self.X_WC0.translation()).s)
        elif scenario.region.enabled:
            self.guided_fixture = RegionFixture(scenario.region.to_region(), rotations,
                                                X_WT.rotation(), scenario.region.margin)
        return self.guided_fixture

    @staticmethod
    def _connect_guided_fixture(builder, guided, controller):
        """The guided fixture between the controller's X_WC and its X_WT and
        fixture_in_world inputs; its figure exported (``progress`` or ``signed_distance``)."""
        builder.Connect(controller.GetOutputPort("X_WC"), guided.GetInputPort("X_WC"))
        builder.Connect(guided.GetOutputPort("fixture_in_world"),
                        controller.GetInputPort("fixture_in_world"))
        figure = "progress" if isinstance(guided, PathFixture) else "signed_distance"
        builder.ExportOutput(guided.GetOutputPort(figure), figure)

    def _solve_start(self, X_WT):
        """(q0, X_WC0): the start configuration and the TCP's pose there (the target plus
        ``start_offset``, unless ``robot.start_positions`` fix q0)."""
        scenario = self.scenario
        X_WC0 = RigidTransform(X_WT.rotation(),
                               X_WT.translation() + np.asarray(scenario.start_offset))
        try:
            q0 = SolveRobotStart(self.plant, self.model, X_WC0)
        except ValueError as error:
            raise ValueError(
                f"X_WT, start_offset: the TCP's start (the target X_WT plus start_offset) "
                f"cannot be reached: {error}; set X_WT to a pose the arm reaches (for the "
                f"PA10: translation [0.621, 0.0, 0.548] m, rotation !Rpy {{deg: [-90, 0, "
                f"-90]}}, as models/scenarios/translational.yaml) or robot.start_positions"
            ) from None
        if scenario.robot.start_positions:
            X_WC0 = self.X_WC(q0)
        return q0, X_WC0

    def _controller_model(self):
        """(plant, RobotModel) the controller and the F/T chain use: the simulated plant, or
        a second one with the link and tool length errors of the scenario's ``model_error``
        (its joint offsets are in ``_measured_state``)."""
        scenario, error = self.scenario, self.scenario.model_error
        if not any(error.link_length_errors) and error.tool_length_error == 0.0:
            return self.plant, self.model
        plant = MultibodyPlant(self.plant.time_step())
        X_EC = RigidTransform([0.0, 0.0, error.tool_length_error]) @ scenario.X_EC()  # along E's z
        model = AddRobot(plant, scenario.robot, X_EC,
                         link_length_errors=error.link_length_errors or None)
        plant.Finalize()
        return plant, model

    def _measured_state(self, builder):
        """The joint state the controller and the F/T chain read: the plant's, plus the
        model error's joint offsets (on the controlled joints' positions) if any."""
        state = self.plant.get_state_output_port()
        offsets = self.scenario.model_error.joint_offsets
        if not any(offsets):
            return state
        joints = self.model.joints
        if len(offsets) != len(joints):
            raise ValueError(f"model_error.joint_offsets: expected {len(joints)} offsets in "
                             f"rad (one per controlled joint), got {offsets!r}")
        offset = np.zeros(state.size())
        for joint, value in zip(joints, offsets):
            offset[joint.position_start()] = value
        adder = builder.AddNamedSystem("encoder_offsets", Adder(2, state.size()))
        source = builder.AddNamedSystem("joint_offsets", ConstantVectorSource(offset))
        builder.Connect(state, adder.get_input_port(0))
        builder.Connect(source.get_output_port(), adder.get_input_port(1))
        return adder.get_output_port()

    def _add_wrench_source(self, builder, measured_state):
        """The wrench source (``robot.wrench_source``) added to ``builder``: a system with
        the outputs ``wrench`` (6) and ``status`` (1), the F/T chain's preprocessor or the
        ExternalWrenchObserver, on the controller's model and ``measured_state``."""
        scenario, plant = self.scenario, self.plant
        model_plant, model = self.controller_plant, self.controller_model
        state = measured_state
        if scenario.robot.wrench_source == "observer":
            observer = builder.AddNamedSystem("wrench_observer", ExternalWrenchObserver(
                model_plant, model.C, scenario.robot.observer))
            builder.Connect(state, observer.GetInputPort("robot_state"))
            builder.Connect(plant.get_net_actuation_output_port(),
                            observer.GetInputPort("torque_measured"))
            return observer
        sensor = builder.AddNamedSystem("ft_sensor", FTSensor(
            self.model.sensor_weld, dataclasses.replace(scenario.sensor, seed=scenario.seed),
            faults=scenario.faults))
        builder.Connect(plant.get_reaction_forces_output_port(),
                        sensor.GetInputPort("reaction_forces"))
        preprocessor = builder.AddNamedSystem("ft_preprocessor", FTPreprocessor(
            model_plant, model.S, model.C, scenario.preprocessing,
            tool=self.model.tool_params(plant)))
        builder.Connect(sensor.GetOutputPort("ft_samples"), preprocessor.GetInputPort("ft_samples"))
        builder.Connect(state, preprocessor.GetInputPort("robot_state"))
        return preprocessor

    def SetDefaultCamera(self, meshcat: Meshcat) -> None:
        """Points ``meshcat``'s camera at the TCP's start position from ``CAMERA_OFFSET``."""
        p_WC0 = self.X_WC0.translation()
        meshcat.SetCameraPose(p_WC0 + np.asarray(CAMERA_OFFSET), p_WC0)

    def MakeSurgeon(self) -> SimulatedSurgeon:
        """A new SimulatedSurgeon of the scenario: the hand grasping the tool handle
        ``grasp_offset`` beyond S (without the F/T tool: beyond the flange E, on the TCP's
        body), its target moving from the grasp pose at q0 with the scenario's motion. It
        names the handle by its body index: it also drives a plant built as this station's
        (``vfdrake rehearse`` does so)."""
        scenario, plant, model = self.scenario, self.plant, self.model
        frame = model.S if model.S is not None else model.E
        handle = frame.body()
        p_BG = frame.GetFixedPoseInBodyFrame() @ np.array([0.0, 0.0, scenario.hand.grasp_offset])
        context = plant.CreateDefaultContext()
        X_WB = handle.EvalPoseInWorld(context)
        X_WG0 = RigidTransform(X_WB.rotation(), X_WB @ p_BG)
        self.X_WH0 = X_WG0
        if scenario.motion.kind == "path":
            guided = self.guided_fixture
            voluntary = PathMotion(scenario.motion, X_WG0, guided.path, guided.initial_s)
        else:
            voluntary = VoluntaryMotion(scenario.motion, X_WG0,
                                        point_W=self.X_WC0.translation())
        return SimulatedSurgeon(handle.index(), p_BG, voluntary, scenario.hand, seed=scenario.seed)

    def X_WC(self, q):
        """The TCP pose in W at joint positions q (forward kinematics of the plant)."""
        self.plant.SetPositions(self._kinematics_context, q)
        return self.model.C.CalcPoseInWorld(self._kinematics_context)

    def InitializeContext(self, root_context):
        """Deprecated: a default Context already starts holding the arm at q0 (see the class
        docstring); this still applies the driver's ``Hold`` at the plant's positions in
        ``root_context`` (the root context of this station or of a Diagram containing it)."""
        warnings.warn("PA10Station.InitializeContext is deprecated: a default Context "
                      "already starts holding the arm at q0; drop the call",
                      DeprecationWarning, stacklevel=2)
        self.servo.Hold(root_context, self.plant.GetMyContextFromRoot(root_context))


def MakeSimulationStation(scenario: Scenario, meshcat: Meshcat | None = None,
                          visualization: VisualizationParams | None = None,
                          compensation=None) -> SimulationStation:
    """Returns the SimulationStation Diagram of ``scenario`` (a vfdrake.sim.scenario.Scenario),
    drawing its scene graph in ``meshcat`` if given; ``compensation``, if given, replaces the
    scenario's (see SimulationStation).

    Args:
        scenario: the trial (a vfdrake.sim.scenario.Scenario).
        meshcat: a Meshcat to draw the station's scene graph in (30 Hz); None: none.
        visualization: VisualizationParams of that drawing (None: the defaults).
        compensation: a compensation law's name or a CompensatorBase instance replacing
            ``scenario.compensation``; None: the scenario's.
    """
    return SimulationStation(scenario, meshcat, visualization, compensation)


PA10Station = SimulationStation
"""The simulated station's first name (the paper's robot): the same class as
SimulationStation, whose hardware twin is vfdrake.hardware.station.HardwareStation."""
MakePA10Station = MakeSimulationStation
"""The same function as MakeSimulationStation (its first name)."""
Station = SimulationStation
"""The station of any robot: the same class as SimulationStation (DESIGN's name)."""
MakeStation = MakeSimulationStation
"""Returns the station of any robot's scenario: the same function as MakeSimulationStation."""
