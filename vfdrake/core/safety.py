"""Safety math for the cooperative controller: limits, walls, caps and fault latching.

Pure numpy (no Drake systems), so that every rule can be tested alone and reused by any
controller. Conventions as everywhere in vfdrake: twists in Drake order ``[w; v]``
(rad/s, m/s) of the TCP C in the world W; positions of C in W (m); wrenches ``[tau; f]``
(N*m, N). Every limiting function fails safe: non-finite input gives a zero command,
so no NaN or inf ever leaves it.

The rules, in the order the controller applies them each tick:

1. Faults: a non-OK ``status`` from the F/T chain, or a non-finite, saturated, stale or
   implausibly jumping wrench, or a non-finite target or robot state, latch a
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
"""

import enum
import math

import numpy as np

from vfdrake.core.status import WrenchStatus


class ControllerFault(enum.IntEnum):
    """Why the controller latched a stop (0: armed). The F/T chain's statuses map to codes
    1-4, 9 and 10 through :data:`STATUS_FAULTS`; :data:`FAULT_REASONS` says each in words."""

    OK = 0
    SATURATED = 1  # the F/T chain said SATURATED, or the wrench exceeds max_force/max_torque
    NON_FINITE = 2  # the F/T chain said NON_FINITE, or NaN or inf in the wrench
    STALE = 3  # the F/T chain said STALE, or the wrench bit-identical for too long
    IMPLAUSIBLE_JUMP = 4  # the F/T chain said IMPLAUSIBLE_JUMP, or the wrench jumped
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
    WrenchStatus.IMPLAUSIBLE_JUMP: ControllerFault.IMPLAUSIBLE_JUMP,
    WrenchStatus.SENSOR_FAULT: ControllerFault.SENSOR_FAULT,
    WrenchStatus.RECORDS_LOST: ControllerFault.RECORDS_LOST,
}
"""The ControllerFault each F/T chain WrenchStatus latches, written out (every member; a
status without an entry would latch UNKNOWN_STATUS)."""

FAULT_REASONS = {
    ControllerFault.OK: "armed, no fault",
    ControllerFault.SATURATED: "the F/T chain reported its sensor saturated, or the wrench "
                               "exceeded max_force / max_torque",
    ControllerFault.NON_FINITE: "the F/T chain reported a non-finite sample, or the wrench "
                                "was NaN or inf",
    ControllerFault.STALE: "the F/T chain reported no new samples, or the wrench stayed "
                           "bit-identical for more than stale_cycles ticks",
    ControllerFault.IMPLAUSIBLE_JUMP: "the F/T chain reported an implausible jump, or the "
                                      "wrench changed faster than max_force_rate / "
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
    """The ControllerFault for an F/T chain ``status`` value (a float holding a code), by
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

    _FAULT, _V, _CORRECTION, _WRENCH, _REPEATS, _HAS_WRENCH, _REARM, _JOINTS = (
        0, 1, 7, 13, 19, 20, 21, 22)

    def __init__(self, params, period, q_lower, q_upper, v_max):
        params.check_period(period)
        self.params, self.period = params, period
        self._q_lower, self._q_upper = _floats(q_lower), _floats(q_upper)
        self._v_max = [abs(limit) for limit in _floats(v_max)]
        self.memory_size = self._JOINTS + len(self._v_max)
        self.walls = WallSet(params)

    def initial_memory(self):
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
        """The joint velocity to command: moved from the previous one by at most
        ``max_joint_acceleration * period`` per joint (along the segment between them),
        then scaled as a whole into the joint limits (:func:`joint_velocity_scale`).
        Stores it and the twist ``J_WC v`` it makes. A non-finite v latches
        NON_FINITE_COMMAND and gives zero."""
        return np.array(self.limit_joint_velocity_floats(memory, _floats(v), _floats(q), J_WC))

    def limit_joint_velocity_floats(self, memory, v: list, q: list, J_WC) -> list:
        """limit_joint_velocity with v, q (and the result) lists of floats."""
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
        v = _scaled(v, scale)
        memory[self._JOINTS:] = v
        memory[self._V:self._CORRECTION] = (J_WC @ v).tolist()
        return v
