"""The joints the cooperative controller acts on: a subset of its model plant's (an arm's seven
joints on a plant that also holds a gripper's fingers)."""

from collections.abc import Sequence

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Joint

MIN_CONTROLLED_JOINTS = 6
"""The controller commands a 6-D twist of C: it needs at least six joints."""


class JointSelection:
    """Where the controlled joints sit in the model plant's q and v.

    Attributes:
        positions, velocities: index arrays (m,) into q and v, in the order of ``joints``
            (the order of ``v_command`` and of J_WC's columns).
        every: True when the joints are all of the plant's velocities, in order: nothing
            to select (the systems then skip the indexing).
    """

    def __init__(self, plant: MultibodyPlant, joints: Sequence[Joint] | None, owner: str):
        """Args:
            plant: the finalized model plant (nq == nv).
            joints: distinct 1-DOF joints of ``plant``, at least six; None: every
                velocity of the plant, in order.
            owner: the argument's name in error messages (e.g. ``AddCooperativeController``).
        """
        if joints is None:
            self.velocities = np.arange(plant.num_velocities())
            self.positions = np.arange(plant.num_positions())
        else:
            joints = _checked(plant, tuple(joints), owner)
            self.positions = np.array([joint.position_start() for joint in joints])
            self.velocities = np.array([joint.velocity_start() for joint in joints])
        self.size = len(self.velocities)
        self.every = (self.size == plant.num_velocities()
                      and np.array_equal(self.velocities, np.arange(self.size))
                      and np.array_equal(self.positions, np.arange(self.size)))


def _checked(plant, joints, owner):
    for joint in joints:
        if not (isinstance(joint, Joint) and int(joint.index()) < plant.num_joints()
                and plant.get_joint(joint.index()).name() == joint.name()
                and plant.get_joint(joint.index()).model_instance() == joint.model_instance()):
            name = joint.name() if isinstance(joint, Joint) else repr(joint)
            raise ValueError(f"{owner}.joints: {name} is not a joint of the model plant")
        if joint.num_velocities() != 1 or joint.num_positions() != 1:
            raise ValueError(f"{owner}.joints: {joint.name()} has {joint.num_velocities()} "
                             "velocities; expected 1-DOF (revolute or prismatic) joints")
    names = [joint.name() for joint in joints]
    if len({joint.index() for joint in joints}) != len(joints) \
            or len(joints) < MIN_CONTROLLED_JOINTS:
        raise ValueError(f"{owner}.joints: expected at least {MIN_CONTROLLED_JOINTS} distinct "
                         f"joints (a 6-D twist of C), got {names}")
    return joints
