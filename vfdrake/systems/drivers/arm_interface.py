"""ArmInterface: the one protocol between the controller side and a real arm's driver.

What a robot side provides: the measured joint state [q; v], optionally the arm's own
external-torque estimate, and a command input of joint velocities (with a "hold" input that
stops it: position = measured, or zero velocity). An arm is one subclass that says which
messages carry these (``IiwaLcmInterface``, ``PandaLcmInterface``); a third arm (a lab's own
bridge) is one more file.
"""

import abc
import dataclasses

import numpy as np
from pydrake.lcm import DrakeLcmInterface
from pydrake.systems.framework import DiagramBuilder, InputPort, OutputPort, System
from pydrake.systems.lcm import LcmPublisherSystem
from pydrake.systems.primitives import Multiplexer

from vfdrake.config.timing import CONTROLLER_PERIOD
from vfdrake.systems.drivers.joint_command_integrator import JointCommandIntegrator

COMMAND_OFFSET = 1e-4
"""s: the command is integrated this long after the controller's tick and published twice
this long after it, so that a tick's command leaves in the same 5 ms period."""


@dataclasses.dataclass
class ArmPorts:
    """The ports an ArmInterface adds to a builder (all in the arm's joint order).

    Attributes:
        robot_state: output (2n), the measured [q (rad); v (rad/s)]: the controller's
            ``robot_state`` when the controller's model is the arm alone.
        position_measured: output (n), rad.
        torque_external: output (n), N*m, the arm's external-torque estimate (the torque the
            environment applies to each joint), or None when the arm has none.
        v_command: input (n), the joint velocity command, rad/s.
        hold: input (1), > 0.5 holds the arm (position = measured, or zero velocity).
        status_subscriber: the LcmSubscriberSystem of the arm's status.
        command_publisher: the LcmPublisherSystem of the arm's command (periodic at the
            controller's period; ``ForcedPublish`` sends one at once).
    """

    robot_state: OutputPort
    position_measured: OutputPort
    torque_external: OutputPort | None
    v_command: InputPort
    hold: InputPort
    status_subscriber: System
    command_publisher: System


class ArmInterface(abc.ABC):
    """A real arm behind LCM, as the controller side sees it.

    Args:
        num_joints: n, the arm's joints (the controller's model must have n positions and
            velocities: the arm alone, its tool welded).
        status_channel, command_channel: the LCM channels.
        control_mode: "position" (the velocity command integrated, each tick at most
            ``max_position_step`` from the measured position) or "velocity".
        max_position_step: rad, see JointCommandIntegrator.
    """

    name = ""
    """The ``hardware.arm_driver.kind`` this interface serves."""

    def __init__(self, num_joints: int, status_channel: str, command_channel: str,
                 control_mode: str = "position", max_position_step: float = 0.01):
        if control_mode not in self.control_modes():
            raise ValueError(f"control_mode: expected one of {self.control_modes()} for the "
                             f"{self.name}, got {control_mode!r}")
        self.num_joints = num_joints
        self.status_channel, self.command_channel = status_channel, command_channel
        self.control_mode = control_mode
        self.max_position_step = max_position_step

    @classmethod
    def control_modes(cls) -> tuple[str, ...]:
        """The command modes the arm's driver offers."""
        return ("position",)

    def AddToBuilder(self, builder: DiagramBuilder, lcm: DrakeLcmInterface) -> ArmPorts:
        """Adds the status subscriber and receiver, the command integrator, sender and
        publisher (named ``arm_*``) to ``builder``; returns their ports."""
        n = self.num_joints
        subscriber, q, v, tau_external = self._add_status(builder, lcm)
        integrator = builder.AddNamedSystem("arm_command_integrator", JointCommandIntegrator(
            n, CONTROLLER_PERIOD, self.max_position_step, offset=COMMAND_OFFSET))
        builder.Connect(q, integrator.GetInputPort("position_measured"))
        command = integrator.GetOutputPort(self.control_mode)
        publisher = self._add_command(builder, lcm, command)
        state = builder.AddNamedSystem("arm_state", Multiplexer([n, n]))
        builder.Connect(q, state.get_input_port(0))
        builder.Connect(v, state.get_input_port(1))
        return ArmPorts(state.get_output_port(), q, tau_external,
                        integrator.GetInputPort("v_command"), integrator.GetInputPort("hold"),
                        subscriber, publisher)

    @abc.abstractmethod
    def _add_status(self, builder, lcm):
        """Adds the status path; returns (subscriber, q port, v port, tau_external port or
        None)."""

    @abc.abstractmethod
    def _add_command(self, builder, lcm, command):
        """Adds the command path fed by ``command`` (the integrator's position or velocity
        output, n); returns the LcmPublisherSystem."""

    @abc.abstractmethod
    def hold_message(self, position_measured: np.ndarray, utime: int = 0) -> bytes:
        """The encoded command that holds the arm at ``position_measured`` (rad): what is
        sent on every exit path until the process ends."""

    @abc.abstractmethod
    def decode_status(self, data: bytes) -> tuple[int, np.ndarray, np.ndarray]:
        """(utime in us, q (n) rad, v (n) rad/s) of an encoded status message."""


def AddCommandPublisher(builder: DiagramBuilder, lcm: DrakeLcmInterface, channel: str,
                        message_type, sender: System) -> System:
    """Adds the LcmPublisherSystem of an arm's commands, fed by ``sender``'s output (the
    encoded ``message_type``), publishing on ``channel`` every controller period, after the
    integrator's tick; returns it."""
    publisher = builder.AddNamedSystem("arm_command_publisher", LcmPublisherSystem.Make(
        channel, message_type, lcm, publish_period=CONTROLLER_PERIOD,
        publish_offset=2 * COMMAND_OFFSET, use_cpp_serializer=True))
    builder.Connect(sender.get_output_port(), publisher.get_input_port())
    return publisher
