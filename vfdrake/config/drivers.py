"""Config of the joint velocity drivers (``vfdrake.systems.JointVelocityServo``)."""

import dataclasses
import math

from vfdrake.config.checked import Checked
from vfdrake.config.limits import MAX_DURATION, MAX_JOINT_POSITION
from vfdrake.config.timing import SERVO_PERIOD
from vfdrake.core.checks import (
    in_range,
    require,
    require_choice,
    require_number,
    require_period,
    require_vector,
)

MIN_BANDWIDTH = 0.1
"""Hz: JointVelocityServoParams.bandwidth_hz's lower bound."""


@dataclasses.dataclass
class JointVelocityServoParams(Checked):
    """Parameters of the joint velocity servo (the PA10 driver's inner loop).

    Args:
        bandwidth_hz: closed-loop -3 dB bandwidth of each joint's velocity loop at the
            nominal pose, without dead time (Hz); 30 is the estimate of the parameter sheet
            (est). In [0.1 Hz, a quarter of the Nyquist frequency 0.5 / period) (192 Hz at
            1538 Hz): a slower loop cannot hold the arm against gravity.
        dead_time_cycles: delay of the torque output, in servo periods: 0, 1 or 2 (the real
            driver has 1-2, est).
        tracking_time_constant: back-calculation anti-windup time constant T_t (s), in
            [period, 3600] s: while a torque saturates, the integral relaxes toward the
            limit with this time constant.
        integral_leak_time_constant: time constant T_l (s) with which the integral forgets,
            in [period, 3600] s, or .inf (the default): a pure PI, whose integral holds
            position (a leak slower than an hour-long run is no leak: write .inf). A finite
            T_l models a velocity-mode driver that keeps no position memory: under a
            constant load torque tau the joint settles to a velocity error
            e = tau / (K_p + K_i T_l) instead of zero (sheet: no figure; choose it).
        coulomb_friction_fraction: Coulomb friction of each joint as a fraction of its
            effort limit (sheet: 3-5 %, est), in [0, 1); 0 (the default) is none. It is a
            physical torque added after the driver's saturation and dead time.
        friction_velocity_scale: joint speed (rad/s) at which the friction reaches its
            Coulomb value; below it the friction is linear in speed, f_c v / v_s (a numerical
            regularisation, est). Each joint needs h f_c / v_s <= its nominal inertia, i.e.
            the linear part must not out-damp one servo period. In [1e-4, 10] rad/s.
        period: servo period (s), in [1e-5, 1] s; the PA10 driver runs at 1538 Hz.
        nominal_positions: pose q (rad) at which the mass matrix is taken to set the gains,
            each in [-10, 10] rad (or m; ``MAX_JOINT_POSITION``); empty means PA10_NOMINAL_Q
            (the paper's start pose, rounded).
    """

    bandwidth_hz: float = 30.0
    dead_time_cycles: int = 1
    tracking_time_constant: float = 0.005
    integral_leak_time_constant: float = math.inf
    coulomb_friction_fraction: float = 0.0
    friction_velocity_scale: float = 0.05
    period: float = SERVO_PERIOD
    nominal_positions: list[float] = dataclasses.field(default_factory=list)

    def check(self, path):
        require_period(f"{path}.period", self.period)
        quarter_nyquist = 0.25 * 0.5 / self.period
        require(in_range(self.bandwidth_hz, MIN_BANDWIDTH, quarter_nyquist, open_high=True),
                f"{path}.bandwidth_hz", f"a number in [{MIN_BANDWIDTH:g}, {quarter_nyquist:.0f}) "
                "Hz (a quarter of the Nyquist frequency)", self.bandwidth_hz)
        require_choice(f"{path}.dead_time_cycles", self.dead_time_cycles, (0, 1, 2))
        require(in_range(self.tracking_time_constant, self.period, MAX_DURATION),
                f"{path}.tracking_time_constant",
                f"at least one period, a number in [{self.period:.3g}, {MAX_DURATION:g}] s",
                self.tracking_time_constant)
        leak = self.integral_leak_time_constant
        require(leak == math.inf or in_range(leak, self.period, MAX_DURATION),
                f"{path}.integral_leak_time_constant",
                f"at least one period, a number in [{self.period:.3g}, {MAX_DURATION:g}] s, "
                "or .inf (no leak)", leak)
        require(in_range(self.coulomb_friction_fraction, 0.0, 1.0, open_high=True),
                f"{path}.coulomb_friction_fraction",
                "a fraction of the effort limit in [0, 1)", self.coulomb_friction_fraction)
        require_number(f"{path}.friction_velocity_scale", self.friction_velocity_scale, 1e-4,
                       10.0, "rad/s")
        positions = self.nominal_positions
        if not (isinstance(positions, (list, tuple)) and len(positions) == 0):
            size = len(positions) if isinstance(positions, (list, tuple)) else None
            require_vector(f"{path}.nominal_positions", positions, size,
                           low=-MAX_JOINT_POSITION, high=MAX_JOINT_POSITION, unit="rad (or m)")
