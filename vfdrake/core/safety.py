"""Safety math for the cooperative controller: limits, walls, caps and fault latching.

Pure numpy (no Drake systems), so that every rule can be tested alone and reused by any
controller. Conventions as everywhere in vfdrake: twists in Drake order ``[w; v]``
(rad/s, m/s) of the TCP C in the world W; positions of C in W (m); wrenches ``[tau; f]``
(N*m, N). Every limiting function fails safe: non-finite input gives a zero command,
so no NaN or inf ever leaves it.

The rules, in the order the controller applies them each tick:

1. Faults: a non-OK ``status`` from the wrench source, or a non-finite, saturated,
   implausibly jumping or (if configured) frozen wrench, or a non-finite target or robot
   state, latch a
   :class:`ControllerFault` with its reason; the command is zero until re-armed (a rising
   edge of the rearm input, status OK: :meth:`SafetyGovernor.rearm_input`).
2. Autonomous correction (the ``k_V e_V`` term of eq. 18): speed capped, and its speed
   rises by at most ``acceleration * period`` per tick (:func:`cap_correction`), so a far
   or mistaken target never makes the robot jump (the paper's Discussion). The cap keeps
   the direction of ``e_V``, so on an ideal kinematic robot the deviation never grows.
3. Cartesian speed and acceleration limits on the whole twist (:func:`limit_twist`).
4. Virtual walls (planes and boxes in W): the TCP's speed toward a wall is at most
   ``distance / time_constant``, falling smoothly (linearly) to zero at the wall, so that
   a TCP moving with the limited velocity never crosses a wall (:class:`WallSet`).
   Walls win over the acceleration limit; with ``wall_slow_zone >= v_max**2 / a_max``
   (validated) the braking a straight approach needs stays within the limit.
5. Joint limits: each joint's acceleration is capped; the joint velocity is scaled as a
   whole (direction preserving, so the TCP stays on its commanded direction) so that no
   joint exceeds its velocity limit and none approaches a position limit faster than
   ``distance / time_constant`` (:func:`joint_velocity_scale`).
6. The final check (:class:`SentCommandCheck`): the joint velocity about to be sent is
   checked again, with the twist it makes, J_WC v, against rules 3-5 (walls, speed caps,
   speed rise, correction cap, joint limits), and moved back toward the previous command
   or toward rest until all hold. The damped least squares near singularities, the frozen
   joints and the acceleration blend change the twist after rules 2-4 shaped it; only
   this check makes the limits hold on what the arm is told to do.
"""

import enum
import math

import numpy as np

from vfdrake.core.status import WrenchStatus


class ControllerFault(enum.IntEnum):
    """Why the controller latched a stop (0: armed). The wrench source's statuses map to
    codes 1-3, 9 and 10 through :data:`STATUS_FAULTS`; :data:`FAULT_REASONS` says each in
    words."""

    OK = 0
    SATURATED = 1  # the source said SATURATED, or the wrench exceeds max_force/max_torque
    NON_FINITE = 2  # the source said NON_FINITE, or NaN or inf in the wrench
    STALE = 3  # the source said STALE, or (if stale_cycles) the wrench froze
    IMPLAUSIBLE_JUMP = 4  # the controller's own check: the wrench jumped
    NON_FINITE_TARGET = 5  # NaN or inf in the target pose X_WT
    NON_FINITE_STATE = 6  # NaN or inf in the robot state [q; v]
    UNKNOWN_STATUS = 7  # the status input carried a code that is not a WrenchStatus
    NON_FINITE_COMMAND = 8  # the computed command was not finite (a bug guard)
    SENSOR_FAULT = 9  # the wrench source said SENSOR_FAULT (the sensor reported a fault)
    RECORDS_LOST = 10  # the wrench source said RECORDS_LOST (too many records lost)


STATUS_FAULTS = {
    WrenchStatus.OK: ControllerFault.OK,
    WrenchStatus.SATURATED: ControllerFault.SATURATED,
    WrenchStatus.NON_FINITE: ControllerFault.NON_FINITE,
    WrenchStatus.STALE: ControllerFault.STALE,
    WrenchStatus.SENSOR_FAULT: ControllerFault.SENSOR_FAULT,
    WrenchStatus.RECORDS_LOST: ControllerFault.RECORDS_LOST,
}
"""The ControllerFault each wrench source's WrenchStatus latches, written out (every member; a
status without an entry would latch UNKNOWN_STATUS)."""

FAULT_REASONS = {
    ControllerFault.OK: "armed, no fault",
    ControllerFault.SATURATED: "the wrench source reported its sensor saturated, or the "
                               "wrench exceeded max_force / max_torque",
    ControllerFault.NON_FINITE: "the wrench source reported a non-finite sample, or the "
                                "wrench was NaN or inf",
    ControllerFault.STALE: "the wrench source reported no new samples, or the wrench stayed "
                           "bit-identical for more than stale_cycles ticks",
    ControllerFault.IMPLAUSIBLE_JUMP: "the wrench changed faster than max_force_rate / "
                                      "max_torque_rate",
    ControllerFault.NON_FINITE_TARGET: "the target pose X_WT was NaN or inf",
    ControllerFault.NON_FINITE_STATE: "the robot state [q; v] was NaN or inf",
    ControllerFault.UNKNOWN_STATUS: "the status input carried a code that is not a "
                                    "WrenchStatus",
    ControllerFault.NON_FINITE_COMMAND: "the computed twist, Jacobian or joint command was "
                                        "not finite",
    ControllerFault.SENSOR_FAULT: "the F/T sensor reported a fault (a non-zero status word)",
    ControllerFault.RECORDS_LOST: "the F/T sensor's records were lost beyond the allowed "
                                  "share of the window",
}
"""A one-line human reason for every ControllerFault (the log line's last part)."""


def latch_message(source, fault, time):
    """The one line logged when ``fault`` latches at ``time`` (s) in ``source`` (a name):
    ``'<source>: fault latched at t = 1.235 s: SATURATED (1): <reason>'``."""
    fault = ControllerFault(fault)
    return (f"{source}: fault latched at t = {time:.3f} s: {fault.name} ({int(fault)}): "
            f"{FAULT_REASONS[fault]}")


# The per-tick math below works on lists of Python floats: for 3- and 6-vectors that is
# several times faster than numpy calls (each ~2-6 us here), and a tick has dozens of them.

def _floats(x):
    """``x`` as a list of Python numbers (a list is passed through as it is)."""
    if type(x) is list:
        return x
    return x.tolist() if isinstance(x, np.ndarray) else [float(value) for value in x]


def _finite(values):
    return all(map(math.isfinite, values))


def _dot3(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _scaled(x, scale):
    return [scale * value for value in x]


def approach_speed_limit(distance, max_speed, time_constant):
    """The fastest allowed approach (>= 0) toward a limit at ``distance``: ramps linearly
    from 0 at the limit to ``max_speed``; 0 at or beyond the limit."""
    return min(max(distance / time_constant, 0.0), max_speed)


def _cap_norm(x, max_norm):
    norm = math.hypot(*x)
    return _scaled(x, max_norm / norm) if norm > max_norm else x


def _step_toward(previous, desired, max_step):
    step = _cap_norm([d - p for d, p in zip(desired, previous)], max_step)
    return [p + d for p, d in zip(previous, step)]


def limit_twist(V_desired, V_previous, params, period):
    """Caps the speed and acceleration of a TCP twist ``[w; v]``.

    Each part (angular, linear) is capped in norm (direction preserving), then moved from
    the previous command by at most ``acceleration * period``. Non-finite input gives zero.

    Args:
        V_desired: the twist asked for, (6,), rad/s and m/s.
        V_previous: the twist commanded at the previous tick, (6,), within the limits.
        params: SafetyParams.
        period: controller period (s).
    """
    return np.array(_limited_twist(_floats(V_desired), _floats(V_previous), params, period))


def _limited_twist(V, previous, params, period):
    """limit_twist on lists of 6 floats, returning one."""
    if not _finite(V + previous):
        return [0.0] * 6
    w = _step_toward(previous[:3], _cap_norm(V[:3], params.max_angular_speed),
                     params.max_angular_acceleration * period)
    v = _step_toward(previous[3:], _cap_norm(V[3:], params.max_linear_speed),
                     params.max_linear_acceleration * period)
    return w + v


def _cap_rising_speed(desired, previous, max_speed, max_rise):
    norm = math.hypot(*desired)
    allowed = min(norm, max_speed, math.hypot(*previous) + max_rise)
    return _scaled(desired, allowed / norm) if norm > allowed else desired


def cap_correction(V_correction, V_previous, params, period):
    """Caps the autonomous correction ``k_V e_V`` (a twist ``[w; v]``).

    Each part keeps its direction (along ``e_V``); its norm is at most the cap and rises
    by at most ``acceleration * period`` per tick above the previous tick's norm. It may
    fall at once (stopping the correction is always safe). Non-finite input gives zero.
    """
    return np.array(_capped_correction(_floats(V_correction), _floats(V_previous), params,
                                       period))


def _capped_correction(V, previous, params, period):
    """cap_correction on lists of 6 floats, returning one."""
    if not _finite(V + previous):
        return [0.0] * 6
    w = _cap_rising_speed(V[:3], previous[:3], params.correction_max_angular_speed,
                          params.correction_max_angular_acceleration * period)
    v = _cap_rising_speed(V[3:], previous[3:], params.correction_max_linear_speed,
                          params.correction_max_linear_acceleration * period)
    return w + v


class WallSet:
    """The walls of a SafetyParams, ready to limit the TCP's linear velocity.

    A wall contributes, at the TCP position p, a unit normal n toward the forbidden side and
    the distance s to it (negative once beyond); the velocity must satisfy
    ``n . v <= approach_speed_limit(s)``. Plane and box-inside walls are half-spaces; a
    box-outside wall uses the distance to the box, whose convexity guarantees that one tick
    of a limited velocity never brings the TCP closer than ``s - period * limit(s) >= 0``.
    The walls act like a c_U that falls to zero along the wall's normal as the TCP nears
    it: the paper's "boundaries along preferred directions" (sec. 4).

    A TCP found beyond a wall (a real arm deflects under the hand's push; a start pose
    inside a forbidden region) is moved back at ``-s / time_constant``, at most
    ``correction_max_linear_speed`` (it is motion the robot makes on its own).
    """

    def __init__(self, params):
        self._planes = []  # (unit normal toward the forbidden side, offset n . point)
        for plane in params.planes:
            n = np.asarray(plane.normal, dtype=float)
            n = n / np.linalg.norm(n)
            self._planes.append((n.tolist(), float(n @ np.asarray(plane.point, dtype=float))))
        for box in (b for b in params.boxes if b.keep == "inside"):
            for axis in range(3):
                self._planes.append((np.eye(3)[axis].tolist(), float(box.upper[axis])))
                self._planes.append(((-np.eye(3)[axis]).tolist(), -float(box.lower[axis])))
        self._obstacles = [(_floats(b.lower), _floats(b.upper))
                           for b in params.boxes if b.keep == "outside"]
        self._max_speed = params.max_linear_speed
        self._retreat_speed = params.correction_max_linear_speed
        self._time_constant = params.wall_slow_zone / params.max_linear_speed

    @property
    def empty(self):
        return not (self._planes or self._obstacles)

    def _constraints(self, p):
        """[(unit normal toward the forbidden side, signed distance)] at p (floats)."""
        constraints = [(n, offset - _dot3(n, p)) for n, offset in self._planes]
        constraints += [_box_outside_normal_and_distance(p, lower, upper)
                        for lower, upper in self._obstacles]
        return constraints

    def constraints(self, p_WC):
        """(normals (m, 3) toward the forbidden sides, signed distances (m,)) as arrays."""
        constraints = self._constraints(_floats(p_WC))
        return (np.array([n for n, _ in constraints]).reshape(-1, 3),
                np.array([s for _, s in constraints]))

    def signed_distances(self, p_WC):
        """Distances (m) from p_WC to each wall; negative means beyond the wall."""
        return self.constraints(p_WC)[1]

    def _limit(self, distance):
        """The largest allowed velocity toward a wall at ``distance`` (negative: move back)."""
        if distance >= 0:
            return approach_speed_limit(distance, self._max_speed, self._time_constant)
        return max(distance / self._time_constant, -self._retreat_speed)

    def limit(self, p_WC, v_WC):
        """Returns the linear velocity of C closest to ``v_WC`` (one clipping pass, then a
        uniform scaling that guarantees no wall is approached faster than allowed); no
        norm increase unless a wall is already crossed. Non-finite input gives zero."""
        p, v = _floats(p_WC), _floats(v_WC)
        if not _finite(p + v):
            return np.zeros(3)
        limits = [(n, self._limit(s)) for n, s in self._constraints(p)]
        for n, limit in limits:
            excess = _dot3(n, v) - limit
            if excess > 0:
                v = [vi - excess * ni for vi, ni in zip(v, n)]
        scale = 1.0
        for n, limit in limits:
            approach = _dot3(n, v)
            if approach > max(limit, 0.0):
                scale = min(scale, max(limit, 0.0) / approach)
        return np.array(_scaled(v, scale))


def _box_outside_normal_and_distance(p, lower, upper):
    """Unit normal from p toward the box and the signed distance (negative inside)."""
    offset = [min(max(pi, lo), hi) - pi for pi, lo, hi in zip(p, lower, upper)]
    distance = math.hypot(*offset)
    if distance > 0:
        return _scaled(offset, 1.0 / distance), distance
    depths = [pi - lo for pi, lo in zip(p, lower)] + [hi - pi for pi, hi in zip(p, upper)]
    face = depths.index(min(depths))  # the nearest face, from inside
    normal = [0.0, 0.0, 0.0]
    normal[face % 3] = 1.0 if face < 3 else -1.0  # deeper into the box from that face
    return normal, -depths[face]


def _largest_linear_step(start, step, bound):
    """The largest t in [0, 1] with ``start + t * step <= bound``, given ``start <= bound``."""
    return (bound - start) / step if start + step > bound else 1.0


def _largest_norm_step(a, d, bound):
    """The largest t in [0, 1] with ``|a + t d| <= bound``, given ``|a| <= bound`` (a, d
    lists of 3 floats)."""
    A = _dot3(d, d)
    reach = [ai + di for ai, di in zip(a, d)]
    if _dot3(reach, reach) <= bound * bound:
        return 1.0
    B, C = _dot3(a, d), _dot3(a, a) - bound * bound  # A t^2 + 2 B t + C = 0, C <= 0
    root = math.sqrt(max(B * B - A * C, 0.0))
    return -C / (B + root) if B > 0.0 else (root - B) / A


_PROJECTION_SWEEPS = 20  # Hildreth sweeps for several walls (one wall: exact in one)


class SentCommandCheck:
    """The final check of the joint velocity a controller sends, against every limit.

    At the TCP position p, with J = J_WC (rows [w; v]) and q the joint positions, the joint
    velocity v passes when

    - every wall i (normal n_i toward the forbidden side, signed distance s_i):
      ``n_i . (J v)_v <= max(limit(s_i), 0)``, the wall rule of :class:`WallSet` (behind a
      wall: no motion deeper, 0);
    - each part k of the twist (angular, linear): ``|(J v)_k| <= min(max_speed_k,
      |V_prev,k| + max_acceleration_k * period, max(|G_k| + correction_max_speed_k,
      |V_prev,k|))``: the speed cap, the speed rising by at most the acceleration cap per
      tick, and no faster than the hand's guidance G plus the correction's cap unless
      slowing down from a faster previous twist V_prev;
    - every joint: ``|v_i| <= v_max_i`` and no approach to a position limit faster than
      ``distance / joint_limit_time_constant`` (:func:`joint_velocity_scale`).

    Every bound is >= 0, so v = 0 always passes and each constraint holds on a segment
    from any passing point. A v that breaks a wall rule is first projected onto the rules
    (least squares in joint space; behind a wall the rule is negative, so it moves back):
    the motion along the wall is kept. A v that still fails is replaced by the farthest
    point toward it on the segment from the previous command, if that one still passes
    (so the joint acceleration cap is kept), else on the segment from rest (a harder
    brake, the safe side).

    The walls are checked on the straight step ``period * J v``; the path of a real (or
    ideal kinematic) arm bends away from it over the tick. With ``drift``, where the TCP
    is minus where the previous tick's twist pointed, the part of that bend toward a wall
    is taken off its rule for this tick, so that sliding along a wall does not sink into
    it tick after tick (docs/safety.md has the measurements).

    Args:
        params: SafetyParams.
        period: controller period (s).
        walls: the WallSet of ``params``.
        q_lower, q_upper: where the joints must stop (lists of floats, +-inf allowed).
        v_max: joint speed limits (list of floats, inf allowed).
    """

    def __init__(self, params, period, walls, q_lower, q_upper, v_max):
        self._walls = walls
        self._parts = ((slice(0, 3), params.max_angular_speed,
                        params.max_angular_acceleration * period,
                        params.correction_max_angular_speed),
                       (slice(3, 6), params.max_linear_speed,
                        params.max_linear_acceleration * period,
                        params.correction_max_linear_speed))
        self._joint_limits = list(zip(q_lower, q_upper, v_max))
        self._time_constant = params.joint_limit_time_constant
        self._period = period

    def speed_bounds(self, V_previous: list, V_guidance: list | None) -> list:
        """The bounds on |(J v)_w| and |(J v)_v| (rad/s, m/s); without V_guidance the
        correction's part is not bounded."""
        bounds = []
        for part, max_speed, rise, correction in self._parts:
            previous = math.hypot(*V_previous[part])
            bound = min(max_speed, previous + rise)
            if V_guidance is not None:
                bound = min(bound, max(math.hypot(*V_guidance[part]) + correction, previous))
            bounds.append(bound)
        return bounds

    def joint_bounds(self, q: list) -> list:
        """Per joint (largest v_i, largest -v_i), both >= 0."""
        bounds = []
        for q_i, (lower, upper, limit) in zip(q, self._joint_limits):
            bounds.append((min(limit, max(upper - q_i, 0.0) / self._time_constant),
                           min(limit, max(q_i - lower, 0.0) / self._time_constant)))
        return bounds

    def wall_rules(self, p_WC, drift=None) -> list:
        """[(n, the wall rule: the largest n . v, negative behind the wall: move back)] at
        p_WC (floats); none without walls. ``drift`` (m, 3 floats): how far the last tick
        ended from where its twist pointed (p - p_before - period V_before); the part of it
        toward a wall, expected again this tick, is taken off that wall's rule."""
        if self._walls.empty:
            return []
        walls, period = self._walls, self._period
        rules = [(n, walls._limit(s)) for n, s in walls._constraints(p_WC)]
        if drift is None:
            return rules
        return [(n, rule - max(_dot3(n, drift), 0.0) / period) for n, rule in rules]

    @staticmethod
    def _project_onto_walls(v, J_WC, rules, sweeps=_PROJECTION_SWEEPS):
        """The v closest to ``v`` (least squares in joint space) with every wall rule
        ``n . (J v)_v <= rule`` (the negative rule behind a wall included), by Hildreth's
        dual coordinate ascent: exact for one wall, within rounding after a few sweeps for
        the 2-3 faces of a corner. Keeps the motion along the walls that the hand asked
        for; what it leaves unmet, the check after it catches."""
        rows = (np.array([n for n, _ in rules]) @ J_WC[3:]).tolist()  # n^T J_v, one a row
        squares = [sum(a * a for a in row) for row in rows]
        x, multipliers = list(v), [0.0] * len(rows)
        for _ in range(sweeps if len(rows) > 1 else 1):
            for i, (row, square, (_, rule)) in enumerate(zip(rows, squares, rules)):
                if square == 0.0:
                    continue
                excess = sum(a * xi for a, xi in zip(row, x)) - rule
                step = max(-multipliers[i], excess / square)
                if step != 0.0:
                    multipliers[i] += step
                    x = [xi - step * a for xi, a in zip(x, row)]
        return x

    @staticmethod
    def _passes(v, u, speeds, joints, walls):
        """Whether v (with twist u = J v) satisfies every bound."""
        if math.hypot(*u[:3]) > speeds[0] or math.hypot(*u[3:]) > speeds[1]:
            return False
        if any(v_i > high or -v_i > low for v_i, (high, low) in zip(v, joints)):
            return False
        linear = u[3:]
        return all(_dot3(n, linear) <= bound for n, bound in walls)

    @staticmethod
    def _largest_step(start, step, u_start, u_step, speeds, joints, walls):
        """The largest t in [0, 1] with start + t step passing, given start passes."""
        t = min(_largest_norm_step(u_start[:3], u_step[:3], speeds[0]),
                _largest_norm_step(u_start[3:], u_step[3:], speeds[1]))
        for v_i, d_i, (high, low) in zip(start, step, joints):
            t = min(t, _largest_linear_step(v_i, d_i, high), _largest_linear_step(-v_i, -d_i, low))
        for n, bound in walls:
            t = min(t, _largest_linear_step(_dot3(n, u_start[3:]), _dot3(n, u_step[3:]), bound))
        return max(t, 0.0)

    def admissible(self, v: list, previous: list, V_previous: list, V_guidance: list | None,
                   q: list, J_WC, p_WC, drift: list | None = None) -> list:
        """v if it passes, else its projection onto the wall rules if that passes, else the
        farthest passing point toward it from ``previous`` (the previous joint command, if
        it passes now) or from rest (lists of floats; J_WC a (6, n) array; p_WC the TCP
        position, needed with walls; drift as above, or None)."""
        return self.checked(v, previous, V_previous, V_guidance, q, J_WC, p_WC, drift)[0]

    def checked(self, v, previous, V_previous, V_guidance, q, J_WC, p_WC, drift=None):
        """admissible, returning (v, the twist J_WC v it makes) as lists of floats."""
        speeds = self.speed_bounds(V_previous, V_guidance)
        joints = self.joint_bounds(q)
        rules = self.wall_rules(p_WC, drift)
        walls = [(n, max(rule, 0.0)) for n, rule in rules]
        u = (J_WC @ v).tolist()
        if any(_dot3(n, u[3:]) > rule for n, rule in rules):
            v = self._project_onto_walls(v, J_WC, rules)
            u = (J_WC @ v).tolist()
        if self._passes(v, u, speeds, joints, walls):
            return v, u
        start, u_start = [0.0] * len(v), [0.0] * 6
        u_previous = (J_WC @ previous).tolist()
        if self._passes(previous, u_previous, speeds, joints, walls):
            start, u_start = previous, u_previous
        step = [now - before for now, before in zip(v, start)]
        u_step = [a - b for a, b in zip(u, u_start)]
        t = self._largest_step(start, step, u_start, u_step, speeds, joints, walls)
        return ([s + t * d for s, d in zip(start, step)],
                [s + t * d for s, d in zip(u_start, u_step)])


def joint_velocity_scale(v, q, q_lower, q_upper, v_max, time_constant):
    """The factor in [0, 1] that scales the joint velocity ``v`` as a whole (direction
    preserving) so that every ``|v_i| <= v_max_i`` and no joint approaches its position
    limit faster than ``distance / time_constant``. Non-finite v or q gives 0; infinite
    limits are fine.
    """
    v, q = _floats(v), _floats(q)
    if not _finite(v + q):
        return 0.0
    scale = 1.0
    for vi, qi, lower, upper, limit in zip(v, q, _floats(q_lower), _floats(q_upper),
                                           _floats(v_max)):
        distance = upper - qi if vi > 0 else qi - lower
        allowed = min(limit, max(distance, 0.0) / time_constant)
        if abs(vi) > allowed:
            scale = min(scale, allowed / abs(vi))
    return scale


def wrench_fault(wrench, previous_wrench, repeats, params, period):
    """The fault a measured wrench ``[tau; f]`` shows, or ControllerFault.OK.

    Args:
        wrench: this tick's wrench (6,), N*m and N.
        previous_wrench: last tick's wrench (6,), or None at the first tick.
        repeats: for how many ticks before this one the wrench has been bit-identical.
        params: SafetyParams.
        period: controller period (s).
    """
    wrench = _floats(wrench)
    if not _finite(wrench):
        return ControllerFault.NON_FINITE
    if math.hypot(*wrench[3:]) > params.max_force or math.hypot(*wrench[:3]) > params.max_torque:
        return ControllerFault.SATURATED
    if params.stale_cycles and repeats > params.stale_cycles:
        return ControllerFault.STALE
    if previous_wrench is not None:
        change = [now - before for now, before in zip(wrench, _floats(previous_wrench))]
        if (math.hypot(*change[3:]) > params.max_force_rate * period
                or math.hypot(*change[:3]) > params.max_torque_rate * period):
            return ControllerFault.IMPLAUSIBLE_JUMP
    return ControllerFault.OK


_FAULTS = tuple(ControllerFault)  # by code (ControllerFault(code) costs ~0.5 us a tick)
_STATUS_FAULTS = {float(status): fault for status, fault in STATUS_FAULTS.items()}
_STATUS_OK = float(WrenchStatus.OK)


def status_fault(status):
    """The ControllerFault for a wrench source's ``status`` value (a float holding a code), by
    :data:`STATUS_FAULTS`; UNKNOWN_STATUS for any other value (NaN, fractional, unknown)."""
    return _STATUS_FAULTS.get(float(status), ControllerFault.UNKNOWN_STATUS)


class SafetyGovernor:
    """The per-tick safety rules of a controller, with their memory in one float array (or
    list of floats: the methods work on either, a list in place costs less per tick).

    The memory (``memory_size`` floats; a Drake system keeps it as discrete state) holds
    the latched fault, the previous commanded twist, the previous autonomous correction,
    the previous wrench, how many ticks it has repeated, the previous ``rearm`` input level
    and the previous joint velocity. Each tick: :meth:`rearm_input`, :meth:`detect`, then
    (only if it returned OK) :meth:`limit_twist` and :meth:`limit_joint_velocity`.

    Re-arming is edge-triggered: only a rising edge of the rearm input re-arms, once, and
    only a latched fault, with the status OK; it never clears the wrench checks' history,
    so the jump and stale checks keep running while the input is held.

    Args:
        params: SafetyParams.
        period: controller period (s).
        q_lower, q_upper: where joints must stop (rad or m; +-inf allowed): the position
            limits, less any margin the caller keeps.
        v_max: joint velocity limits (rad/s or m/s; inf allowed).
    """

    _FAULT, _V, _CORRECTION, _WRENCH, _REPEATS, _HAS_WRENCH, _REARM, _P, _HAS_P, _JOINTS = (
        0, 1, 7, 13, 19, 20, 21, 22, 25, 26)

    def __init__(self, params, period, q_lower, q_upper, v_max):
        params.check_period(period)
        self.params, self.period = params, period
        self._q_lower, self._q_upper = _floats(q_lower), _floats(q_upper)
        self._v_max = [abs(limit) for limit in _floats(v_max)]
        self.memory_size = self._JOINTS + len(self._v_max)
        self.walls = WallSet(params)
        self.final_check = SentCommandCheck(params, period, self.walls, self._q_lower,
                                            self._q_upper, self._v_max)

    def initial_memory(self):
        """The memory of an armed governor at rest: ``memory_size`` zeros."""
        return np.zeros(self.memory_size)

    @classmethod
    def memory_groups(cls, nv):
        """Sizes of the memory's parts, in order: fault, twist (the commanded V_WC),
        history (correction, wrench, repeats, rearm input level), joint velocity command."""
        return (1, 6, cls._JOINTS - cls._CORRECTION, nv)

    @classmethod
    def fault(cls, memory):
        return ControllerFault(int(memory[cls._FAULT]))

    @classmethod
    def is_latched(cls, memory):
        return memory[cls._FAULT] != 0.0

    @classmethod
    def rearm(cls, memory):
        """Clears the latched fault and the command's history (zero while latched): motion
        ramps up from rest. The wrench checks' history (previous wrench, repeats) is kept,
        so a wrench still frozen or jumping latches again at once."""
        memory[cls._FAULT] = 0.0
        cls._clear_command(memory)

    @classmethod
    def _clear_command(cls, memory):
        """Zeroes the command's history (twist, correction, joint velocity)."""
        memory[cls._V:cls._WRENCH] = [0.0] * (cls._WRENCH - cls._V)
        memory[cls._JOINTS:] = [0.0] * (len(memory) - cls._JOINTS)
        memory[cls._HAS_P] = 0.0

    def rearm_input(self, memory, level, status):
        """Takes this tick's ``rearm`` input ``level`` (a float) and F/T ``status``: re-arms
        (:meth:`rearm`) on a rising edge only (``level > 0.5`` now, not at the previous
        tick), and only if a fault is latched and ``status`` is OK. Holding the input high
        does nothing more; an edge while the status is not OK is spent (release and press
        again). Returns whether it re-armed."""
        high = level > 0.5
        rising = high and memory[self._REARM] == 0.0
        memory[self._REARM] = 1.0 if high else 0.0
        if rising and status == _STATUS_OK and memory[self._FAULT] != 0.0:
            self.rearm(memory)
            return True
        return False

    def _latch(self, memory, fault):
        latched = int(memory[self._FAULT])  # (a numpy float compared with an IntEnum is slow)
        if latched == 0:
            latched = int(fault)
            memory[self._FAULT] = float(latched)
        if latched != 0:  # stopped: nothing to ramp down from
            self._clear_command(memory)
        return _FAULTS[latched]

    def detect(self, memory, status, wrench, pose_error, robot_state):
        """Checks this tick's inputs (F/T status, wrench [tau; f] or None for unchecked, the
        pose error [rad; m] whose finiteness stands for the target's, and the robot state),
        updates the wrench history and latches any fault. Returns the latched fault (OK:
        go on)."""
        fault = status_fault(status)
        if wrench is not None:
            fault = self._check_wrench(memory, _floats(wrench), fault)
        if fault == ControllerFault.OK and not _finite(_floats(robot_state)):
            fault = ControllerFault.NON_FINITE_STATE
        if fault == ControllerFault.OK and not _finite(_floats(pose_error)):
            fault = ControllerFault.NON_FINITE_TARGET
        return self._latch(memory, fault)

    def _check_wrench(self, memory, wrench, fault):
        """``fault`` if not OK, else the wrench's; remembers the wrench if finite."""
        has_previous = memory[self._HAS_WRENCH] > 0
        previous = _floats(memory[self._WRENCH:self._REPEATS])
        repeats = memory[self._REPEATS] + 1 if has_previous and wrench == previous else 0
        if fault == ControllerFault.OK:
            fault = wrench_fault(wrench, previous if has_previous else None, repeats,
                                 self.params, self.period)
        if _finite(wrench):
            memory[self._WRENCH:self._REPEATS] = wrench
            memory[self._REPEATS] = repeats
            memory[self._HAS_WRENCH] = 1.0
        return fault

    def limit_twist(self, memory, p_WC, V_guidance, V_correction):
        """The twist of C to command: the correction capped (:func:`cap_correction`), the
        sum speed/acceleration limited (:func:`limit_twist`), then the walls."""
        return np.array(self.limit_twist_floats(memory, p_WC, _floats(V_guidance),
                                                _floats(V_correction)))

    def limit_twist_floats(self, memory, p_WC, V_guidance: list, V_correction: list) -> list:
        """limit_twist with the twists (and the result) lists of 6 floats."""
        correction = _capped_correction(
            V_correction, _floats(memory[self._CORRECTION:self._WRENCH]), self.params,
            self.period)
        V = _limited_twist([g + c for g, c in zip(V_guidance, correction)],
                           _floats(memory[self._V:self._CORRECTION]), self.params, self.period)
        if not self.walls.empty:
            V[3:] = self.walls.limit(p_WC, V[3:]).tolist()
        memory[self._CORRECTION:self._WRENCH] = correction
        return V

    def limit_joint_velocity(self, memory, v, q, J_WC):
        """The joint velocity stage alone: moved from the previous command by at most
        ``max_joint_acceleration * period`` per joint (along the segment between them),
        then scaled as a whole into the joint limits (:func:`joint_velocity_scale`).
        Stores it and the twist ``J_WC v`` it makes. A non-finite v latches
        NON_FINITE_COMMAND and gives zero. (:meth:`command` also re-checks the result
        against every limit on the twist it makes.)"""
        return np.array(self.limit_joint_velocity_floats(memory, _floats(v), _floats(q), J_WC))

    def limit_joint_velocity_floats(self, memory, v: list, q: list, J_WC) -> list:
        """limit_joint_velocity with v, q (and the result) lists of floats."""
        v = self._joint_stage(memory, v, q)
        self._store_command(memory, v, (J_WC @ v).tolist())
        return v

    def _joint_stage(self, memory, v, q):
        if not _finite(v):
            self._latch(memory, ControllerFault.NON_FINITE_COMMAND)
            return [0.0] * len(v)
        previous = _floats(memory[self._JOINTS:])
        change = [now - before for now, before in zip(v, previous)]
        step = max(map(abs, change), default=0.0)
        max_step = self.params.max_joint_acceleration * self.period
        if step > max_step:
            v = [before + (max_step / step) * delta for before, delta in zip(previous, change)]
        scale = joint_velocity_scale(v, q, self._q_lower, self._q_upper, self._v_max,
                                     self.params.joint_limit_time_constant)
        return _scaled(v, scale)

    def _store_command(self, memory, v, V):
        """Remembers the joint command v and the twist V = J_WC v it makes (lists)."""
        memory[self._JOINTS:] = v
        memory[self._V:self._CORRECTION] = V

    def command(self, memory, p_WC, V_guidance, V_correction, q, J_WC, solve):
        """The joint velocity to send this tick, every limit holding on it (numpy in and out;
        ``solve(V)`` maps a twist (list of 6 floats) to joint velocities). See
        :meth:`command_floats`."""
        return np.array(self.command_floats(
            memory, None if p_WC is None else _floats(p_WC), _floats(V_guidance),
            _floats(V_correction), _floats(q), J_WC, lambda V: _floats(solve(V))))

    def command_floats(self, memory, p_WC, V_guidance: list, V_correction: list, q: list,
                       J_WC, solve) -> list:
        """The whole tick after :meth:`detect` returned OK: :meth:`limit_twist_floats`,
        ``solve`` (twist, a list of 6 floats -> joint velocities, a list), the joint stage
        (:meth:`limit_joint_velocity`), then the final check (:class:`SentCommandCheck`):
        the result is moved back toward the previous command, or scaled toward rest, until
        the twist it makes, ``J_WC v``, respects the walls at ``p_WC``, the speed caps and
        the speed-rise limits, and the joints their limits. Stores it and ``J_WC v``."""
        previous = _floats(memory[self._JOINTS:])
        V_previous = _floats(memory[self._V:self._CORRECTION])
        drift = None
        if p_WC is not None:
            p_WC = _floats(p_WC)
            if memory[self._HAS_P] != 0.0:
                drift = [now - (before + self.period * speed) for now, before, speed in
                         zip(p_WC, memory[self._P:self._HAS_P], V_previous[3:])]
            memory[self._P:self._HAS_P] = p_WC
            memory[self._HAS_P] = 1.0
        V = self.limit_twist_floats(memory, p_WC, V_guidance, V_correction)
        v = self._joint_stage(memory, solve(V), q)
        if memory[self._FAULT] != 0.0:  # a non-finite solution latched: v is zero
            self._store_command(memory, v, [0.0] * 6)
            return v
        v, V = self.final_check.checked(v, previous, V_previous, V_guidance, q, J_WC, p_WC,
                                        drift)
        self._store_command(memory, v, V)
        return v
