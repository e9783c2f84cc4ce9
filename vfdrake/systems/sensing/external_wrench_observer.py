"""The TCP wrench from joint torques, for arms with joint torque sensing and no wrist sensor."""

import math

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame, JacobianWrtVariable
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
from vfdrake.systems.plant_context_cache import DeclarePlantContextCache

# The memory group (written by the sample event only): the last sample, the residual and
# cumulative counters (read by the output event, which keeps its own copy of what it saw).
_SAMPLES, _SATURATED, _NON_FINITE = 0, 1, 2
_COUNTERS = 3


class ExternalWrenchObserver(LeafSystem):
    """The hand's wrench at the TCP C, in W, from measured joint torques: a generalised-
    momentum observer, then the pseudo-inverse of J_WC^T (``vfdrake.core.wrench_estimation``
    has the maths and the references).

    Every ``period`` (the plant's step by default) the residual r, the external joint torque
    filtered with time constant 1 / ``gain``, takes one step of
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
    steps: the loop oscillates and the controller rightly latches IMPLAUSIBLE_JUMP (README,
    "Arms without a wrist sensor", has the measured run). The momentum observer removes
    those torques with the model's M, C and tau_g.

    Status (vfdrake.core.status.WrenchStatus, precedence NON_FINITE > SATURATED): a
    non-finite state or torque sample since the last output update, or a measured torque at
    ``saturation_fraction`` of its effort limit. While not OK the wrench output is zero; a
    non-finite sample restarts the observer's sampling (the residual is kept).

    .. pydrake_system::

        name: ExternalWrenchObserver
        input_ports:
        - robot_state
        - torque_measured
        output_ports:
        - wrench
        - status

    Ports:
        robot_state (nq + nv): the model plant's [q; v], rad, m, rad/s, m/s.
        torque_measured (nu): each actuator's torque (N*m, or N for a prismatic joint) over
            the last plant step, in actuator order: in simulation the plant's
            ``get_net_actuation_output_port()`` (what the drive applied, friction modelled
            as actuation included: what a link-side joint torque sensor reads).
        wrench (6): [tau; f] the hand applies to the tool, about C, expressed in W, N*m, N.
        status (1): WrenchStatus code as a float.
    """

    def __init__(self, plant: MultibodyPlant, tcp_frame: Frame,
                 params: ExternalWrenchObserverParams | None = None):
        """
        Args:
            plant: finalized MultibodyPlant model of the robot (nq == nv; kept for its
                dynamics and kinematics; the simulated plant itself is fine).
            tcp_frame: the plant's TCP frame C.
            params: ExternalWrenchObserverParams (None: the defaults).
        """
        super().__init__()
        n = _check_model(plant, tcp_frame)
        self._params = p = validated(
            ExternalWrenchObserverParams() if params is None else params,
            ExternalWrenchObserverParams, "ExternalWrenchObserver.params")
        self._plant, self._frame_C, self._n = plant, tcp_frame, n
        B = plant.MakeActuationMatrix()  # None when the identity (tau is then B tau)
        self._B = None if np.array_equal(B, np.eye(n)) else B
        self._torque_limits = p.saturation_fraction * plant.GetEffortUpperLimits()
        self._damping = _joint_damping(plant)
        self._coefficient = filter_coefficient(p.gain, p.period)
        self._slices = _memory_layout(n)

        self._state = self.DeclareVectorInputPort("robot_state", 2 * n)
        self._torque = self.DeclareVectorInputPort("torque_measured", plant.num_actuators())
        self._plant_context = DeclarePlantContextCache(
            self, plant, "the model plant's context at [q; v]", {self._state.ticket()},
            self._set_state)
        self._memory = self.DeclareDiscreteState(self._slices["end"])
        self._wrench = self.DeclareDiscreteState(6)
        self._status = self.DeclareDiscreteState(1)
        self._seen = self.DeclareDiscreteState(_COUNTERS)
        self.DeclareStateOutputPort("wrench", self._wrench)
        self.DeclareStateOutputPort("status", self._status)
        self.DeclarePeriodicDiscreteUpdateEvent(p.period, 0.0, self._sample)
        self.DeclarePeriodicDiscreteUpdateEvent(p.output_period, 0.0, self._publish)

    def _set_state(self, context, plant_context):
        """The model's [q; v] from ``robot_state``, when finite (the events read no
        dynamics otherwise; MultibodyPlant would abort on a NaN)."""
        x = self._state.Eval(context)
        if math.isfinite(x.sum()):
            self._plant.SetPositionsAndVelocities(plant_context, x)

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
        plant, plant_context = self._plant, self._plant_context.Eval(context)
        M = plant.CalcMassMatrix(plant_context)
        bias = plant.CalcGravityGeneralizedForces(plant_context) - plant.CalcBiasTerm(
            plant_context)
        v = x[n:]
        if counters[_SAMPLES] > 0:
            sample = momentum_torque(memory[s["M"]].reshape(n, n), memory[s["v"]], v,
                                     memory[s["bias"]], tau if self._B is None else self._B @ tau,
                                     -self._damping * v, self._params.period)
            memory[s["r"]] = filter_step(memory[s["r"]], sample, self._coefficient)
        memory[s["v"]], memory[s["bias"]], memory[s["M"]] = v, bias, M.reshape(-1)
        counters[_SAMPLES] += 1

    def _publish(self, context, discrete_state):
        """The wrench and status outputs from the residual (writes its own groups only)."""
        memory = context.get_discrete_state(self._memory).get_value()
        counters = memory[self._slices["counters"]]
        seen = context.get_discrete_state(self._seen).get_value()
        discrete_state.get_mutable_vector(self._seen).SetFromVector(counters)
        x = self._state.Eval(context)
        if counters[_NON_FINITE] > seen[_NON_FINITE] or not np.all(np.isfinite(x)):
            self._set_output(discrete_state, WrenchStatus.NON_FINITE, np.zeros(6))
        elif counters[_SATURATED] > seen[_SATURATED]:
            self._set_output(discrete_state, WrenchStatus.SATURATED, np.zeros(6))
        else:
            self._set_output(discrete_state, WrenchStatus.OK, self._wrench_at(
                self._plant_context.Eval(context), memory[self._slices["r"]]))

    def CalcWrench(self, q, tau_ext, plant_context: Context | None = None) -> np.ndarray:
        """The wrench [tau; f] at C in W (6, N*m and N, deadbands applied) whose joint
        torques best match ``tau_ext`` (nv, generalised forces) at positions ``q``.

        A pure function of its arguments: it writes q into ``plant_context`` (a Context of
        the model plant, the caller's; None: a new default one, ~tens of us), never into
        any state of the observer, so any number of contexts and threads may call it."""
        if plant_context is None:
            plant_context = self._plant.CreateDefaultContext()
        self._plant.SetPositions(plant_context, q)
        return self._wrench_at(plant_context, tau_ext)

    def _wrench_at(self, plant_context, tau_ext):
        """CalcWrench at the positions ``plant_context`` holds."""
        p = self._params
        world = self._plant.world_frame()
        J = self._plant.CalcJacobianSpatialVelocity(
            plant_context, JacobianWrtVariable.kV, self._frame_C, np.zeros(3), world,
            world)
        F = wrench_from_joint_torque(J, tau_ext, p.singular_value_threshold, p.max_damping)
        return np.concatenate([deadband(F[:3], p.deadband_torque),
                               deadband(F[3:], p.deadband_force)])

    def residual(self, context) -> np.ndarray:
        """The residual r (nv): the filtered external generalised force, in ``context``."""
        memory = context.get_discrete_state(self._memory).get_value()
        return memory[self._slices["r"]].copy()

    def _set_output(self, discrete_state, status, wrench_W):
        discrete_state.get_mutable_vector(self._wrench).SetFromVector(wrench_W)
        discrete_state.get_mutable_vector(self._status).SetAtIndex(0, float(status))


def _check_model(plant, tcp_frame):
    """Returns nv after checking the plant (finalized, nq == nv) and that C is its frame."""
    if not isinstance(plant, MultibodyPlant) or not plant.is_finalized():
        raise ValueError("plant: expected a finalized MultibodyPlant (the robot's model)")
    if plant.num_positions() != plant.num_velocities():
        raise ValueError("plant: expected an arm with nq == nv (no floating bodies), got "
                         f"nq={plant.num_positions()}, nv={plant.num_velocities()}")
    require_frame_of(plant, tcp_frame, "tcp_frame")
    return plant.num_velocities()


def _joint_damping(plant):
    """The joints' viscous damping per generalised velocity (N m s/rad, N s/m)."""
    damping = np.zeros(plant.num_velocities())
    for index in plant.GetJointIndices():
        joint = plant.get_joint(index)
        start = joint.velocity_start()
        damping[start:start + joint.num_velocities()] = joint.default_damping_vector()
    return damping


def _memory_layout(n):
    """Slices of the memory group: v, bias (tau_g - C v), M (row-major) of the last sample,
    the residual r and the counters (samples, saturated, non-finite)."""
    sizes = (("v", n), ("bias", n), ("M", n * n), ("r", n), ("counters", _COUNTERS))
    slices, start = {}, 0
    for name, size in sizes:
        slices[name] = slice(start, start + size)
        start += size
    slices["end"] = start
    return slices
