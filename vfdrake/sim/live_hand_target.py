"""LiveHandTarget: a hand target that follows a commanded pose at bounded speed (a user's)."""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.systems.framework import LeafSystem

from vfdrake.core.checks import require, require_period, require_positive, require_vector
from vfdrake.core.spatial import cross3

DEFAULT_MAX_LINEAR_SPEED = 0.1
"""m/s: how fast the live target moves toward a commanded position (a calm hand)."""
DEFAULT_MAX_ANGULAR_SPEED = 1.0
"""rad/s: how fast it turns toward a commanded orientation."""


class LiveHandTarget(LeafSystem):
    """The hand target H of an interactive session, for SimulatedSurgeon's X_WH and V_WH.

    The command (input ``offset``) is a rigid motion of H from its start pose X_WH0, as
    ``[roll, pitch, yaw; x, y, z]``: a turn ``R = R(roll, pitch, yaw)`` (Drake's
    RollPitchYaw, about W's axes) about the point P, then a translation ``p = [x, y, z]``
    (in W): ``R_WH = R R_WH0``, ``p_WH = p_WP + p + R (p_WH0 - p_WP)``. With P the TCP's
    start point, turning the hand turns the tool about its tip, as a surgeon pivots it;
    P moves with the translation. Every ``period`` the target moves straight toward
    the command, by at most ``max_linear_speed * period`` in position and
    ``max_angular_speed * period`` in the (roll, pitch, yaw) norm, so a jump in the command
    (a slider dragged, a reset) becomes a motion a hand could make. The hand's own
    impedance (SimulatedSurgeon) stays between this target and the handle.

    .. pydrake_system::

        name: LiveHandTarget
        input_ports:
        - offset (optional)
        output_ports:
        - X_WH
        - V_WH
        - offset

    Input ports:
        offset: 6, the commanded [roll, pitch, yaw (rad); x, y, z (m)] relative to X_WH0,
            in W. Unconnected: zero (hold the start pose); not finite: stay where it is.

    Output ports:
        X_WH: abstract RigidTransform, the target's pose in W (m).
        V_WH: 6, its twist [w (rad/s); v (m/s)] in W (v of H's origin) over the last period
            (discrete state).
        offset: 6, where the target is, in the command's form (discrete state).

    Args:
        X_WH0: RigidTransform, the start pose (PA10Station.X_WH0: the grasp at q0).
        period: s, the update period (the hand's, HandParams.period, shares its instants).
        p_WP: the point P the hand turns about at the start, in W (m), a 3-vector; None:
            H's own origin.
        max_linear_speed: m/s, > 0.
        max_angular_speed: rad/s, > 0.
    """

    def __init__(self, X_WH0: RigidTransform, period: float, p_WP=None,
                 max_linear_speed: float = DEFAULT_MAX_LINEAR_SPEED,
                 max_angular_speed: float = DEFAULT_MAX_ANGULAR_SPEED):
        super().__init__()
        require(isinstance(X_WH0, RigidTransform), "LiveHandTarget.X_WH0", "a RigidTransform",
                X_WH0)
        require_period("LiveHandTarget.period", period)
        require_positive("LiveHandTarget.max_linear_speed", max_linear_speed)
        require_positive("LiveHandTarget.max_angular_speed", max_angular_speed)
        self._R_WH0 = X_WH0.rotation()
        self._p_WP = (X_WH0.translation() if p_WP is None
                      else require_vector("LiveHandTarget.p_WP", p_WP, 3, unit="m"))
        self._p_PH0 = X_WH0.translation() - self._p_WP
        self._period = float(period)
        self._max_steps = (max_angular_speed * period, max_linear_speed * period)
        self._command = self.DeclareVectorInputPort("offset", 6)
        self._offset = self.DeclareDiscreteState(6)
        self._twist = self.DeclareDiscreteState(6)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareAbstractOutputPort(
            "X_WH", lambda: AbstractValue.Make(RigidTransform()), self._calc_X_WH,
            prerequisites_of_calc={self.discrete_state_ticket(self._offset)})
        self.DeclareStateOutputPort("V_WH", self._twist)
        self.DeclareStateOutputPort("offset", self._offset)

    def pose(self, offset) -> RigidTransform:
        """X_WH at ``offset`` ([roll, pitch, yaw (rad); x, y, z (m)] from X_WH0, in W)."""
        R = RotationMatrix(RollPitchYaw(offset[:3]))
        return RigidTransform(R @ self._R_WH0, self._p_WP + offset[3:] + R @ self._p_PH0)

    def _update(self, context, discrete_state):
        offset = context.get_discrete_state(self._offset).value()
        command = (np.asarray(self._command.Eval(context), dtype=float)
                   if self._command.HasValue(context) else np.zeros(6))
        step = command - offset if np.all(np.isfinite(command)) else np.zeros(6)
        for block, max_step in zip((slice(0, 3), slice(3, 6)), self._max_steps):
            length = np.linalg.norm(step[block])
            if length > max_step:
                step[block] *= max_step / length
        new = offset + step
        rpy = RollPitchYaw(new[:3])
        w_WH = rpy.CalcAngularVelocityInParentFromRpyDt(step[:3] / self._period)
        p_PH = RotationMatrix(rpy) @ self._p_PH0  # H's origin from P (P moved by new[3:])
        discrete_state.set_value(self._offset, new)
        discrete_state.set_value(self._twist, np.concatenate(
            [w_WH, step[3:] / self._period + cross3(w_WH, p_PH)]))

    def _calc_X_WH(self, context, output):
        output.set_value(self.pose(context.get_discrete_state(self._offset).value()))
