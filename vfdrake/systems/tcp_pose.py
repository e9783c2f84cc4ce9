"""TcpPose: forward kinematics of the controller's model plant, X_WC and J_WC."""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import LeafSystem


class TcpPose(LeafSystem):
    """The TCP pose and its spatial-velocity Jacobian from the robot state.

    @system
    name: TcpPose
    input_ports:
    - robot_state
    output_ports:
    - X_WC
    - J_WC
    @endsystem

    Ports:
      - ``robot_state`` (nq + nv): the model plant's [q (rad or m); v (rad/s or m/s)].
      - ``X_WC`` (abstract RigidTransform): pose of ``tcp_frame`` C in the world W, m.
      - ``J_WC`` (6 nv): J_WC with V_WC = J_WC v, rows [w; v] in W, 6 x nv row-major
        (rad/s and m/s per unit joint velocity).

    The system owns a context of the model plant; both outputs share its kinematics cache.

    Args:
        plant: a finalized MultibodyPlant, the controller's model of the arm.
        tcp_frame: a Frame of ``plant``, the TCP C.
    """

    def __init__(self, plant, tcp_frame):
        super().__init__()
        self._plant = plant
        self._frame = tcp_frame
        self._plant_context = plant.CreateDefaultContext()
        self._q = None
        nq = plant.num_positions()
        self._nq = nq
        self._state = self.DeclareVectorInputPort("robot_state", nq + plant.num_velocities())
        self.DeclareAbstractOutputPort(
            "X_WC", lambda: AbstractValue.Make(RigidTransform()), self._calc_pose,
            {self._state.ticket()})
        self.DeclareVectorOutputPort(
            "J_WC", 6 * plant.num_velocities(), self._calc_jacobian, {self._state.ticket()})

    def _kinematics_context(self, context):
        """The model plant's context at the input's q (positions set only when they change)."""
        q = self._state.Eval(context)[:self._nq]
        if self._q is None or not np.array_equal(q, self._q):
            self._plant.SetPositions(self._plant_context, q)
            self._q = q.copy()
        return self._plant_context

    def _calc_pose(self, context, output):
        output.set_value(self._frame.CalcPoseInWorld(self._kinematics_context(context)))

    def _calc_jacobian(self, context, output):
        plant_context = self._kinematics_context(context)
        world = self._plant.world_frame()
        J_WC = self._plant.CalcJacobianSpatialVelocity(
            plant_context, JacobianWrtVariable.kV, self._frame, np.zeros(3), world, world)
        output.SetFromVector(J_WC.ravel())
