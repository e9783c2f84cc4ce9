"""TcpPose: forward kinematics of the controller's model plant, X_WC and J_WC."""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import LeafSystem

from vfdrake.systems.controller.joint_selection import JointSelection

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

    The system owns a context of the model plant; both outputs come from it, set to the
    input's q once per change of q (compared by value), so the second output reuses the
    plant's kinematics. A non-finite q gives an all-NaN pose and Jacobian (the controller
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
        self._plant_context = plant.CreateDefaultContext()
        self._q_set = None  # the bytes of the q the plant context holds
        self._world = plant.world_frame()
        self._origin = np.zeros(3)
        self._selection = selection = JointSelection(plant, joints, "TcpPose", model_instance)
        self._nq = selection.nq
        self._columns = None if selection.every else selection.velocities
        self._m = selection.size
        self._state = self.DeclareVectorInputPort("robot_state", selection.nq + selection.nv)
        self.DeclareAbstractOutputPort(
            "X_WC", lambda: AbstractValue.Make(RigidTransform()), self._calc_pose,
            {self._state.ticket()})
        self.DeclareVectorOutputPort("J_WC", 6 * self._m, self._calc_jacobian,
                                     {self._state.ticket()})

    def _set_positions(self, context):
        """Sets the plant context to the input's q; False if q is not finite."""
        q = self._state.Eval(context)[:self._nq]
        key = q.tobytes()
        if key != self._q_set:
            if not np.isfinite(q).all():  # MultibodyPlant would abort the process
                return False
            self._selection.set_positions(self._plant, self._plant_context, q)
            self._q_set = key
        return True

    def _calc_pose(self, context, output):
        output.set_value(self._frame.CalcPoseInWorld(self._plant_context)
                         if self._set_positions(context) else _NAN_POSE)

    def _calc_jacobian(self, context, output):
        if not self._set_positions(context):
            output.SetFromVector(np.full(6 * self._m, np.nan))
            return
        J = self._plant.CalcJacobianSpatialVelocity(
            self._plant_context, JacobianWrtVariable.kV, self._frame, self._origin, self._world,
            self._world)
        output.SetFromVector((J if self._columns is None else J[:, self._columns]).ravel())
