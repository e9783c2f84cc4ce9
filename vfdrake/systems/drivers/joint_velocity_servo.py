"""The PA10 servo driver's joint velocity loop (1538 Hz), as one Diagram of Drake C++ blocks."""


from collections.abc import Sequence

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Joint
from pydrake.systems.framework import Context, Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    Adder,
    LinearSystem,
    MatrixGain,
    Multiplexer,
    Saturation,
)

from vfdrake.config import JointVelocityServoParams, validated
from vfdrake.robots.pa10 import NominalPositions
from vfdrake.systems.port_names import RenamedPorts

# -3 dB bandwidth of T(s) = (a s + b) / (s^2 + a s + b) with b = a^2 / 4, in units of a
# (the root of k^4 - 1.5 k^2 - 1/16 = 0; see JointVelocityServo).
_BANDWIDTH_PER_A = np.sqrt((1.5 + np.sqrt(2.5)) / 2)


class JointVelocityServo(RenamedPorts, Diagram):
    """Per-joint PI velocity loop with torque limits and anti-windup, one block for the plant.

    .. pydrake_system::

        name: JointVelocityServo
        input_ports:
        - v_command
        - estimated_state
        output_ports:
        - actuation

    - ``v_command`` (m): commanded velocities v_c (rad/s, or m/s for a prismatic joint) of
      the controlled ``joints``, in that order (by default every actuated joint, in the
      order of the plant's v: for the PA10, the plant's v).
    - ``estimated_state`` (nq + nv): the plant's state [q; v] (rad, rad/s), from its state
      output port.
    - ``actuation`` (nu): actuator torques (N·m, or N) for the plant's actuation input, in
      actuator order: the driver's torque, within the effort limits and delayed by
      ``dead_time_cycles`` periods, plus the joint friction (if any).

    Extra actuated joints (a gripper's fingers on the same plant) that are not among the
    controlled ``joints`` run the same loop with v_c = 0: they are held where they are
    (the integral holds them against gravity; with an integral leak they creep as the arm's
    joints do).

    The law, per joint with e = v_c - v, integral state x and period h::

        u = sat(K_p e + x),   x[k+1] = x - (h / T_l) x + h K_i e + (h / T_t) (u - K_p e - x)

    (back-calculation anti-windup, T_t = ``tracking_time_constant``; integral leak, T_l =
    ``integral_leak_time_constant``, none by default). With a leak, a constant load torque
    tau leaves the velocity error e = tau / (K_p + K_i T_l): the joint creeps.
    Joint friction: f = -f_c sat(v / v_s, -1, 1), f_c = ``coulomb_friction_fraction`` times
    the effort limit, v_s = ``friction_velocity_scale`` (Drake's MultibodyPlant has no joint
    Coulomb friction, so it is modelled here, at the joint side of the driver).
    Everything runs in Drake's C++ blocks: a discrete LinearSystem holds x, another one the
    dead time's buffer (a shift register, the same numbers as DiscreteTimeDelay, with a
    configurable default state), MatrixGain, Adder and Saturation do the rest; no Python
    runs per step.

    Start state: the default Context (CreateDefaultContext, SetDefaultContext, the
    SetRandomContext of a Monte Carlo run) starts the integral and the dead-time buffer at
    the torque of ``SetDefaultHold`` (zero until it is called); ``Hold`` and
    ``SetInitialTorque`` set one Context instead.

    Gains: with J the joint's diagonal of the mass matrix (link plus reflected rotor inertia)
    at the nominal pose (``nominal_positions``; by default ``PA10_NOMINAL_Q`` for the PA10,
    else the plant's default positions), the loop J dv/dt = u is closed with K_p = J a,
    K_i = J a^2 / 4, which gives T(s) = (a s + b) / (s + a/2)^2 with b = a^2/4: a critically
    damped pair, no ringing, and a -3 dB bandwidth of 1.241 a, so a = 2 pi bandwidth_hz /
    1.241. One cycle of dead time costs 6.7 deg of phase at 30 Hz. Off-diagonal inertia,
    gravity and damping are left to the integral action.

    Every actuator must drive one 1-DOF joint (revolute or prismatic).

    Attributes:
        kp: proportional gains (N·m·s/rad), shape (nu,), actuator order.
        ki: integral gains (N·m/rad), shape (nu,).
        torque_limits: symmetric torque limits (N·m), the plant's effort limits, shape (nu,).
        coulomb_friction: Coulomb friction torques f_c (N·m), shape (nu,).
        joints: the controlled joints, in the order of ``v_command``.
    """

    RENAMED_INPUTS = {"robot_state": "estimated_state"}  # Drake's names; old ones deprecated
    RENAMED_OUTPUTS = {"torque": "actuation"}

    def __init__(self, plant: MultibodyPlant, params: JointVelocityServoParams | None = None,
                 joints: Sequence[Joint] | None = None):
        """
        Args:
            plant: the finalized MultibodyPlant it drives (also its model for the gains).
            params: JointVelocityServoParams (None: the defaults).
            joints: the plant's actuated 1-DOF joints whose velocities ``v_command``
                carries, in that order; None: every actuated joint, in velocity order.
        """
        super().__init__()
        params = validated(JointVelocityServoParams() if params is None else params,
                           JointVelocityServoParams, "JointVelocityServo.params")
        actuated = actuated_velocities(plant)
        self.joints = controlled_joints(plant, joints)
        self._plant, self._actuated = plant, actuated
        self.kp, self.ki = _gains(plant, params, actuated)
        self.torque_limits = plant.GetEffortUpperLimits()
        self.coulomb_friction = params.coulomb_friction_fraction * self.torque_limits
        _check_friction_regularisation(self.coulomb_friction, plant, params, actuated)
        self._integrator, self._delay = self._build(
            command_selection(actuated, self.joints), plant.MakeActuationMatrix().T,
            plant.num_positions(), params)

    def _build(self, select_command, select_velocity, nq, params):
        """The loop in actuator coordinates: e = select_command v_c - select_velocity v
        (select_velocity = B^T, each actuator's joint velocity out of v)."""
        n, m = select_command.shape
        h, T_t = params.period, params.tracking_time_constant
        T_l = params.integral_leak_time_constant
        select_e = np.hstack([select_command, np.zeros((n, nq)), -select_velocity])  # -> e
        builder = DiagramBuilder()
        inputs = builder.AddNamedSystem("inputs", Multiplexer(
            [m, nq + select_velocity.shape[1]]))
        proportional = builder.AddNamedSystem(
            "proportional", MatrixGain(np.diag(self.kp) @ select_e))
        integrator = builder.AddNamedSystem("integrator", LinearSystem(
            A=(1 - h / T_t - h / T_l) * np.eye(n),
            B=np.hstack([h * np.diag(self.ki - self.kp / T_t) @ select_e, (h / T_t) * np.eye(n)]),
            C=np.eye(n), D=np.zeros((n, select_e.shape[1] + n)), time_period=h))
        integrator_inputs = builder.AddNamedSystem("integrator_inputs", Multiplexer(
            [select_e.shape[1], n]))
        sum_pi = builder.AddNamedSystem("sum_pi", Adder(2, n))
        saturation = builder.AddNamedSystem(
            "saturation", Saturation(-self.torque_limits, self.torque_limits))
        builder.Connect(inputs.get_output_port(), proportional.get_input_port())
        builder.Connect(inputs.get_output_port(), integrator_inputs.get_input_port(0))
        builder.Connect(saturation.get_output_port(), integrator_inputs.get_input_port(1))
        builder.Connect(integrator_inputs.get_output_port(), integrator.get_input_port())
        builder.Connect(proportional.get_output_port(), sum_pi.get_input_port(0))
        builder.Connect(integrator.get_output_port(), sum_pi.get_input_port(1))
        builder.Connect(sum_pi.get_output_port(), saturation.get_input_port())
        torque, delay = saturation.get_output_port(), None
        if params.dead_time_cycles:
            delay = builder.AddNamedSystem("dead_time", _delay_line(h, params.dead_time_cycles, n))
            builder.Connect(torque, delay.get_input_port())
            torque = delay.get_output_port()
        if np.any(self.coulomb_friction > 0):
            select_v = np.hstack([np.zeros((n, m + nq)), select_velocity])  # [v_c; q; v] -> v
            torque = self._add_friction(builder, inputs, torque, select_v, params)
        builder.ExportInput(inputs.get_input_port(0), "v_command")
        builder.ExportInput(inputs.get_input_port(1), "estimated_state")
        builder.ExportOutput(torque, "actuation")
        builder.BuildInto(self)
        return integrator, delay

    def _add_friction(self, builder, inputs, motor_torque, select_v, params):
        """Adds -f_c sat(v / v_s) to motor_torque; returns the sum's output port."""
        n = select_v.shape[0]
        friction = self.coulomb_friction
        linear = builder.AddNamedSystem("friction_linear", MatrixGain(
            np.diag(-friction / params.friction_velocity_scale) @ select_v))
        coulomb = builder.AddNamedSystem("friction_coulomb", Saturation(-friction, friction))
        total = builder.AddNamedSystem("motor_plus_friction", Adder(2, n))
        builder.Connect(inputs.get_output_port(), linear.get_input_port())
        builder.Connect(linear.get_output_port(), coulomb.get_input_port())
        builder.Connect(motor_torque, total.get_input_port(0))
        builder.Connect(coulomb.get_output_port(), total.get_input_port(1))
        return total.get_output_port()

    def Hold(self, root_context: Context, plant_context: Context) -> None:
        """Starts the servo holding the arm's weight where ``plant_context`` has it (the
        gravity torque of each actuated joint, ``SetInitialTorque``), so that it does not
        sag while the integral builds up."""
        gravity = self._plant.CalcGravityGeneralizedForces(plant_context)
        self.SetInitialTorque(root_context, -gravity[self._actuated])

    def SetDefaultHold(self, plant_context: Context) -> None:
        """Makes every default Context of this servo start holding the arm's weight where
        ``plant_context`` has it (as ``Hold`` does for one Context): the gravity torque, read
        once now from ``plant_context`` (e.g. the plant's default context at the start
        positions; a plant parameter changed later in some other context is not read)."""
        gravity = self._plant.CalcGravityGeneralizedForces(plant_context)
        held = self._held(-gravity[self._actuated])
        self._integrator.configure_default_state(held)
        if self._delay is not None:
            self._delay.configure_default_state(
                np.tile(held, self._delay.num_states() // held.size))

    def _held(self, torque):
        """``torque`` checked (finite, shape (nu,)) and clipped to the torque limits."""
        torque = np.asarray(torque, dtype=float)
        if torque.shape != self.kp.shape or not np.all(np.isfinite(torque)):
            raise ValueError(f"torque must be a finite vector of shape {self.kp.shape}, "
                             f"got {torque!r}")
        return np.clip(torque, -self.torque_limits, self.torque_limits)

    def SetInitialTorque(self, root_context, torque):
        """Starts the servo as if it had been holding ``torque`` (N·m, shape (nu,), actuator
        order), e.g. the gravity torque ``-plant.CalcGravityGeneralizedForces()`` of a fully
        actuated arm (for others, ``plant.MakeActuationMatrix().T`` times it), so
        that the arm does not sag while the integral builds up: sets the integral and fills
        the dead-time buffer.

        Args:
            root_context: the root context of this servo or of a Diagram that contains it.
            torque: the torque to hold, clipped to the torque limits.
        """
        held = self._held(torque)
        context = self.GetMyMutableContextFromRoot(root_context)
        self.GetMutableSubsystemContext(self._integrator, context).SetDiscreteState(held)
        if self._delay is not None:  # its buffer holds dead_time_cycles + 1 torques
            delay_context = self.GetMutableSubsystemContext(self._delay, context)
            buffer_size = delay_context.get_discrete_state_vector().size()
            delay_context.SetDiscreteState(np.tile(held, buffer_size // held.size))


def _delay_line(period, cycles, size):
    """A discrete LinearSystem that delays its input (size) by ``cycles`` periods: the
    buffer of cycles + 1 inputs, oldest first, shifted each period (DiscreteTimeDelay's
    layout and numbers)."""
    n = (cycles + 1) * size
    A = np.eye(n, k=size)  # x[k+1][i] = x[k][i + size]
    B = np.zeros((n, size))
    B[n - size:] = np.eye(size)
    C = np.zeros((size, n))
    C[:, :size] = np.eye(size)
    return LinearSystem(A=A, B=B, C=C, D=np.zeros((size, size)), time_period=period)


def actuated_velocities(plant: MultibodyPlant) -> np.ndarray:
    """The velocity index of each actuator's joint (actuator order), after checking that the
    plant is finalized and each actuator drives one 1-DOF joint."""
    if not isinstance(plant, MultibodyPlant) or not plant.is_finalized():
        raise ValueError("plant must be a finalized MultibodyPlant")
    indices = []
    for index in plant.GetJointActuatorIndices():
        joint = plant.get_joint_actuator(index).joint()
        if joint.num_velocities() != 1:
            raise ValueError(f"actuator {plant.get_joint_actuator(index).name()!r} drives joint "
                             f"{joint.name()!r} with {joint.num_velocities()} velocities; the "
                             "JointVelocityServo drives 1-DOF joints only")
        indices.append(joint.velocity_start())
    if not indices:
        raise ValueError("plant has no actuators; the JointVelocityServo needs one per joint")
    return np.array(indices)


def controlled_joints(plant: MultibodyPlant, joints) -> tuple[Joint, ...]:
    """The controlled joints (default: every actuated joint in velocity order), checked to be
    distinct actuated joints of ``plant``."""
    actuated = {plant.get_joint_actuator(i).joint().index(): plant.get_joint_actuator(i).joint()
                for i in plant.GetJointActuatorIndices()}
    if joints is None:
        return tuple(sorted(actuated.values(), key=lambda joint: joint.velocity_start()))
    joints = tuple(joints)
    for joint in joints:
        if not isinstance(joint, Joint) or actuated.get(joint.index()) is None or (
                actuated[joint.index()].name() != joint.name()):
            name = joint.name() if isinstance(joint, Joint) else repr(joint)
            raise ValueError(f"joints: {name} is not an actuated joint of the plant; expected "
                             f"some of {sorted(j.name() for j in actuated.values())}")
    if len({joint.index() for joint in joints}) != len(joints) or not joints:
        raise ValueError(f"joints: expected distinct joints, at least one, got "
                         f"{[joint.name() for joint in joints]}")
    return joints


def command_selection(actuated: np.ndarray, joints) -> np.ndarray:
    """(nu, m): 1 where actuator a drives the i-th controlled joint (v_command -> v_c)."""
    selection = np.zeros((len(actuated), len(joints)))
    for i, joint in enumerate(joints):
        selection[np.flatnonzero(actuated == joint.velocity_start()), i] = 1.0
    return selection


def _nominal_inertia(plant, params, actuated):
    """Each actuated joint's mass-matrix diagonal (kg·m²) at the nominal pose."""
    q = (np.asarray(params.nominal_positions, dtype=float) if params.nominal_positions
         else NominalPositions(plant))
    if q.shape != (plant.num_positions(),):
        raise ValueError(f"nominal_positions must have {plant.num_positions()} entries "
                         f"(rad), got {q.tolist()}")
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    return plant.CalcMassMatrix(context).diagonal()[actuated]


def _check_friction_regularisation(friction, plant, params, actuated):
    """Raises ValueError if the friction's linear part, f_c / v_s, would make a joint's
    explicit friction step overshoot (h f_c / v_s > nominal inertia)."""
    ratio = params.period * friction / params.friction_velocity_scale / _nominal_inertia(
        plant, params, actuated)
    if np.any(ratio > 1.0):
        needed = params.friction_velocity_scale * ratio.max()
        raise ValueError(f"friction_velocity_scale must be at least {needed:.3g} rad/s for "
                         f"this coulomb_friction_fraction (the light joints' friction would "
                         f"overshoot in one period), got {params.friction_velocity_scale!r}")


def _gains(plant, params, actuated):
    """(kp, ki) from the mass-matrix diagonal at the nominal pose; see JointVelocityServo."""
    inertia = _nominal_inertia(plant, params, actuated)
    a = 2 * np.pi * params.bandwidth_hz / _BANDWIDTH_PER_A
    return inertia * a, inertia * a**2 / 4
