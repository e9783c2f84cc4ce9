"""DifferentialIK: the controller's last stage, where every limit and fault check lives."""

import logging
import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import EventStatus, LeafSystem

from vfdrake.config import CONTROLLER_PERIOD, DifferentialIKParams, SafetyParams, validated
from vfdrake.core.checks import require_period
from vfdrake.core.safety import ControllerFault, SafetyGovernor, latch_message
from vfdrake.core.status import WrenchStatus
from vfdrake.core.velocity_solver import JointVelocitySolver
from vfdrake.systems.controller.joint_selection import JointSelection

# WrenchStatus codes as floats: reading an IntEnum member costs microseconds per tick.
_OK = float(WrenchStatus.OK)
_ARMED = float(ControllerFault.OK)
_ZEROS6 = np.zeros(6)  # no correction; the pose error when it is not checked
# Drake's Python logger: pydrake routes its C++ spdlog messages to it too.
_LOGGER = logging.getLogger("drake")


class DifferentialIK(LeafSystem):
    """Commanded TCP twist to joint velocities, once per controller tick, with the safety
    rules of vfdrake.core.safety (caps, walls, limits) and a latched stop on any fault.

    .. pydrake_system::

        name: DifferentialIK
        input_ports:
        - V_WC_command
        - J_WC
        - robot_state
        - status (optional)
        - rearm (optional)
        - V_WC_correction (optional)
        - X_WC (optional)
        - wrench (optional)
        - e (optional)
        output_ports:
        - v_command
        - fault
        - V_WC_limited

    Ports (twists and wrenches at C in W, Drake order, rotation first):
      - ``V_WC_command`` (6): the compensator's twist of C in W, [w (rad/s); v (m/s)].
      - ``J_WC`` (6 m): Jacobian of C in W, 6 x m row-major, the columns of the m
        controlled ``joints`` (from TcpPose with the same joints).
      - ``robot_state`` (nq + nv): the model plant's [q; v], or with ``model_instance``
        that instance's alone; the controlled joints' q for the joint limits (the whole
        state is checked for NaN).
      - ``status`` (1): WrenchStatus code of the measured wrench (the wrench source's
        ``status`` output). Required: an unconnected status stops the first tick with a
        ValueError naming the port, unless the system was built with
        ``unchecked_status=True`` (then it counts as OK; the station never does this).
      - ``rearm`` (1): edge-triggered: a rising edge (> 0.5 at a tick, not at the one
        before) while status is OK clears a latched fault, once; holding it high changes
        nothing (every check keeps running). May stay unconnected.
      - ``V_WC_correction`` (6): the part of V_WC_command that is the autonomous correction
        k_V e_V [rad/s; m/s], capped separately; unconnected means none.
      - ``X_WC`` (abstract RigidTransform): TCP pose in W, m; needed only with walls (then
        each tick's position also gives the last tick's drift, see SentCommandCheck).
      - ``wrench`` (6): [tau (N*m); f (N)] the hand applies at C, in W, checked for NaN,
        saturation, staleness and jumps; unconnected means not checked.
      - ``e`` (6): pose error [rad; m]; a non-finite value means a non-finite target;
        unconnected means not checked.
      - ``v_command`` (m): the controlled joints' velocities, rad/s (m/s for prismatic
        joints), in the order of ``joints``; discrete state, so it changes only at ticks and
        is held in between.
      - ``fault`` (1): the latched reason, a vfdrake.core.safety.ControllerFault code (0 = OK,
        armed; 1-4 are the WrenchStatus codes).
      - ``V_WC_limited`` (6): the twist of C the command makes, J_WC v_command [rad/s; m/s].

    At each tick: SafetyGovernor.detect latches a bad status, a non-finite, saturated,
    stale or jumping wrench, a non-finite target or robot state, and commands zero until
    re-armed (the re-armed command ramps up from rest). Otherwise: the correction is capped,
    the twist speed/acceleration limited and the walls applied (SafetyGovernor.limit_twist);
    JointVelocitySolver (vfdrake.core.velocity_solver) maps it to joints: damped least squares
    near singularities, joints frozen rather than pushed into a position limit, scaling to
    the velocity limits; then the joint acceleration is capped and the whole command slowed
    smoothly near position limits (SafetyGovernor.limit_joint_velocity); last, the final
    check (vfdrake.core.safety.SentCommandCheck) makes every limit hold on the twist the
    command makes, J_WC v: walls, speed caps and rise, the correction's cap, joint limits,
    whichever stage last changed v (SafetyGovernor.command_floats). A non-finite twist,
    Jacobian or solution latches NON_FINITE_COMMAND.

    When a fault latches, one WARNING line goes to Drake's logger (``logging.getLogger(
    "drake")``) with the system's path, the time, the code and its reason
    (vfdrake.core.safety.latch_message); none while armed or while it stays latched.

    Args:
        plant: the finalized model MultibodyPlant (nq == nv, or of ``model_instance``);
            the controlled joints' position and velocity limits are used.
        params: DifferentialIKParams (None: the defaults).
        period: s, the controller tick (0.005: 200 Hz).
        safety: SafetyParams (None: the defaults).
        joints: the controlled 1-DOF joints of ``plant``, at least six, in the order of
            ``v_command``; None: every velocity of the state read (then nv >= 6).
        model_instance: the arm's ModelInstanceIndex, whose state alone ``robot_state``
            carries; None: the whole plant's state.
        unchecked_status: run without a ``status`` input (it then counts as OK): for a
            wrench source that reports no status (a fixed test input); False (default)
            makes an unconnected status an error.
    """

    def __init__(self, plant, params: DifferentialIKParams | None = None,
                 period: float = CONTROLLER_PERIOD, safety: SafetyParams | None = None,
                 joints=None, model_instance=None, unchecked_status: bool = False):
        super().__init__()
        self._unchecked_status = bool(unchecked_status)
        params = validated(DifferentialIKParams() if params is None else params,
                           DifferentialIKParams, "DifferentialIK.params")
        safety = validated(SafetyParams() if safety is None else safety, SafetyParams,
                           "DifferentialIK.safety")
        require_period("DifferentialIK.period", period)
        selection = JointSelection(plant, joints, "DifferentialIK", model_instance)
        self._nq = selection.nq
        self._q_indices = None if selection.every else selection.state_positions.tolist()
        q_lower = plant.GetPositionLowerLimits()[selection.positions]
        q_upper = plant.GetPositionUpperLimits()[selection.positions]
        v_upper = plant.GetVelocityUpperLimits()[selection.velocities]
        v_limit = params.velocity_limit_scale * v_upper
        self._solver = JointVelocitySolver(q_lower, q_upper, v_upper, params, period)
        margin = params.joint_limit_margin  # slow down to rest where the solver would freeze
        self._governor = SafetyGovernor(safety, period, q_lower + margin, q_upper - margin,
                                        v_limit)
        self._V = self.DeclareVectorInputPort("V_WC_command", 6)
        self._J = self.DeclareVectorInputPort("J_WC", 6 * selection.size)
        self._state = self.DeclareVectorInputPort("robot_state", selection.nq + selection.nv)
        self._status = self.DeclareVectorInputPort("status", 1)
        self._rearm = self.DeclareVectorInputPort("rearm", 1)
        self._correction = self.DeclareVectorInputPort("V_WC_correction", 6)
        self._X_WC = self.DeclareAbstractInputPort("X_WC", AbstractValue.Make(RigidTransform()))
        self._wrench = self.DeclareVectorInputPort("wrench", 6)
        self._e = self.DeclareVectorInputPort("e", 6)
        # The governor's memory, split so that its outputs are state output ports:
        # [fault | twist | history | v_command] (see SafetyGovernor).
        sizes = SafetyGovernor.memory_groups(selection.size)
        self._fault, self._V_limited, self._history, self._v_command = (
            self.DeclareDiscreteState(size) for size in sizes)
        self._groups = (self._fault, self._V_limited, self._history, self._v_command)
        ends = np.cumsum(sizes).tolist()
        self._parts = [slice(end - size, end) for size, end in zip(sizes, ends)]
        self.DeclareStateOutputPort("v_command", self._v_command)
        self.DeclareStateOutputPort("fault", self._fault)
        self.DeclareStateOutputPort("V_WC_limited", self._V_limited)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self._priming = False  # True only inside Prime: no latch is logged

    def Prime(self, context) -> None:
        """Computes the next tick's update on ``context`` ahead of time, into Drake's cache
        (``EvalUniquePeriodicDiscreteUpdate``, which evaluates the whole controller upstream):
        the context's state is not changed and no latch is logged. A real-time loop calls it
        shortly before a tick so that the tick finds this system's (and its inputs') code
        and data in the CPU's caches (vfdrake.hardware.realtime, ``prime_lead``)."""
        self._priming = True
        try:
            self.EvalUniquePeriodicDiscreteUpdate(context)
        finally:
            self._priming = False

    def _optional(self, port, context, default):
        return port.Eval(context) if port.HasValue(context) else default

    def _memory(self, context):
        """The governor's memory as a list of floats (list indexing costs less than numpy's)."""
        discrete = context.get_discrete_state()
        memory = []
        for group in self._groups:
            memory += discrete.value(group).tolist()
        return memory

    def _store(self, memory, discrete_state):
        memory = np.array(memory)  # (set_value converts an array faster than a list)
        for group, part in zip(self._groups, self._parts):
            discrete_state.set_value(group, memory[part])

    def _wall_position(self, context):
        if self._governor.walls.empty:
            return None
        if not self._X_WC.HasValue(context):
            raise ValueError(f"{self.get_name()}: walls need the X_WC input connected")
        return self._X_WC.Eval(context).translation()

    def _command(self, context, memory, q):
        """Limits this tick's twist and solves for the joint velocity (q: a list of floats),
        updating memory."""
        V = self._V.Eval(context)
        correction = self._optional(self._correction, context, _ZEROS6)
        J_entries = self._J.Eval(context)
        J = J_entries.reshape(6, -1)
        # (a sum of squares is finite exactly when every entry is, or huge)
        if not (math.isfinite(V @ V) and math.isfinite(correction @ correction)
                and math.isfinite(J_entries @ J_entries)):
            return self._governor.limit_joint_velocity_floats(memory, [math.nan] * len(q), q, J)
        correction = correction.tolist()
        return self._governor.command_floats(
            memory, self._wall_position(context), [v - c for v, c in zip(V.tolist(), correction)],
            correction, q, J, lambda V_safe: self._solver.solve_floats(J, V_safe, q))

    def _status_value(self, context):
        if self._status.HasValue(context):
            return self._status.Eval(context)[0]
        if self._unchecked_status:
            return _OK
        raise ValueError(
            f"{self._path()}: input port 'status' is not connected: connect the wrench "
            "source's status output (a WrenchStatus code), or build with "
            "unchecked_status=True to run without one")

    def _path(self):
        """The system's path without the root ("controller::diff_ik"), or its class name."""
        names = self.GetSystemPathname().split("::")[1:]  # "::root::controller::diff_ik"
        if names and names[0] == "_":  # an unnamed root diagram
            names = names[1:]
        return "::".join(name for name in names if name) or type(self).__name__

    def _log_latch(self, context, memory):
        _LOGGER.warning(latch_message(self._path(), SafetyGovernor.fault(memory),
                                      context.get_time()))

    def _update(self, context, discrete_state):
        memory = self._memory(context)
        status = self._status_value(context)
        self._governor.rearm_input(memory, self._optional(self._rearm, context, (0.0,))[0],
                                   status)
        was_latched = SafetyGovernor.is_latched(memory)
        x = self._state.Eval(context)
        # With a non-finite state the errors are not even computed (TcpPose gives NaN).
        e = _ZEROS6
        if math.isfinite(x @ x):
            e = self._optional(self._e, context, _ZEROS6)
        wrench = self._optional(self._wrench, context, None)
        x = x.tolist()
        if self._governor.detect(memory, status, wrench, e, x) == _ARMED:
            self._command(context, memory, x[:self._nq] if self._q_indices is None
                          else [x[i] for i in self._q_indices])
        if not (was_latched or self._priming) and SafetyGovernor.is_latched(memory):
            self._log_latch(context, memory)
        self._store(memory, discrete_state)
        return EventStatus.Succeeded()
