"""The joints the cooperative controller acts on: a subset of its model plant's (an arm's seven
joints on a plant that also holds a gripper's fingers)."""

from collections.abc import Sequence

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Joint, ModelInstanceIndex

MIN_CONTROLLED_JOINTS = 6
"""The controller commands a 6-D twist of C: it needs at least six joints."""


class JointSelection:
    """Where the controlled joints sit in the model plant's q and v, and in the state the
    systems read: the whole plant's [q; v], or one model instance's (its
    ``plant.get_state_output_port(model_instance)``, as MakeHardwareStation's drivers read).

    Attributes:
        positions, velocities: index arrays (m,) into the whole plant's q and v, in the order
            of ``joints`` (the order of ``v_command`` and of J_WC's columns).
        state_positions: index array (m,) into the q part of the state read.
        model_instance: the instance whose state is read; None: the whole plant.
        nq, nv: the sizes of the state read (the instance's or the plant's).
        every: True when the joints are all of the state's velocities, in order, and the
            state is the plant's: nothing to select (the systems then skip the indexing).
    """

    def __init__(self, plant: MultibodyPlant, joints: Sequence[Joint] | None, owner: str,
                 model_instance: ModelInstanceIndex | None = None):
        """Args:
            plant: the finalized model plant.
            joints: distinct 1-DOF joints of ``plant`` (of ``model_instance`` if given), at
                least six; None: every velocity of the state read, in order.
            owner: the argument's name in error messages (e.g. ``AddCooperativeController``).
            model_instance: the arm's model instance of ``plant``; None: the whole plant,
                which then needs nq == nv (no floating body).

        Raises:
            ValueError: naming ``owner``'s argument: nq != nv without a model instance, an
                instance not of ``plant`` or with nq != nv, a joint not of it.
        """
        self.model_instance = model_instance
        q_of, v_of = _state_indices(plant, model_instance, owner)
        self.nq, self.nv = len(q_of), len(v_of)
        if joints is None:
            self.positions, self.velocities = q_of, v_of
        else:
            joints = _checked(plant, tuple(joints), owner, model_instance)
            self.positions = np.array([joint.position_start() for joint in joints])
            self.velocities = np.array([joint.velocity_start() for joint in joints])
        where = {int(index): i for i, index in enumerate(q_of)}
        self.state_positions = np.array([where[int(index)] for index in self.positions],
                                        dtype=int)
        self.size = len(self.velocities)
        self.every = (model_instance is None and self.size == plant.num_velocities()
                      and np.array_equal(self.velocities, np.arange(self.size))
                      and np.array_equal(self.positions, np.arange(self.size)))

    def set_positions(self, plant: MultibodyPlant, plant_context, q) -> None:
        """Writes the state's q into ``plant_context`` (the instance's, or the plant's)."""
        if self.model_instance is None:
            plant.SetPositions(plant_context, q)
        else:
            plant.SetPositions(plant_context, self.model_instance, q)


def _state_indices(plant, model_instance, owner):
    """The indices into the whole plant's q and v of the state read, checked nq == nv."""
    if model_instance is None:
        nq, nv = plant.num_positions(), plant.num_velocities()
        if nq != nv:
            raise ValueError(
                f"{owner}.model_instance: the plant has nq={nq} != nv={nv} (a floating body or "
                "a ball joint): pass the arm's model instance (its state alone is then read)")
        return np.arange(nq), np.arange(nv)
    if not (isinstance(model_instance, ModelInstanceIndex)
            and int(model_instance) < plant.num_model_instances()):
        raise ValueError(f"{owner}.model_instance: expected a ModelInstanceIndex of the model "
                         f"plant, got {model_instance!r}")
    q_of = plant.GetPositionsFromArray(model_instance, np.arange(plant.num_positions(),
                                                                 dtype=float)).astype(int)
    v_of = plant.GetVelocitiesFromArray(model_instance, np.arange(plant.num_velocities(),
                                                                  dtype=float)).astype(int)
    if len(q_of) != len(v_of):
        raise ValueError(
            f"{owner}.model_instance: expected an arm (revolute or prismatic joints, nq == nv), "
            f"got {plant.GetModelInstanceName(model_instance)!r} with nq={len(q_of)}, "
            f"nv={len(v_of)}")
    return q_of, v_of


def _checked(plant, joints, owner, model_instance=None):
    for joint in joints:
        if not (isinstance(joint, Joint) and int(joint.index()) < plant.num_joints()
                and plant.get_joint(joint.index()).name() == joint.name()
                and plant.get_joint(joint.index()).model_instance() == joint.model_instance()):
            name = joint.name() if isinstance(joint, Joint) else repr(joint)
            raise ValueError(f"{owner}.joints: {name} is not a joint of the model plant")
        if model_instance is not None and joint.model_instance() != model_instance:
            raise ValueError(f"{owner}.joints: {joint.name()} is not a joint of model instance "
                             f"{plant.GetModelInstanceName(model_instance)!r}")
        if joint.num_velocities() != 1 or joint.num_positions() != 1:
            raise ValueError(f"{owner}.joints: {joint.name()} has {joint.num_velocities()} "
                             "velocities; expected 1-DOF (revolute or prismatic) joints")
    names = [joint.name() for joint in joints]
    if len({joint.index() for joint in joints}) != len(joints) \
            or len(joints) < MIN_CONTROLLED_JOINTS:
        raise ValueError(f"{owner}.joints: expected at least {MIN_CONTROLLED_JOINTS} distinct "
                         f"joints (a 6-D twist of C), got {names}")
    return joints
