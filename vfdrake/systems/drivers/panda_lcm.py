"""PandaLcmInterface: the Franka Panda through Drake's lcmt_panda_* messages (the
franka-driver bridge), with Drake's own PandaStatusReceiver and PandaCommandSender."""

import numpy as np
from drake import lcmt_panda_command, lcmt_panda_status
from pydrake.manipulation import PandaCommandSender, PandaControlMode, PandaStatusReceiver
from pydrake.systems.lcm import LcmSubscriberSystem

from vfdrake.systems.drivers.arm_interface import AddCommandPublisher, ArmInterface

_MODES = {"position": PandaControlMode.kPosition, "velocity": PandaControlMode.kVelocity}


class PandaLcmInterface(ArmInterface):
    """The Panda: ``lcmt_panda_status`` in, ``lcmt_panda_command`` out, velocity mode (its
    driver offers it: the joint velocity command sent as it is, zero while held) or position
    mode (as the iiwa's, JointCommandIntegrator's bounded position).

    The status gives q (``joint_position``), v (``joint_velocity``) and the Panda's
    external-torque estimate (``joint_torque_external``, N*m).
    """

    name = "panda"

    @classmethod
    def control_modes(cls):
        return ("velocity", "position")

    def _add_status(self, builder, lcm):
        subscriber = builder.AddNamedSystem("arm_status_subscriber", LcmSubscriberSystem.Make(
            self.status_channel, lcmt_panda_status, lcm, use_cpp_serializer=True))
        receiver = builder.AddNamedSystem("arm_status_receiver",
                                          PandaStatusReceiver(self.num_joints))
        builder.Connect(subscriber.get_output_port(),
                        receiver.GetInputPort("lcmt_panda_status"))
        return (subscriber, receiver.GetOutputPort("position_measured"),
                receiver.GetOutputPort("velocity_measured"),
                receiver.GetOutputPort("torque_external"))

    def _add_command(self, builder, lcm, command):
        sender = builder.AddNamedSystem("arm_command_sender", PandaCommandSender(
            self.num_joints, _MODES[self.control_mode]))
        builder.Connect(command, sender.GetInputPort(self.control_mode))
        return AddCommandPublisher(builder, lcm, self.command_channel, lcmt_panda_command, sender)

    def hold_message(self, position_measured, utime=0):
        n = self.num_joints
        message = lcmt_panda_command()
        message.utime = int(utime)
        message.control_mode_expected = _MODES[self.control_mode]
        if self.control_mode == "velocity":
            message.num_joint_velocity, message.joint_velocity = n, [0.0] * n
        else:
            message.num_joint_position = n
            message.joint_position = [float(q) for q in position_measured]
        return message.encode()

    def decode_status(self, data):
        message = lcmt_panda_status.decode(data)
        return (message.utime, np.asarray(message.joint_position),
                np.asarray(message.joint_velocity))
