"""The PA10 servo driver's joint velocity loop (1538 Hz), as one Diagram of Drake C++ blocks."""

import dataclasses
import math

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    Adder,
    DiscreteTimeDelay,
    LinearSystem,
    MatrixGain,
    Multiplexer,
    Saturation,
)

from vfdrake.robots.pa10 import PA10_NOMINAL_Q, PA10_SERVO_PERIOD

# -3 dB bandwidth of T(s) = (a s + b) / (s^2 + a s + b) with b = a^2 / 4, in units of a
# (the root of k^4 - 1.5 k^2 - 1/16 = 0; see JointVelocityServo).
_BANDWIDTH_PER_A = np.sqrt((1.5 + np.sqrt(2.5)) / 2)


@dataclasses.dataclass
class JointVelocityServoParams:
    """Parameters of the joint velocity servo (the PA10 driver's inner loop).

    Args:
        bandwidth_hz: closed-loop -3 dB bandwidth of each joint's velocity loop at the
            nominal pose, without dead time (Hz); 30 is the estimate of the parameter sheet
            (est).
        dead_time_cycles: delay of the torque output, in servo periods: 0, 1 or 2 (the real
            driver has 1-2, est).
        tracking_time_constant: back-calculation anti-windup time constant T_t (s), at least
            one period: while a torque saturates, the integral relaxes toward the limit with
            this time constant.
        integral_leak_time_constant: time constant T_l (s) with which the integral forgets,
            at least one period; .inf (the default) is a pure PI, whose integral holds
            position. A finite T_l models a velocity-mode driver that keeps no position
            memory: under a constant load torque tau the joint settles to a velocity error
            e = tau / (K_p + K_i T_l) instead of zero (sheet: no figure; choose it).
        coulomb_friction_fraction: Coulomb friction of each joint as a fraction of its
            effort limit (sheet: 3-5 %, est); 0 (the default) is none. It is a physical
            torque added after the driver's saturation and dead time.
        friction_velocity_scale: joint speed (rad/s) at which the friction reaches its
            Coulomb value; below it the friction is linear in speed, f_c v / v_s (a numerical
            regularisation, est). Each joint needs h f_c / v_s <= its nominal inertia, i.e.
            the linear part must not out-damp one servo period.
        period: servo period (s); the PA10 driver runs at 1538 Hz.
        nominal_positions: pose q (rad) at which the mass matrix is taken to set the gains;
            empty means PA10_NOMINAL_Q (the paper's start pose, rounded).
    """

    bandwidth_hz: float = 30.0
    dead_time_cycles: int = 1
    tracking_time_constant: float = 0.005
    integral_leak_time_constant: float = math.inf
    coulomb_friction_fraction: float = 0.0
    friction_velocity_scale: float = 0.05
    period: float = PA10_SERVO_PERIOD
    nominal_positions: list[float] = dataclasses.field(default_factory=list)

    def __post_init__(self):
        if not self.period > 0:
            raise ValueError(f"period must be a positive number of seconds, got {self.period!r}")
        nyquist = 0.5 / self.period
        if not 0 < self.bandwidth_hz < 0.25 * nyquist:
            raise ValueError(f"bandwidth_hz must be in (0, {0.25 * nyquist:.0f}) Hz (a quarter of "
                             f"the Nyquist frequency), got {self.bandwidth_hz!r}")
        if self.dead_time_cycles not in (0, 1, 2):
            raise ValueError(f"dead_time_cycles must be 0, 1 or 2, got {self.dead_time_cycles!r}")
        if not self.tracking_time_constant >= self.period:
            raise ValueError("tracking_time_constant must be at least one period "
                             f"({self.period:.3g} s), got {self.tracking_time_constant!r}")
        if not self.integral_leak_time_constant >= self.period:
            raise ValueError("integral_leak_time_constant must be at least one period "
                             f"({self.period:.3g} s) or .inf, got "
                             f"{self.integral_leak_time_constant!r}")
        if not 0.0 <= self.coulomb_friction_fraction < 1.0:
            raise ValueError("coulomb_friction_fraction must be a fraction of the effort limit "
                             f"in [0, 1), got {self.coulomb_friction_fraction!r}")
        if not 0.0 < self.friction_velocity_scale < math.inf:
            raise ValueError("friction_velocity_scale must be a positive speed (rad/s), got "
                             f"{self.friction_velocity_scale!r}")
        if not np.all(np.isfinite(np.asarray(self.nominal_positions, dtype=float))):
            raise ValueError("nominal_positions must be a list of finite joint positions (rad), "
                             f"got {self.nominal_positions!r}")


class JointVelocityServo(Diagram):
    """Per-joint PI velocity loop with torque limits and anti-windup, one block for the plant.

    @system
    name: JointVelocityServo
    input_ports:
    - v_command
    - state
    output_ports:
    - torque
    @endsystem

    - ``v_command`` (n): commanded joint velocities v_c (rad/s), joint order of the plant's v.
    - ``state`` (2n): the plant's state [q; v] (rad, rad/s), from its state output port.
    - ``torque`` (n): joint torques (N·m) for the plant's actuation input: the driver's
      torque, within the effort limits and delayed by ``dead_time_cycles`` periods, plus the
      joint friction (if any).

    The law, per joint with e = v_c - v, integral state x and period h:
        u = sat(K_p e + x),   x[k+1] = x - (h / T_l) x + h K_i e + (h / T_t) (u - K_p e - x)
    (back-calculation anti-windup, T_t = ``tracking_time_constant``; integral leak, T_l =
    ``integral_leak_time_constant``, none by default). With a leak, a constant load torque
    tau leaves the velocity error e = tau / (K_p + K_i T_l): the joint creeps.
    Joint friction: f = -f_c sat(v / v_s, -1, 1), f_c = ``coulomb_friction_fraction`` times
    the effort limit, v_s = ``friction_velocity_scale`` (Drake's MultibodyPlant has no joint
    Coulomb friction, so it is modelled here, at the joint side of the driver).
    Everything runs in Drake's C++ blocks: a discrete LinearSystem holds x, MatrixGain,
    Adder, Saturation and DiscreteTimeDelay do the rest; no Python runs per step.

    Gains: with J the joint's diagonal of the mass matrix (link plus reflected rotor inertia)
    at the nominal pose, the loop J dv/dt = u is closed with K_p = J a, K_i = J a^2 / 4, which
    gives T(s) = (a s + b) / (s + a/2)^2 with b = a^2/4: a critically damped pair, no ringing,
    and a -3 dB bandwidth of 1.241 a, so a = 2 pi bandwidth_hz / 1.241. One cycle of dead
    time costs 6.7 deg of phase at 30 Hz. Off-diagonal inertia, gravity and damping are left
    to the integral action.

    The plant must be fully actuated with actuators in velocity order (true for the PA10).

    Attributes:
        kp: proportional gains (N·m·s/rad), shape (n,).
        ki: integral gains (N·m/rad), shape (n,).
        torque_limits: symmetric torque limits (N·m), the plant's effort limits, shape (n,).
        coulomb_friction: Coulomb friction torques f_c (N·m), shape (n,).
    """

    def __init__(self, plant, params=None):
        super().__init__()
        params = JointVelocityServoParams() if params is None else params
        if not isinstance(params, JointVelocityServoParams):
            raise TypeError("params must be a JointVelocityServoParams, got "
                            f"{type(params).__name__}")
        n = _check_plant(plant)
        self.kp, self.ki = _gains(plant, params)
        self.torque_limits = plant.GetEffortUpperLimits()
        self.coulomb_friction = params.coulomb_friction_fraction * self.torque_limits
        _check_friction_regularisation(self.coulomb_friction, plant, params)
        self._integrator, self._delay = self._build(n, params)

    def _build(self, n, params):
        h, T_t = params.period, params.tracking_time_constant
        T_l = params.integral_leak_time_constant
        select_e = np.hstack([np.eye(n), np.zeros((n, n)), -np.eye(n)])  # [v_c; q; v] -> e
        builder = DiagramBuilder()
        inputs = builder.AddNamedSystem("inputs", Multiplexer([n, 2 * n]))
        proportional = builder.AddNamedSystem(
            "proportional", MatrixGain(np.diag(self.kp) @ select_e))
        integrator = builder.AddNamedSystem("integrator", LinearSystem(
            A=(1 - h / T_t - h / T_l) * np.eye(n),
            B=np.hstack([h * np.diag(self.ki - self.kp / T_t) @ select_e, (h / T_t) * np.eye(n)]),
            C=np.eye(n), D=np.zeros((n, 4 * n)), time_period=h))
        integrator_inputs = builder.AddNamedSystem("integrator_inputs", Multiplexer([3 * n, n]))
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
            delay = builder.AddNamedSystem(
                "dead_time", DiscreteTimeDelay(h, params.dead_time_cycles, n))
            builder.Connect(torque, delay.get_input_port())
            torque = delay.get_output_port()
        if np.any(self.coulomb_friction > 0):
            torque = self._add_friction(builder, inputs, torque, n, params)
        builder.ExportInput(inputs.get_input_port(0), "v_command")
        builder.ExportInput(inputs.get_input_port(1), "state")
        builder.ExportOutput(torque, "torque")
        builder.BuildInto(self)
        return integrator, delay

    def _add_friction(self, builder, inputs, motor_torque, n, params):
        """Adds -f_c sat(v / v_s) to motor_torque; returns the sum's output port."""
        select_v = np.hstack([np.zeros((n, 2 * n)), np.eye(n)])  # [v_c; q; v] -> v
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

    def SetInitialTorque(self, root_context, torque):
        """Starts the servo as if it had been holding ``torque`` (N·m, shape (n,)), e.g. the
        gravity torque -plant.CalcGravityGeneralizedForces(), so that the arm does not sag
        while the integral builds up: sets the integral and fills the dead-time buffer.

        Args:
            root_context: the root context of this servo or of a Diagram that contains it.
            torque: the torque to hold, clipped to the torque limits.
        """
        torque = np.asarray(torque, dtype=float)
        if torque.shape != self.kp.shape or not np.all(np.isfinite(torque)):
            raise ValueError(f"torque must be a finite vector of shape {self.kp.shape}, "
                             f"got {torque!r}")
        held = np.clip(torque, -self.torque_limits, self.torque_limits)
        context = self.GetMyMutableContextFromRoot(root_context)
        self.GetMutableSubsystemContext(self._integrator, context).SetDiscreteState(held)
        if self._delay is not None:  # its buffer holds dead_time_cycles + 1 torques
            delay_context = self.GetMutableSubsystemContext(self._delay, context)
            buffer_size = delay_context.get_discrete_state_vector().size()
            delay_context.SetDiscreteState(np.tile(held, buffer_size // held.size))


def _check_plant(plant):
    """Returns n, after checking that plant is finalized and fully actuated in velocity order."""
    if not isinstance(plant, MultibodyPlant) or not plant.is_finalized():
        raise ValueError("plant must be a finalized MultibodyPlant")
    n = plant.num_velocities()
    if plant.num_actuators() != n or not np.array_equal(plant.MakeActuationMatrix(), np.eye(n)):
        raise ValueError("plant must be fully actuated with one actuator per velocity, in "
                         "velocity order (the JointVelocityServo drives every joint)")
    return n


def _nominal_inertia(plant, params):
    """The mass-matrix diagonal (kg·m²) at the nominal pose."""
    q = np.asarray(params.nominal_positions or PA10_NOMINAL_Q, dtype=float)
    if q.shape != (plant.num_positions(),):
        raise ValueError(f"nominal_positions must have {plant.num_positions()} entries "
                         f"(rad), got {q.tolist()}")
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    return plant.CalcMassMatrix(context).diagonal()


def _check_friction_regularisation(friction, plant, params):
    """Raises ValueError if the friction's linear part, f_c / v_s, would make a joint's
    explicit friction step overshoot (h f_c / v_s > nominal inertia)."""
    ratio = params.period * friction / params.friction_velocity_scale / _nominal_inertia(
        plant, params)
    if np.any(ratio > 1.0):
        needed = params.friction_velocity_scale * ratio.max()
        raise ValueError(f"friction_velocity_scale must be at least {needed:.3g} rad/s for "
                         f"this coulomb_friction_fraction (the light joints' friction would "
                         f"overshoot in one period), got {params.friction_velocity_scale!r}")


def _gains(plant, params):
    """(kp, ki) from the mass-matrix diagonal at the nominal pose; see JointVelocityServo."""
    inertia = _nominal_inertia(plant, params)
    a = 2 * np.pi * params.bandwidth_hz / _BANDWIDTH_PER_A
    return inertia * a, inertia * a**2 / 4
