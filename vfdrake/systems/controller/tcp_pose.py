"""TcpPose: forward kinematics of the controller's model plant, X_WC and J_WC."""

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import LeafSystem

from vfdrake.systems.controller.joint_selection import JointSelection
from vfdrake.systems.plant_context_cache import DeclarePlantContextCache

_NAN_POSE = RigidTransform(np.full((3, 4), np.nan))


class TcpPose(LeafSystem):
    """The TCP pose and its spatial-velocity Jacobian from the robot state.

    .. pydrake_system::

        name: TcpPose
        input_ports:
        - robot_state
        output_ports:
        - X_WC
        - J_WC

    Ports:
      - ``robot_state`` (nq + nv): the model plant's [q (rad or m); v (rad/s or m/s)], or
        with ``model_instance`` that instance's alone (``plant.get_state_output_port(
        model_instance)``; the plant's other instances stay at their default positions).
      - ``X_WC`` (abstract RigidTransform): pose of ``tcp_frame`` C in the world W, m.
      - ``J_WC`` (6 m): J_WC with V_WC = J_WC v_c, rows [w; v] in W, 6 x m row-major, the
        columns of the m controlled ``joints`` (rad/s and m/s per unit joint velocity; m = nv
        by default).

    The model plant's context is a cache entry of this system's Context (one per Context,
    as Drake's DifferentialInverseKinematicsIntegrator keeps its robot's), set to the
    input's q once per change of ``robot_state``; both outputs come from it, so the second
    output reuses the plant's kinematics. What is read from where: q from ``robot_state``;
    every parameter of the model (link lengths, frames) from ``plant``'s defaults, not from
    any context of a plant in the user's diagram (to change the model, change ``plant``
    before building). A non-finite q gives an all-NaN pose and Jacobian (the controller
    then latches NON_FINITE_STATE) instead of the process abort MultibodyPlant.SetPositions
    would cause.

    Args:
        plant: a finalized MultibodyPlant, the controller's model of the arm.
        tcp_frame: a Frame of ``plant``, the TCP C.
        joints: the controlled 1-DOF joints of ``plant`` (J_WC's columns, in that order);
            None: every velocity of the state read.
        model_instance: the arm's ModelInstanceIndex in ``plant``, whose state alone is read
            (a plant with free bodies, a gripper or another arm); None: the whole plant's
            state (then nq == nv).
    """

    def __init__(self, plant, tcp_frame, joints=None, model_instance=None):
        super().__init__()
        self._plant = plant
        self._frame = tcp_frame
        self._world = plant.world_frame()
        self._origin = np.zeros(3)
        self._selection = selection = JointSelection(plant, joints, "TcpPose", model_instance)
        self._nq = selection.nq
        self._columns = None if selection.every else selection.velocities
        self._m = selection.size
        self._state = self.DeclareVectorInputPort("robot_state", selection.nq + selection.nv)
        self._plant_context = DeclarePlantContextCache(
            self, plant, "the model plant's context at q", {self._state.ticket()},
            self._set_positions)
        self.DeclareAbstractOutputPort(
            "X_WC", lambda: AbstractValue.Make(RigidTransform()), self._calc_pose,
            {self._plant_context.ticket()})
        self.DeclareVectorOutputPort("J_WC", 6 * self._m, self._calc_jacobian,
                                     {self._plant_context.ticket()})

    def _set_positions(self, context, plant_context):
        """Sets the plant context to the input's q, or to NaN if q is not finite (without
        SetPositions, which would abort the process)."""
        q = self._state.Eval(context)[:self._nq]
        finite = bool(np.isfinite(q).all())
        if finite:
            self._selection.set_positions(self._plant, plant_context, q)
        if math.isnan(plant_context.get_time()) == finite:  # time (unused) marks a NaN q
            plant_context.SetTime(0.0 if finite else math.nan)

    def _finite_plant_context(self, context):
        """The model plant's context at q, or None if q is not finite."""
        plant_context = self._plant_context.Eval(context)
        return None if math.isnan(plant_context.get_time()) else plant_context

    def _calc_pose(self, context, output):
        plant_context = self._finite_plant_context(context)
        output.set_value(_NAN_POSE if plant_context is None
                         else self._frame.CalcPoseInWorld(plant_context))

    def _calc_jacobian(self, context, output):
        plant_context = self._finite_plant_context(context)
        if plant_context is None:
            output.SetFromVector(np.full(6 * self._m, np.nan))
            return
        J = self._plant.CalcJacobianSpatialVelocity(
            plant_context, JacobianWrtVariable.kV, self._frame, self._origin, self._world,
            self._world)
        output.SetFromVector((J if self._columns is None else J[:, self._columns]).ravel())
