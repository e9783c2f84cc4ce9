"""The PA10 servo driver's joint velocity loop (1538 Hz), as one Diagram of Drake C++ blocks."""

import dataclasses

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    Adder, DiscreteTimeDelay, LinearSystem, MatrixGain, Multiplexer, Saturation)

from vfdrake.pa10 import PA10_NOMINAL_Q, PA10_SERVO_PERIOD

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
        period: servo period (s); the PA10 driver runs at 1538 Hz.
        nominal_positions: pose q (rad) at which the mass matrix is taken to set the gains;
            empty means PA10_NOMINAL_Q (the paper's start pose, rounded).
    """

    bandwidth_hz: float = 30.0
    dead_time_cycles: int = 1
    tracking_time_constant: float = 0.005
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
    - ``torque`` (n): joint torques (N·m) for the plant's actuation input, within the effort
      limits, delayed by ``dead_time_cycles`` periods.

    The law, per joint with e = v_c - v, integral state x and period h:
        u = sat(K_p e + x),   x[k+1] = x + h K_i e + (h / T_t) (u - K_p e - x)
    (back-calculation anti-windup, T_t = ``tracking_time_constant``). Everything runs in
    Drake's C++ blocks: a discrete LinearSystem holds x, MatrixGain, Adder, Saturation and
    DiscreteTimeDelay do the rest; no Python runs per step.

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
        self._integrator, self._delay = self._build(n, params)

    def _build(self, n, params):
        h, T_t = params.period, params.tracking_time_constant
        select_e = np.hstack([np.eye(n), np.zeros((n, n)), -np.eye(n)])  # [v_c; q; v] -> e
        builder = DiagramBuilder()
        inputs = builder.AddNamedSystem("inputs", Multiplexer([n, 2 * n]))
        proportional = builder.AddNamedSystem("proportional", MatrixGain(np.diag(self.kp) @ select_e))
        integrator = builder.AddNamedSystem("integrator", LinearSystem(
            A=(1 - h / T_t) * np.eye(n),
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
        builder.ExportInput(inputs.get_input_port(0), "v_command")
        builder.ExportInput(inputs.get_input_port(1), "state")
        builder.ExportOutput(torque, "torque")
        builder.BuildInto(self)
        return integrator, delay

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
            raise ValueError(f"torque must be a finite vector of shape {self.kp.shape}, got {torque!r}")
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


def _gains(plant, params):
    """(kp, ki) from the mass-matrix diagonal at the nominal pose; see JointVelocityServo."""
    q = np.asarray(params.nominal_positions or PA10_NOMINAL_Q, dtype=float)
    if q.shape != (plant.num_positions(),):
        raise ValueError(f"nominal_positions must have {plant.num_positions()} entries "
                         f"(rad), got {q.tolist()}")
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    inertia = plant.CalcMassMatrix(context).diagonal()
    a = 2 * np.pi * params.bandwidth_hz / _BANDWIDTH_PER_A
    return inertia * a, inertia * a**2 / 4
