"""The TCP wrench from joint torques, for arms with joint torque sensing and no wrist sensor."""

import math

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame, JacobianWrtVariable, ModelInstanceIndex
from pydrake.systems.framework import Context, LeafSystem

from vfdrake.config import validated
from vfdrake.config.observer import ExternalWrenchObserverParams
from vfdrake.core.spatial import deadband
from vfdrake.core.status import WrenchStatus
from vfdrake.core.wrench_estimation import (
    filter_coefficient,
    filter_step,
    momentum_torque,
    wrench_from_joint_torque,
)
from vfdrake.robots.arm import require_frame_of
from vfdrake.systems.controller.joint_selection import JointSelection
from vfdrake.systems.plant_context_cache import DeclarePlantContextCache

# The memory group (written by the sample event only): the last sample, the residual and
# cumulative counters (read by the output event, which keeps its own copy of what it saw,
# and after it how many output updates in a row saw no new inputs while the arm moved).
_SAMPLES, _SATURATED, _NON_FINITE, _FRESH = 0, 1, 2, 3
_COUNTERS = 4
_STALE_UPDATES = _COUNTERS  # in the seen group
# Joint motion per sample (rad or m) below which a repeated state is an arm at rest.
_STILL_STEP = 1e-9


class ExternalWrenchObserver(LeafSystem):
    """The hand's wrench at the TCP C, in W, from measured joint torques: a generalised-
    momentum observer, then the pseudo-inverse of J_WC^T (``vfdrake.core.wrench_estimation``
    has the maths and the references).

    Every ``period`` (the model plant's step, ``plant.time_step()``, by default) the residual
    r, the external joint torque filtered with time constant 1 / ``gain``, takes one step of
    ``r' = K_O (tau_ext - r)`` with ``tau_ext = M_k (v_{k+1} - v_k) / h - tau - (tau_g - C v)_k
    + D v_{k+1}``: the mass matrix, gravity, Coriolis and joint damping from the model plant,
    tau the measured torques (``B tau_measured``). No joint acceleration is differentiated:
    the momentum's increment is integrated. Every ``output_period`` (the controller's 200 Hz
    by default) the wrench ``F = (J J^T + lambda^2 I)^-1 J r`` at C in W (J = J_WC at the
    current q, damped near singularities), with the continuous deadbands, and the status are
    written to the outputs, which are discrete state (they hold between updates, as
    FTPreprocessor's): the controller takes them exactly as the F/T chain's.

    What the estimate counts as the hand's push: every external force on the arm the model
    does not know, mapped to C. A push elsewhere on the arm (or a joint-limit or contact
    force) appears as a wrench at C; for an arm with more than 6 joints the part of it in
    J_WC^T's null space is dropped. The estimate starts at zero: a push already acting at
    the first sample appears within a few 1 / ``gain``, as any later one.

    Why not the quasi-static estimate F = J^+T (-tau_g - tau): it reads every torque the arm
    needs to accelerate itself (M v' + C v) as a push. In the admittance loop the push moves
    the arm, the arm's acceleration torques read as a further push, and the servo's torque
    transients at each controller tick (a new velocity command every 5 ms) appear as wrench
    steps: the loop oscillates and the controller rightly latches its IMPLAUSIBLE_JUMP (the guide
    "Arms without a wrist sensor", has the measured run). The momentum observer removes
    those torques with the model's M, C and tau_g.

    Status (vfdrake.core.status.WrenchStatus, precedence NON_FINITE > SATURATED > STALE): a
    non-finite state or torque sample since the last output update; a measured torque at
    ``saturation_fraction`` of its effort limit since then; ``stale_cycles`` output updates
    in a row without a sample bringing new inputs while the arm moves (robot_state and
    torque_measured bit-identical to the sample before although the reported velocity is
    large enough to move a joint by more than 1e-9 rad (or m) in one sample: the robot's
    feed froze; an arm at rest, or a discrete plant settled at a fixed point whose velocity
    is too small to change q, may repeat its state, as a simulated one holding still does).
    While not OK the wrench output is zero; a non-finite sample restarts the observer's
    sampling (the residual is kept).

    .. pydrake_system::

        name: ExternalWrenchObserver
        input_ports:
        - robot_state
        - torque_measured
        output_ports:
        - wrench
        - status

    Ports:
        robot_state (nq + nv): the model plant's [q; v], rad, m, rad/s, m/s; with
            ``model_instance`` that instance's alone (``plant.get_state_output_port(
            model_instance)``).
        torque_measured (nu): each actuator's torque (N*m, or N for a prismatic joint) over
            the last plant step, in actuator order (of ``model_instance``'s actuators if
            given): in simulation the plant's ``get_net_actuation_output_port()`` (or
            ``(model_instance)``: what the drive applied, friction modelled as actuation
            included: what a link-side joint torque sensor reads).
        wrench (6): [tau; f] the hand applies to the tool, about C, expressed in W, N*m, N.
        status (1): WrenchStatus code as a float.
    """

    def __init__(self, plant: MultibodyPlant, tcp_frame: Frame,
                 params: ExternalWrenchObserverParams | None = None,
                 model_instance: ModelInstanceIndex | None = None):
        """
        Args:
            plant: finalized MultibodyPlant model of the robot (nq == nv, or any plant with
                ``model_instance``; kept for its dynamics and kinematics; the simulated
                plant itself is fine).
            tcp_frame: the plant's TCP frame C.
            params: ExternalWrenchObserverParams (None: the defaults).
            model_instance: the arm's ModelInstanceIndex: the observer then reads that
                instance's state and actuators alone and uses the instance's block of the
                mass matrix and bias (the other instances at their default state, as if
                welded: exact for an arm fixed to the world); None: the whole plant.
        """
        super().__init__()
        selection = _check_model(plant, tcp_frame, model_instance)
        n = selection.nv
        self._params = p = validated(
            ExternalWrenchObserverParams() if params is None else params,
            ExternalWrenchObserverParams, "ExternalWrenchObserver.params")
        self._plant, self._frame_C, self._n = plant, tcp_frame, n
        self._instance = model_instance
        self._v_of = None if selection.every else selection.velocities  # into the plant's v
        actuators = _actuator_indices(plant, model_instance)
        B = plant.MakeActuationMatrix()[selection.velocities][:, actuators]
        self._B = None if np.array_equal(B, np.eye(n)) else B  # None: tau is B tau
        self._torque_limits = p.saturation_fraction * plant.GetEffortUpperLimits()[actuators]
        self._damping = _joint_damping(plant)[selection.velocities]
        self._period = _sample_period(plant, p)
        self._coefficient = filter_coefficient(p.gain, self._period)
        self._slices = _memory_layout(n, len(actuators))

        self._state = self.DeclareVectorInputPort("robot_state", 2 * n)
        self._torque = self.DeclareVectorInputPort("torque_measured", len(actuators))
        self._plant_context = DeclarePlantContextCache(
            self, plant, "the model plant's context at [q; v]", {self._state.ticket()},
            self._set_state)
        self._memory = self.DeclareDiscreteState(self._slices["end"])
        self._wrench = self.DeclareDiscreteState(6)
        self._status = self.DeclareDiscreteState(1)
        self._seen = self.DeclareDiscreteState(_COUNTERS + 1)
        self.DeclareStateOutputPort("wrench", self._wrench)
        self.DeclareStateOutputPort("status", self._status)
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._sample)
        self.DeclarePeriodicDiscreteUpdateEvent(p.output_period, 0.0, self._publish)

    def _set_state(self, context, plant_context):
        """The model's [q; v] from ``robot_state``, when finite (the events read no
        dynamics otherwise; MultibodyPlant would abort on a NaN)."""
        x = self._state.Eval(context)
        if not math.isfinite(x.sum()):
            return
        if self._instance is None:
            self._plant.SetPositionsAndVelocities(plant_context, x)
        else:
            self._plant.SetPositionsAndVelocities(plant_context, self._instance, x)

    def _sample(self, context, discrete_state):
        """One step of the momentum observer (writes the memory group only)."""
        memory = discrete_state.get_mutable_vector(self._memory).get_mutable_value()
        s, n = self._slices, self._n
        x, tau = self._state.Eval(context), self._torque.Eval(context)
        counters = memory[s["counters"]]  # a view: written through
        if not math.isfinite(x.sum() + tau.sum()):  # a NaN or inf anywhere (one test)
            counters[_NON_FINITE] += 1
            counters[_SAMPLES] = 0  # restart from the next finite sample
            return
        if np.any(np.abs(tau) >= self._torque_limits):
            counters[_SATURATED] += 1
        inputs = memory[s["inputs"]]  # a view: written through
        frozen = (counters[_SAMPLES] > 0 and np.array_equal(inputs[:2 * n], x)
                  and np.array_equal(inputs[2 * n:], tau))
        # A moving arm's q changes every sample; an arm at rest (or settled to a velocity
        # too small to move q by one ulp, as a discrete plant's fixed point) may repeat it.
        if not frozen or np.max(np.abs(x[n:])) * self._period <= _STILL_STEP:
            counters[_FRESH] += 1
        inputs[:2 * n], inputs[2 * n:] = x, tau
        M, bias = self._dynamics(self._plant_context.Eval(context))
        v = x[n:]
        if counters[_SAMPLES] > 0:
            sample = momentum_torque(memory[s["M"]].reshape(n, n), memory[s["v"]], v,
                                     memory[s["bias"]], tau if self._B is None else self._B @ tau,
                                     -self._damping * v, self._period)
            memory[s["r"]] = filter_step(memory[s["r"]], sample, self._coefficient)
        memory[s["v"]], memory[s["bias"]], memory[s["M"]] = v, bias, M.reshape(-1)
        counters[_SAMPLES] += 1

    def _dynamics(self, plant_context):
        """The mass matrix and tau_g - C v at the state ``plant_context`` holds, of the
        state's velocities."""
        plant = self._plant
        M = plant.CalcMassMatrix(plant_context)
        bias = plant.CalcGravityGeneralizedForces(plant_context) - plant.CalcBiasTerm(
            plant_context)
        if self._v_of is None:
            return M, bias
        return M[np.ix_(self._v_of, self._v_of)], bias[self._v_of]

    def _publish(self, context, discrete_state):
        """The wrench and status outputs from the residual (writes its own groups only)."""
        memory = context.get_discrete_state(self._memory).get_value()
        counters = memory[self._slices["counters"]]
        seen = context.get_discrete_state(self._seen).get_value()
        stale_updates = 0.0 if counters[_FRESH] > seen[_FRESH] else seen[_STALE_UPDATES] + 1
        discrete_state.get_mutable_vector(self._seen).SetFromVector(
            np.append(counters, stale_updates))
        x = self._state.Eval(context)
        stale_cycles = self._params.stale_cycles
        if counters[_NON_FINITE] > seen[_NON_FINITE] or not np.all(np.isfinite(x)):
            self._set_output(discrete_state, WrenchStatus.NON_FINITE, np.zeros(6))
        elif counters[_SATURATED] > seen[_SATURATED]:
            self._set_output(discrete_state, WrenchStatus.SATURATED, np.zeros(6))
        elif stale_cycles and stale_updates >= stale_cycles:
            self._set_output(discrete_state, WrenchStatus.STALE, np.zeros(6))
        else:
            self._set_output(discrete_state, WrenchStatus.OK, self._wrench_at(
                self._plant_context.Eval(context), memory[self._slices["r"]]))

    def CalcWrench(self, q, tau_ext, plant_context: Context | None = None) -> np.ndarray:
        """The wrench [tau; f] at C in W (6, N*m and N, deadbands applied) whose joint
        torques best match ``tau_ext`` (nv, generalised forces) at positions ``q`` (of the
        model instance if one was given).

        A pure function of its arguments: it writes q into ``plant_context`` (a Context of
        the model plant, the caller's; None: a new default one, ~tens of us), never into
        any state of the observer, so any number of contexts and threads may call it."""
        if plant_context is None:
            plant_context = self._plant.CreateDefaultContext()
        if self._instance is None:
            self._plant.SetPositions(plant_context, q)
        else:
            self._plant.SetPositions(plant_context, self._instance, q)
        return self._wrench_at(plant_context, tau_ext)

    def _wrench_at(self, plant_context, tau_ext):
        """CalcWrench at the positions ``plant_context`` holds."""
        p = self._params
        world = self._plant.world_frame()
        J = self._plant.CalcJacobianSpatialVelocity(
            plant_context, JacobianWrtVariable.kV, self._frame_C, np.zeros(3), world,
            world)
        if self._v_of is not None:
            J = J[:, self._v_of]
        F = wrench_from_joint_torque(J, tau_ext, p.singular_value_threshold, p.max_damping)
        return np.concatenate([deadband(F[:3], p.deadband_torque),
                               deadband(F[3:], p.deadband_force)])

    @property
    def sample_period(self) -> float:
        """s: the momentum observer's sample period (the model plant's step by default)."""
        return self._period

    def residual(self, context) -> np.ndarray:
        """The residual r (nv): the filtered external generalised force, in ``context``."""
        memory = context.get_discrete_state(self._memory).get_value()
        return memory[self._slices["r"]].copy()

    def _set_output(self, discrete_state, status, wrench_W):
        discrete_state.get_mutable_vector(self._wrench).SetFromVector(wrench_W)
        discrete_state.get_mutable_vector(self._status).SetAtIndex(0, float(status))


def _check_model(plant, tcp_frame, model_instance):
    """The state read (a JointSelection of every velocity) after checking the plant
    (finalized; nq == nv, of the instance if given) and that C is its frame."""
    if not isinstance(plant, MultibodyPlant) or not plant.is_finalized():
        raise ValueError("plant: expected a finalized MultibodyPlant (the robot's model)")
    selection = JointSelection(plant, None, "ExternalWrenchObserver", model_instance)
    require_frame_of(plant, tcp_frame, "tcp_frame")
    return selection


def _sample_period(plant, params):
    """The sample period: the model plant's step, which ``params.period`` (s) may repeat."""
    step, period = plant.time_step(), params.period
    path = "ExternalWrenchObserver.params"
    if step == 0.0 and period == 0.0:
        raise ValueError(f"{path}.period: expected a period in s for a continuous model plant "
                         "(time_step 0; 0 means the plant's step), got 0.0")
    if step > 0.0 and period not in (0.0, step):
        raise ValueError(f"{path}.period ({period:.6g} s) disagrees with the model plant's "
                         f"time_step ({step:.6g} s): the momentum observer is exact at the "
                         "plant's step only; give 0 (the default: the plant's step)")
    period = period or step
    params.check_period(period, path)
    return period


def _actuator_indices(plant, model_instance):
    """The indices into the plant's actuation vector u of the instance's actuators (all of
    them without an instance), in actuator order."""
    if model_instance is None:
        return np.arange(plant.num_actuators())
    return plant.GetActuationFromArray(
        model_instance, np.arange(plant.num_actuators(), dtype=float)).astype(int)


def _joint_damping(plant):
    """The joints' viscous damping per generalised velocity (N m s/rad, N s/m)."""
    damping = np.zeros(plant.num_velocities())
    for index in plant.GetJointIndices():
        joint = plant.get_joint(index)
        start = joint.velocity_start()
        damping[start:start + joint.num_velocities()] = joint.default_damping_vector()
    return damping


def _memory_layout(n, nu):
    """Slices of the memory group: v, bias (tau_g - C v), M (row-major) of the last sample,
    the residual r, the counters (samples, saturated, non-finite, samples with new inputs)
    and the last sample's inputs [q; v; tau] (2 n + nu)."""
    sizes = (("v", n), ("bias", n), ("M", n * n), ("r", n), ("counters", _COUNTERS),
             ("inputs", 2 * n + nu))
    slices, start = {}, 0
    for name, size in sizes:
        slices[name] = slice(start, start + size)
        start += size
    slices["end"] = start
    return slices
