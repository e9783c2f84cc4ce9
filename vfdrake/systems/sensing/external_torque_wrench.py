"""The TCP wrench from an arm's own external-torque estimate (the iiwa's and the Panda's
``torque_external``), for an arm without a wrist sensor on hardware."""

import math

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame, JacobianWrtVariable
from pydrake.systems.framework import LeafSystem

from vfdrake.config import validated
from vfdrake.config.observer import ExternalWrenchObserverParams
from vfdrake.core.checks import require_number
from vfdrake.core.spatial import deadband
from vfdrake.core.status import WrenchStatus
from vfdrake.core.wrench_estimation import wrench_from_joint_torque


class ExternalTorqueWrench(LeafSystem):
    """The hand's wrench at C in W from the arm's external joint torque, each tick:
    ``F = (J J^T + lambda^2 I)^-1 J tau_ext`` (J = J_WC at the measured q, damped near
    singularities as ExternalWrenchObserver's), with the same continuous deadbands: the
    controller takes it as the F/T chain's. The arm's driver has done the observer's work
    (its estimate removes its own dynamics); only the mapping to C is left.

    Status: NON_FINITE when the state or the torque is not finite (the wrench is then
    zero), else OK. Outputs are discrete state, changed at ticks.

    .. pydrake_system::

        name: ExternalTorqueWrench
        input_ports:
        - robot_state
        - torque_external
        output_ports:
        - wrench
        - status

    Ports:
        robot_state (2n): the measured [q; v], rad, rad/s.
        torque_external (n): the external torque on each joint (the generalized force the
            environment applies), N*m.
        wrench (6): [tau; f] of the hand at C, in W, N*m and N.
        status (1): WrenchStatus code as a float.
    """

    def __init__(self, plant: MultibodyPlant, tcp_frame: Frame,
                 params: ExternalWrenchObserverParams | None = None,
                 period: float = 0.005, offset: float = 0.0):
        """
        Args:
            plant: finalized MultibodyPlant model of the arm (nq == nv == n).
            tcp_frame: its TCP frame C.
            params: ExternalWrenchObserverParams: its deadbands and damping rule.
            period: the tick, s (the controller's).
            offset: s, the ticks' phase in [0, period) (0: with the controller's).
        """
        super().__init__()
        if not plant.is_finalized() or plant.num_positions() != plant.num_velocities():
            raise ValueError("plant: expected a finalized MultibodyPlant with nq == nv")
        self._params = validated(ExternalWrenchObserverParams() if params is None else params,
                                 ExternalWrenchObserverParams, "ExternalTorqueWrench.params")
        self._plant, self._frame_C = plant, tcp_frame
        self._plant_context = plant.CreateDefaultContext()
        n = self._n = plant.num_positions()
        self._state = self.DeclareVectorInputPort("robot_state", 2 * n)
        self._torque = self.DeclareVectorInputPort("torque_external", n)
        self._wrench = self.DeclareDiscreteState(6)
        self._status = self.DeclareDiscreteState(1)
        self.DeclareStateOutputPort("wrench", self._wrench)
        self.DeclareStateOutputPort("status", self._status)
        require_number("ExternalTorqueWrench.offset", offset, 0.0, period, "s",
                       open_high=True)
        self.DeclarePeriodicDiscreteUpdateEvent(period, offset, self._tick)

    def _tick(self, context, discrete_state):
        x, tau = self._state.Eval(context), self._torque.Eval(context)
        if not math.isfinite(x.sum() + tau.sum()):
            status, wrench = WrenchStatus.NON_FINITE, np.zeros(6)
        else:
            status, wrench = WrenchStatus.OK, self.CalcWrench(x[:self._n], tau)
        discrete_state.get_mutable_vector(self._wrench).SetFromVector(wrench)
        discrete_state.get_mutable_vector(self._status).SetAtIndex(0, float(status))

    def CalcWrench(self, q: np.ndarray, tau_ext: np.ndarray) -> np.ndarray:
        """The wrench [tau; f] at C in W (deadbands applied) whose joint torques best match
        ``tau_ext`` (n) at positions ``q``."""
        p = self._params
        self._plant.SetPositions(self._plant_context, q)
        world = self._plant.world_frame()
        J = self._plant.CalcJacobianSpatialVelocity(
            self._plant_context, JacobianWrtVariable.kV, self._frame_C, np.zeros(3), world,
            world)
        F = wrench_from_joint_torque(J, tau_ext, p.singular_value_threshold, p.max_damping)
        return np.concatenate([deadband(F[:3], p.deadband_torque),
                               deadband(F[3:], p.deadband_force)])
