"""DifferentialIK: the controller's last stage, holding the joint velocity command."""

import math

import numpy as np
from pydrake.systems.framework import EventStatus, LeafSystem

from vfdrake.params import DifferentialIKParams
from vfdrake.status import WrenchStatus
from vfdrake.velocity_solver import JointVelocitySolver

# WrenchStatus codes as floats: reading an IntEnum member costs microseconds per tick.
_OK = float(WrenchStatus.OK)
_NON_FINITE = float(WrenchStatus.NON_FINITE)


class DifferentialIK(LeafSystem):
    """Commanded TCP twist to joint velocities, once per controller tick, with limits and a
    latched stop on bad sensor status.

    @system
    name: DifferentialIK
    input_ports:
    - V_WC_desired
    - J_WC
    - robot_state
    - status
    - rearm
    output_ports:
    - v_command
    - fault
    @endsystem

    Ports:
      - ``V_WC_desired`` (6): twist of C in W, [w (rad/s); v (m/s)].
      - ``J_WC`` (6 nv): Jacobian of C in W, 6 x nv row-major (from TcpPose).
      - ``robot_state`` (nq + nv): the model plant's [q; v]; q for the joint limits.
      - ``status`` (1): WrenchStatus code of the measured wrench; unconnected means OK.
      - ``rearm`` (1): > 0.5 at a tick while status is OK clears a latched fault; may stay
        unconnected.
      - ``v_command`` (nv): joint velocities, rad/s (m/s for prismatic joints); discrete
        state, so it changes only at ticks and is held in between.
      - ``fault`` (1): the latched reason as a WrenchStatus code (0 = OK, armed).

    At each tick: a status other than OK, or a non-finite twist, Jacobian or solution (latched
    as NON_FINITE), latches ``fault`` and commands zero until re-armed. Otherwise the command
    is JointVelocitySolver's (vfdrake.velocity_solver): damped least squares whose damping
    rises only near singularities, joints frozen rather than pushed further into a position
    limit, and direction-preserving scaling to the velocity limits. This is the one stage
    where limits live; a safety layer can add its own caps here.

    Args:
        plant: the finalized model MultibodyPlant (nq == nv >= 6); its position and
            velocity limits are used.
        params: DifferentialIKParams (None: the defaults).
        period: s, the controller tick (0.005: 200 Hz).
    """

    def __init__(self, plant, params=None, period=0.005):
        super().__init__()
        params = DifferentialIKParams() if params is None else params
        nv = plant.num_velocities()
        if plant.num_positions() != nv:
            raise ValueError(f"DifferentialIK.plant: expected nq == nv (revolute or prismatic "
                             f"joints only), got nq={plant.num_positions()}, nv={nv}")
        if not (isinstance(period, (int, float)) and np.isfinite(period) and period > 0):
            raise ValueError(f"DifferentialIK.period: expected a number > 0 s, got {period!r}")
        self._nq = nv
        self._solver = JointVelocitySolver(
            plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits(),
            plant.GetVelocityUpperLimits(), params, period)
        self._V = self.DeclareVectorInputPort("V_WC_desired", 6)
        self._J = self.DeclareVectorInputPort("J_WC", 6 * nv)
        self._state = self.DeclareVectorInputPort("robot_state", self._nq + nv)
        self._status = self.DeclareVectorInputPort("status", 1)
        self._rearm = self.DeclareVectorInputPort("rearm", 1)
        self._zero_command = np.zeros(nv)
        self._v_command = self.DeclareDiscreteState(nv)
        self._fault = self.DeclareDiscreteState(1)
        self.DeclareStateOutputPort("v_command", self._v_command)
        self.DeclareStateOutputPort("fault", self._fault)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)

    def _optional(self, port, context, default):
        return port.Eval(context)[0] if port.HasValue(context) else default

    def _latched_fault(self, context):
        """The fault after this tick's status and re-arm request."""
        fault = context.get_discrete_state(self._fault).GetAtIndex(0)
        status = self._optional(self._status, context, _OK)
        if not math.isfinite(status):
            status = _NON_FINITE
        if status == _OK and self._optional(self._rearm, context, 0.0) > 0.5:
            fault = _OK
        return status if fault == _OK else fault

    def _command(self, context):
        """The joint velocities for a healthy tick, or None if anything is non-finite."""
        V = self._V.Eval(context)
        J = self._J.Eval(context).reshape(6, -1)
        if not (math.isfinite(V @ V) and math.isfinite(np.einsum("ij,ij", J, J))):
            return None  # (a sum of squares is finite exactly when every entry is, or huge)
        v = self._solver.solve(J, V, self._state.Eval(context)[:self._nq])
        return v if math.isfinite(v @ v) else None

    def _update(self, context, discrete_state):
        fault = self._latched_fault(context)
        v = self._command(context) if fault == _OK else None
        if v is None:
            v = self._zero_command
            fault = _NON_FINITE if fault == _OK else fault
        discrete_state.get_mutable_vector(self._v_command).SetFromVector(v)
        discrete_state.get_mutable_vector(self._fault).SetAtIndex(0, fault)
        return EventStatus.Succeeded()
