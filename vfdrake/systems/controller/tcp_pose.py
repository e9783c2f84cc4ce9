"""TcpPose: forward kinematics of the controller's model plant, X_WC and J_WC."""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import LeafSystem, ValueProducer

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
      - ``robot_state`` (nq + nv): the model plant's [q (rad or m); v (rad/s or m/s)].
      - ``X_WC`` (abstract RigidTransform): pose of ``tcp_frame`` C in the world W, m.
      - ``J_WC`` (6 nv): J_WC with V_WC = J_WC v, rows [w; v] in W, 6 x nv row-major
        (rad/s and m/s per unit joint velocity).

    The system owns a context of the model plant; both outputs come from one cached
    kinematics evaluation per change of robot_state. A non-finite q gives an all-NaN pose
    and Jacobian (the controller then latches NON_FINITE_STATE) instead of the process
    abort MultibodyPlant.SetPositions would cause.

    Args:
        plant: a finalized MultibodyPlant, the controller's model of the arm.
        tcp_frame: a Frame of ``plant``, the TCP C.
    """

    def __init__(self, plant, tcp_frame):
        super().__init__()
        self._plant = plant
        self._frame = tcp_frame
        self._plant_context = plant.CreateDefaultContext()
        self._world = plant.world_frame()
        self._origin = np.zeros(3)
        self._nq = plant.num_positions()
        self._nv = plant.num_velocities()
        self._state = self.DeclareVectorInputPort(
            "robot_state", self._nq + plant.num_velocities())
        self._kinematics = self.DeclareCacheEntry(
            "X_WC and J_WC", ValueProducer(
                allocate=AbstractValue.Make((RigidTransform(), np.zeros(0))).Clone,
                calc=self._calc_kinematics), {self._state.ticket()})
        self.DeclareAbstractOutputPort(
            "X_WC", lambda: AbstractValue.Make(RigidTransform()),
            lambda context, output: output.set_value(self._kinematics.Eval(context)[0]),
            {self._kinematics.ticket()})
        self.DeclareVectorOutputPort(
            "J_WC", 6 * plant.num_velocities(),
            lambda context, output: output.SetFromVector(self._kinematics.Eval(context)[1]),
            {self._kinematics.ticket()})

    def _calc_kinematics(self, context, abstract_value):
        q = self._state.Eval(context)[:self._nq]
        if not np.isfinite(q).all():  # MultibodyPlant would abort the process
            abstract_value.set_value((_NAN_POSE, np.full(6 * self._nv, np.nan)))
            return
        self._plant.SetPositions(self._plant_context, q)
        J_WC = self._plant.CalcJacobianSpatialVelocity(
            self._plant_context, JacobianWrtVariable.kV, self._frame, self._origin, self._world,
            self._world)
        abstract_value.set_value((self._frame.CalcPoseInWorld(self._plant_context), J_WC.ravel()))
