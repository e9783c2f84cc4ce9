"""Twist to joint velocities: damped least squares with joint position and velocity limits.

Pure numpy; DifferentialIK (vfdrake.systems.controller.diff_ik) wraps it as the controller's
last stage.
"""

import math

import numpy as np


def damping_squared(smallest_singular_value: float, threshold: float,
                    max_damping: float) -> float:
    """lambda^2 = max_damping^2 (1 - (s_min / threshold)^2) below the threshold, else 0
    (Maciejewski & Klein's rule): the damping of a damped least-squares solve."""
    ratio = smallest_singular_value / threshold
    return 0.0 if ratio >= 1.0 else max_damping ** 2 * (1.0 - ratio * ratio)


class JointVelocitySolver:
    """``v`` with ``J v ~= V``, limited so the arm never runs into its limits.

    1. Damped least squares ``v = J^T (J J^T + lambda^2 I)^-1 V``, with ``lambda^2 =
       max_damping^2 (1 - (s_min / singular_value_threshold)^2)`` when J's smallest singular
       value s_min is below the threshold, else 0: the exact least-norm solution away from
       singularities, bounded near them (Maciejewski & Klein's rule). One eigen-decomposition
       of J J^T gives both s_min and the solve.
    2. A joint within ``joint_limit_margin`` of a position limit whose solution moves it
       further toward that limit is frozen (its Jacobian column removed) and step 1 repeats,
       so the other joints carry the motion when they can.
    3. Direction-preserving scaling: all of v is scaled by one factor s <= 1 so that every
       joint stays within ``velocity_limit_scale`` times its velocity limit and reaches no
       position limit before the next tick (``|v_i| period <= distance to the limit``).

    Args:
        q_lower, q_upper: (n,) joint position limits (may be infinite).
        v_limit: (n,) joint speed limits > 0 (may be infinite).
        params: DifferentialIKParams.
        period: s, how long each command is held.
    """

    def __init__(self, q_lower, q_upper, v_limit, params, period):
        speed_limits = params.velocity_limit_scale * np.asarray(v_limit, dtype=float)
        # Per joint (lower, upper, speed limit) as floats: with n <= ~7 joints, a Python loop
        # over floats costs less than a chain of small numpy calls.
        self._joint_limits = list(zip(np.asarray(q_lower, dtype=float).tolist(),
                                      np.asarray(q_upper, dtype=float).tolist(),
                                      speed_limits.tolist()))
        self._params = params
        self._period = period
        self._undamped_trace = params.singular_value_threshold ** -2

    def damping_squared(self, smallest_singular_value):
        """lambda^2 of step 1 (0 away from singularities; ``damping_squared``)."""
        return damping_squared(smallest_singular_value, self._params.singular_value_threshold,
                               self._params.max_damping)

    def _damped_least_squares(self, J, V):
        JJt = J @ J.T
        # The common case first: sum_i 1 / s_i^2 = trace((J J^T)^-1) >= 1 / s_min^2, so a trace
        # at most 1 / threshold^2 proves s_min >= threshold (no damping) with one inverse.
        try:
            inverse = np.linalg.inv(JJt)
            if 0.0 < sum(inverse.diagonal().tolist()) <= self._undamped_trace:
                return J.T @ (inverse @ V)
        except np.linalg.LinAlgError:
            pass  # singular: the eigen-decomposition below decides
        eigenvalues, E = np.linalg.eigh(JJt)  # J J^T = E diag(s_i^2) E^T
        denominators = eigenvalues + self.damping_squared(math.sqrt(max(eigenvalues[0], 0.0)))
        if denominators[0] <= 0.0:
            return np.zeros(J.shape[1])  # singular and undamped: no safe answer, stand still
        return J.T @ (E @ ((E.T @ V) / denominators))

    def _pushing_into_limit(self, v, q):
        """Indices of joints inside the margin of a limit that v moves further into it
        (v, q lists of floats)."""
        margin = self._params.joint_limit_margin
        return [i for i, (v_i, q_i, (lower, upper, _)) in enumerate(
                    zip(v, q, self._joint_limits))
                if (v_i > 0.0 and q_i >= upper - margin) or (v_i < 0.0 and q_i <= lower + margin)]

    def _limit_scale(self, v, q):
        """The largest s in [0, 1] with s v inside the speed and position bounds (v, q lists
        of floats)."""
        scale = 1.0
        for v_i, q_i, (lower, upper, speed_limit) in zip(v, q, self._joint_limits):
            speed = abs(v_i)
            if speed == 0.0:
                continue
            distance = (upper - q_i) if v_i > 0.0 else (q_i - lower)
            room = max(min(speed_limit, distance / self._period), 0.0)
            scale = min(scale, room / speed)
        return scale

    def solve(self, J, V, q):
        """Joint velocities (n,) for the twist V (6,) with Jacobian J (6, n) at positions q."""
        return np.array(self.solve_floats(J, V, np.asarray(q, dtype=float).tolist()))

    def solve_floats(self, J, V, q):
        """solve with q (and the result) a list of n floats, J (6, n) and V (6,) arrays."""
        v = self._damped_least_squares(J, V).tolist()
        pushing = self._pushing_into_limit(v, q)
        active = np.ones(J.shape[1]) if pushing else None
        while pushing:
            active[pushing] = 0.0
            v = (self._damped_least_squares(J * active, V) * active).tolist()
            pushing = self._pushing_into_limit(v, q)
        scale = self._limit_scale(v, q)
        return [scale * v_i for v_i in v]
