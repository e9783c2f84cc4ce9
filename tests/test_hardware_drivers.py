"""The arms over LCM (vfdrake.systems.drivers: ArmInterface, IiwaLcmInterface,
PandaLcmInterface, JointCommandIntegrator): Drake's messages in and out over memq://."""

import numpy as np
import pytest
from drake import lcmt_iiwa_command, lcmt_iiwa_status, lcmt_panda_command, lcmt_panda_status
from pydrake.lcm import DrakeLcm
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.lcm import LcmInterfaceSystem

from vfdrake.systems.drivers.iiwa_lcm import IiwaLcmInterface
from vfdrake.systems.drivers.joint_command_integrator import JointCommandIntegrator
from vfdrake.systems.drivers.panda_lcm import PandaLcmInterface

N = 7
H = 0.005
Q = np.linspace(-0.6, 0.6, N)
V = np.linspace(0.1, 0.7, N)
TAU_EXTERNAL = np.linspace(-3.0, 3.0, N)


def _iiwa_status(utime=1_000_000):
    message = lcmt_iiwa_status()
    message.utime, message.num_joints = utime, N
    message.joint_position_measured = list(Q)
    message.joint_velocity_estimated = list(V)
    message.joint_torque_external = list(TAU_EXTERNAL)
    for name in ("joint_position_commanded", "joint_position_ipo", "joint_torque_measured",
                 "joint_torque_commanded"):
        setattr(message, name, [0.0] * N)
    return message


def _panda_status(utime=1_000_000):
    message = lcmt_panda_status()
    message.utime, message.num_joints = utime, N
    message.joint_position = list(Q)
    message.joint_velocity = list(V)
    message.joint_torque_external = list(TAU_EXTERNAL)
    for name in ("joint_position_desired", "joint_velocity_desired",
                 "joint_acceleration_desired", "joint_torque", "joint_torque_desired"):
        setattr(message, name, [0.0] * N)
    return message


class _Rig:
    """An ArmInterface in a diagram on memq://, its command channel recorded."""

    def __init__(self, arm, status):
        self.lcm = DrakeLcm("memq://")
        builder = DiagramBuilder()
        builder.AddSystem(LcmInterfaceSystem(self.lcm))
        self.ports = arm.AddToBuilder(builder, self.lcm)
        builder.ExportInput(self.ports.v_command, "v_command")
        builder.ExportInput(self.ports.hold, "hold")
        builder.ExportOutput(self.ports.robot_state, "robot_state")
        builder.ExportOutput(self.ports.torque_external, "torque_external")
        self.diagram = builder.Build()
        self.commands = []
        self.lcm.Subscribe(arm.command_channel, self.commands.append)
        self.lcm.Publish(arm.status_channel, status.encode())
        self.simulator = Simulator(self.diagram)
        self.context = self.simulator.get_mutable_context()
        self.diagram.GetInputPort("v_command").FixValue(self.context, np.zeros(N))
        self.diagram.GetInputPort("hold").FixValue(self.context, [0.0])
        self.simulator.Initialize()

    def tick(self, k):
        """Advances through tick k's command publication; handles what was published."""
        self.simulator.AdvanceTo(k * H + 3e-4)
        self.lcm.HandleSubscriptions(0)

    def output(self, name):
        return self.diagram.GetOutputPort(name).Eval(self.context)


@pytest.fixture(params=["iiwa", "panda_position", "panda_velocity"])
def rig(request):
    if request.param == "iiwa":
        return "iiwa", _Rig(IiwaLcmInterface(N, "IIWA_STATUS", "IIWA_COMMAND"), _iiwa_status())
    mode = request.param.split("_")[1]
    return request.param, _Rig(PandaLcmInterface(N, "PANDA_STATUS", "PANDA_COMMAND", mode),
                               _panda_status())


def test_the_status_message_becomes_the_measured_state_and_external_torque(rig):
    _, rig = rig
    rig.tick(0)
    np.testing.assert_array_equal(rig.output("robot_state"), np.concatenate([Q, V]))
    np.testing.assert_array_equal(rig.output("torque_external"), TAU_EXTERNAL)


def _command(kind, data):
    if kind == "iiwa":
        message = lcmt_iiwa_command.decode(data)
        return message, np.asarray(message.joint_position)
    message = lcmt_panda_command.decode(data)
    values = message.joint_velocity if kind == "panda_velocity" else message.joint_position
    return message, np.asarray(values)


def test_the_velocity_command_becomes_the_arms_command_each_tick(rig):
    kind, rig = rig
    v_command = np.linspace(-0.2, 0.2, N)
    rig.diagram.GetInputPort("v_command").FixValue(rig.context, v_command)
    for k in range(4):
        rig.tick(k)
    assert len(rig.commands) == 4  # one command per 5 ms tick
    message, first = _command(kind, rig.commands[0])
    expected_first = np.zeros(N) if kind == "panda_velocity" else Q
    np.testing.assert_allclose(first, expected_first, atol=1e-12)  # the first tick holds
    _, last = _command(kind, rig.commands[-1])
    if kind == "panda_velocity":
        np.testing.assert_allclose(last, v_command, atol=1e-12)
        assert message.control_mode_expected == 2  # PandaControlMode.kVelocity
    else:  # integrated: three armed ticks of h v from the measured position
        np.testing.assert_allclose(last, Q + 3 * H * v_command, atol=1e-12)
    if kind == "iiwa":
        assert message.utime == 1_000_000  # the status's time, echoed


def test_hold_commands_the_measured_position_or_zero_velocity(rig):
    kind, rig = rig
    rig.diagram.GetInputPort("v_command").FixValue(rig.context, np.full(N, 0.5))
    for k in range(3):
        rig.tick(k)
    rig.diagram.GetInputPort("hold").FixValue(rig.context, [1.0])
    rig.tick(3)
    _, held = _command(kind, rig.commands[-1])
    np.testing.assert_allclose(held, np.zeros(N) if kind == "panda_velocity" else Q, atol=1e-12)


@pytest.mark.parametrize("interface, decode", [
    (IiwaLcmInterface(N, "S", "C"), lcmt_iiwa_command.decode),
    (PandaLcmInterface(N, "S", "C", "position"), lcmt_panda_command.decode),
])
def test_the_hold_message_is_the_measured_position(interface, decode):
    message = decode(interface.hold_message(Q, utime=42))
    assert message.utime == 42
    np.testing.assert_array_equal(message.joint_position, Q)


def test_the_panda_velocity_hold_message_is_zero_velocity():
    message = lcmt_panda_command.decode(
        PandaLcmInterface(N, "S", "C", "velocity").hold_message(Q))
    assert message.num_joint_position == 0
    np.testing.assert_array_equal(message.joint_velocity, np.zeros(N))


@pytest.mark.parametrize("interface, status", [
    (IiwaLcmInterface(N, "S", "C"), _iiwa_status(7)),
    (PandaLcmInterface(N, "S", "C"), _panda_status(7)),
])
def test_decode_status_reads_time_position_and_velocity(interface, status):
    utime, q, v = interface.decode_status(status.encode())
    assert utime == 7
    np.testing.assert_array_equal(q, Q)
    np.testing.assert_array_equal(v, V)


def test_the_iiwa_offers_position_mode_only():
    with pytest.raises(ValueError, match="control_mode: expected one of"):
        IiwaLcmInterface(N, "S", "C", "velocity")


def _integrator_tick(system, context):
    context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))
    return system.GetOutputPort("position").Eval(context).copy()


def test_the_position_command_never_leaves_the_bounded_step_around_the_measurement():
    b = 0.01
    system = JointCommandIntegrator(2, H, b)
    context = system.CreateDefaultContext()
    q_m = np.array([0.3, -0.2])
    system.GetInputPort("position_measured").FixValue(context, q_m)
    system.GetInputPort("v_command").FixValue(context, [100.0, -100.0])  # a wild command
    np.testing.assert_array_equal(_integrator_tick(system, context), q_m)  # first tick: q_m
    for _ in range(5):
        q_c = _integrator_tick(system, context)
        assert np.all(np.abs(q_c - q_m) <= b + 1e-15)
    np.testing.assert_allclose(q_c, q_m + [b, -b])
    q_m = q_m + 0.5  # the measurement jumps: the command follows within b
    system.GetInputPort("position_measured").FixValue(context, q_m)
    system.GetInputPort("v_command").FixValue(context, [0.0, 0.0])
    np.testing.assert_allclose(_integrator_tick(system, context), q_m - b)


def test_the_integrator_integrates_within_the_bound_and_holds_on_request():
    system = JointCommandIntegrator(1, H, 0.05)
    context = system.CreateDefaultContext()
    system.GetInputPort("position_measured").FixValue(context, [1.0])
    system.GetInputPort("v_command").FixValue(context, [2.0])
    _integrator_tick(system, context)
    np.testing.assert_allclose(_integrator_tick(system, context), [1.0 + 2.0 * H])
    np.testing.assert_allclose(system.GetOutputPort("velocity").Eval(context), [2.0])
    system.GetInputPort("hold").FixValue(context, [1.0])
    np.testing.assert_array_equal(_integrator_tick(system, context), [1.0])
    np.testing.assert_array_equal(system.GetOutputPort("velocity").Eval(context), [0.0])


@pytest.mark.parametrize("kwargs, message", [
    ({"num_joints": 0}, "num_joints: expected a positive integer"),
    ({"max_step": 0.0}, "max_step: expected a number > 0"),
    ({"offset": 0.005}, "offset: expected a number in"),
])
def test_the_integrator_refuses_bad_arguments(kwargs, message):
    arguments = {"num_joints": 2, "period": H, "max_step": 0.01, **kwargs}
    with pytest.raises(ValueError, match=message):
        JointCommandIntegrator(**arguments)
