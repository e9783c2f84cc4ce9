"""IiwaLcmInterface: the KUKA iiwa through drake-iiwa-driver's LCM messages, with Drake's own
IiwaStatusReceiver and IiwaCommandSender."""

import numpy as np
from drake import lcmt_iiwa_command, lcmt_iiwa_status
from pydrake.manipulation import IiwaCommandSender, IiwaControlMode, IiwaStatusReceiver
from pydrake.systems.lcm import LcmSubscriberSystem

from vfdrake.systems.drivers.arm_interface import AddCommandPublisher, ArmInterface


class IiwaLcmInterface(ArmInterface):
    """The iiwa: ``lcmt_iiwa_status`` in (200 Hz), ``lcmt_iiwa_command`` out, position mode.

    The status gives q (``joint_position_measured``), v (``joint_velocity_estimated``) and
    the arm's external-torque estimate (``joint_torque_external``, N*m: offered as
    ``torque_external`` for a wrench source through the Jacobian). The command is the
    position JointCommandIntegrator makes of the velocity command (never more than
    ``max_position_step`` from the measured position), its ``utime`` the status's.
    """

    name = "iiwa"

    def _add_status(self, builder, lcm):
        n = self.num_joints
        subscriber = builder.AddNamedSystem("arm_status_subscriber", LcmSubscriberSystem.Make(
            self.status_channel, lcmt_iiwa_status, lcm, use_cpp_serializer=True))
        self._receiver = receiver = builder.AddNamedSystem("arm_status_receiver",
                                                           IiwaStatusReceiver(n))
        builder.Connect(subscriber.get_output_port(), receiver.GetInputPort("lcmt_iiwa_status"))
        return (subscriber, receiver.GetOutputPort("position_measured"),
                receiver.GetOutputPort("velocity_estimated"),
                receiver.GetOutputPort("torque_external"))

    def _add_command(self, builder, lcm, command):
        sender = builder.AddNamedSystem("arm_command_sender", IiwaCommandSender(
            self.num_joints, IiwaControlMode.kPositionOnly))
        builder.Connect(command, sender.GetInputPort("position"))
        builder.Connect(self._receiver.GetOutputPort("time_measured"),
                        sender.GetInputPort("time"))
        return AddCommandPublisher(builder, lcm, self.command_channel, lcmt_iiwa_command, sender)

    def hold_message(self, position_measured, utime=0):
        message = lcmt_iiwa_command()
        message.utime = int(utime)
        message.num_joints = self.num_joints
        message.joint_position = [float(q) for q in position_measured]
        message.num_torques = 0
        message.joint_torque = []
        return message.encode()

    def decode_status(self, data):
        message = lcmt_iiwa_status.decode(data)
        return (message.utime, np.asarray(message.joint_position_measured),
                np.asarray(message.joint_velocity_estimated))
