"""Test rigs: an ideal kinematic robot, the test arms under models/test_arms/, the closed
loop of both with AddCooperativeController, and an iiwa's status message as its driver sends
it."""

import os

import numpy as np
from drake import lcmt_iiwa_status
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import FixedOffsetFrame
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem

from vfdrake.config import CONTROLLER_PERIOD
from vfdrake.config.robot import RobotParams
from vfdrake.core.fixtures import VirtualFixture
from vfdrake.core.status import WrenchStatus
from vfdrake.resources import MODELS_DIR
from vfdrake.robots.arm import DRAKE_MODELS_ENV
from vfdrake.systems.controller.cooperative_controller import AddCooperativeController

MODELS = MODELS_DIR / "test_arms"
DRAKE_MODELS_SKIP_REASON = (
    f"{DRAKE_MODELS_ENV} is not set: Drake's models (iiwa14, Panda, UR3e) come from a local "
    "checkout of https://github.com/RobotLocomotion/models; the tests never download")
"""Why a test that needs ``package://drake_models`` is skipped (``have_drake_models``)."""
ROBOT_PERIOD = 0.001  # s; the controller's 5 ms divides it, so the integration is exact
TOOL_LENGTH = 0.1  # m, TCP beyond the flange along its z axis
# Regular start configurations (rad), away from singularities and limits.
Q_START = {
    6: np.array([0.1, 0.5, 1.0, 0.2, 0.8, 0.1]),
    7: np.array([0.1, 0.5, 0.1, -1.2, 0.1, 0.9, 0.1]),
}


def have_drake_models() -> bool:
    """Whether a local checkout of Drake's models is registered (``DRAKE_MODELS`` set)."""
    return bool(os.environ.get(DRAKE_MODELS_ENV))


def TestArmParams(dof, **fields) -> RobotParams:
    """RobotParams of the 6- or 7-DOF test arm as a scenario's robot: from
    ``package://vfdrake/test_arms/``, the TCP TOOL_LENGTH beyond the flange, home at
    Q_START[dof]; ``fields`` override any of them."""
    defaults = dict(model=f"package://vfdrake/test_arms/test_arm{dof}.urdf",
                    X_EC=Transform(RigidTransform([0.0, 0.0, TOOL_LENGTH])),
                    home_positions=Q_START[dof].tolist())
    return RobotParams(**(defaults | fields))


def MakeTestArm(dof):
    """A finalized MultibodyPlant of the 6- or 7-DOF test arm and its TCP frame C."""
    plant = MultibodyPlant(time_step=0.0)
    instance = Parser(plant).AddModels(str(MODELS / f"test_arm{dof}.urdf"))[0]
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base_link", instance))
    flange = plant.GetFrameByName(f"link{dof}", instance)
    tcp = plant.AddFrame(FixedOffsetFrame("tcp", flange, RigidTransform([0, 0, TOOL_LENGTH])))
    plant.Finalize()
    return plant, tcp


class IdealKinematicRobot(LeafSystem):
    """q integrates v_command exactly (zero-order hold at ROBOT_PERIOD).

    Ports: ``v_command`` (n, rad/s) in; ``robot_state`` (2n, [q (rad); v (rad/s)]) out, where v
    is the velocity being held.
    """

    def __init__(self, q0):
        super().__init__()
        n = len(q0)
        self._v = self.DeclareVectorInputPort("v_command", n)
        self._q = self.DeclareDiscreteState(np.asarray(q0, dtype=float))
        self.DeclareVectorOutputPort("robot_state", 2 * n, self._calc_state)
        self.DeclarePeriodicDiscreteUpdateEvent(ROBOT_PERIOD, 0.0, self._integrate)

    def _integrate(self, context, discrete_state):
        q = context.get_discrete_state(self._q).get_value()
        discrete_state.get_mutable_vector(self._q).SetFromVector(
            q + ROBOT_PERIOD * self._v.Eval(context))

    def _calc_state(self, context, output: BasicVector):
        output.SetFromVector(np.concatenate((
            context.get_discrete_state(self._q).get_value(), self._v.Eval(context))))


class ControllerLoop:
    """Test arm + ideal robot + AddCooperativeController, every controller input fixed by the
    test: ``wrench`` zero, ``X_WT`` the start pose of C moved by ``target_offset`` (rotation
    applied in W, translation added), ``status`` OK, ``rearm`` 0."""

    def __init__(self, dof, fixture, compensation, params=None, target_offset=RigidTransform()):
        self.plant, tcp = MakeTestArm(dof)
        self.fixture = fixture
        builder = DiagramBuilder()
        robot = builder.AddSystem(IdealKinematicRobot(Q_START[dof]))
        self.controller = AddCooperativeController(
            builder, self.plant, tcp, fixture, compensation, params)
        builder.Connect(robot.get_output_port(), self.controller.GetInputPort("estimated_state"))
        builder.Connect(self.controller.GetOutputPort("v_command"), robot.get_input_port())
        for name in ("wrench", "X_WT", "status", "rearm"):
            builder.ExportInput(self.controller.GetInputPort(name), name)
        self.diagram = builder.Build()
        self.simulator = Simulator(self.diagram)
        self.context = self.simulator.get_mutable_context()
        plant_context = self.plant.CreateDefaultContext()
        self.plant.SetPositions(plant_context, Q_START[dof])
        self.X_WC0 = tcp.CalcPoseInWorld(plant_context)
        self.X_WT = RigidTransform(target_offset.rotation().multiply(self.X_WC0.rotation()),
                                   self.X_WC0.translation() + target_offset.translation())
        self.set("X_WT", self.X_WT)
        self.push(np.zeros(6))
        self.set("status", [float(WrenchStatus.OK)])
        self.set("rearm", [0.0])

    def set(self, name, value):
        self.diagram.GetInputPort(name).FixValue(self.context, value)

    def push(self, wrench):
        """Fixes the hand's wrench ([tau; f] at C in W, N*m and N)."""
        self.set("wrench", np.asarray(wrench, dtype=float))

    def run_for(self, seconds):
        self.simulator.AdvanceTo(self.context.get_time() + seconds)
        return self

    def to_next_tick(self):
        """Advances just past the next controller tick (ticks at multiples of the period)."""
        next_tick = (np.floor(self.context.get_time() / CONTROLLER_PERIOD + 1e-9) + 1)
        self.simulator.AdvanceTo(next_tick * CONTROLLER_PERIOD + 1e-4)

    def output(self, name):
        return self.controller.GetOutputPort(name).Eval(
            self.controller.GetMyContextFromRoot(self.context))

    def X_WC(self):
        return self.output("X_WC")

    def q(self):
        return self.context.get_discrete_state(0).get_value().copy()


FREE_TRANSLATION = VirtualFixture(linear=[[1, 0, 0], [0, 1, 0], [0, 0, 1]])
"""Every translation preferred, no rotation: a fixture that lets walls alone stop the TCP."""


def push_into_a_wall(plant, tcp, q0, normal, compensation: str, seconds: float = 1.5,
                     force: float = 10.0) -> tuple[float, int]:
    """The hand pushing ``force`` (N) into a plane wall 1 mm ahead of the TCP (its
    ``normal`` toward the forbidden side) and three times that along it, for ``seconds``;
    the ideal robot integrates the sent ``v_command`` from ``q0``.

    Returns:
        (the deepest the TCP gets beyond the wall over the run, m (<= 0: never reached),
        the controller's fault code at the end).
    """
    from pydrake.systems.primitives import LogVectorOutput

    from vfdrake.config import AdmittanceParams, PlaneWall, SafetyParams

    plant_context = plant.CreateDefaultContext()
    plant.SetPositions(plant_context, q0)
    X_WC0 = tcp.CalcPoseInWorld(plant_context)
    n = np.asarray(normal, dtype=float) / np.linalg.norm(normal)
    along = np.cross(n, [0.3, 0.5, 0.8])
    along /= np.linalg.norm(along)
    wall = X_WC0.translation() + 0.001 * n
    params = AdmittanceParams(safety=SafetyParams(planes=[
        PlaneWall(point=wall.tolist(), normal=n.tolist())]))
    builder = DiagramBuilder()
    robot = builder.AddSystem(IdealKinematicRobot(q0))
    controller = AddCooperativeController(builder, plant, tcp, FREE_TRANSLATION, compensation,
                                          params)
    builder.Connect(robot.get_output_port(), controller.GetInputPort("estimated_state"))
    builder.Connect(controller.GetOutputPort("v_command"), robot.get_input_port())
    log = LogVectorOutput(robot.get_output_port(), builder, 0.001)
    simulator = Simulator(builder.Build())
    context = controller.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    controller.GetInputPort("X_WT").FixValue(context, X_WC0)
    controller.GetInputPort("status").FixValue(context, [float(WrenchStatus.OK)])
    controller.GetInputPort("wrench").FixValue(context, np.r_[0, 0, 0, force * (n + 3 * along)])
    simulator.AdvanceTo(seconds)
    deepest = -np.inf
    for x in log.FindLog(simulator.get_context()).data().T:
        plant.SetPositions(plant_context, x[:plant.num_positions()])
        deepest = max(deepest, n @ (tcp.CalcPoseInWorld(plant_context).translation() - wall))
    return float(deepest), int(controller.GetOutputPort("fault").Eval(context)[0])


ALONG_Y_SCENARIO = """\
X_WT: {translation: [0.621, 0.0, 0.548], rotation: !Rpy { deg: [-90.0, 0.0, -90.0] }}
fixture: {linear: [[0.0, 1.0, 0.0]]}
"""
"""The YAML lines a short test scenario shares: the paper's target T (sec. 5.1) and the
translational fixture along world y; a test adds its own keys (name, duration, motion, ...)."""


def iiwa_status_message(q, utime: int = 0) -> lcmt_iiwa_status:
    """An ``lcmt_iiwa_status`` as drake-iiwa-driver sends it for an arm at rest at ``q`` (n
    joint positions, rad) at ``utime`` (us): velocities and torques zero, the commanded and
    interpolated positions zero. Set ``utime`` and ``encode()`` it to publish."""
    n = len(q)
    message = lcmt_iiwa_status()
    message.utime, message.num_joints = utime, n
    message.joint_position_measured = list(q)
    for name in ("joint_velocity_estimated", "joint_position_commanded", "joint_position_ipo",
                 "joint_torque_measured", "joint_torque_commanded", "joint_torque_external"):
        setattr(message, name, [0.0] * n)
    return message
