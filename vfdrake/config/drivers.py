"""Config of the joint velocity drivers (``vfdrake.systems.JointVelocityServo``)."""

import dataclasses
import math

from vfdrake.config.checked import Checked
from vfdrake.config.timing import SERVO_PERIOD
from vfdrake.core.checks import (
    require,
    require_choice,
    require_period,
    require_positive,
    require_vector,
)


@dataclasses.dataclass
class JointVelocityServoParams(Checked):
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
    period: float = SERVO_PERIOD
    nominal_positions: list[float] = dataclasses.field(default_factory=list)

    def check(self, path):
        require_period(f"{path}.period", self.period)
        quarter_nyquist = 0.25 * 0.5 / self.period
        require(_is_between(self.bandwidth_hz, 0.0, quarter_nyquist), f"{path}.bandwidth_hz",
                f"a number in (0, {quarter_nyquist:.0f}) Hz (a quarter of the Nyquist "
                "frequency)", self.bandwidth_hz)
        require_choice(f"{path}.dead_time_cycles", self.dead_time_cycles, (0, 1, 2))
        require_positive(f"{path}.tracking_time_constant", self.tracking_time_constant)
        require(self.tracking_time_constant >= self.period, f"{path}.tracking_time_constant",
                f"at least one period ({self.period:.3g} s)", self.tracking_time_constant)
        require(_is_number_or_inf(self.integral_leak_time_constant)
                and self.integral_leak_time_constant >= self.period,
                f"{path}.integral_leak_time_constant",
                f"at least one period ({self.period:.3g} s), or .inf",
                self.integral_leak_time_constant)
        require(_is_between(self.coulomb_friction_fraction, 0.0, 1.0, closed_low=True),
                f"{path}.coulomb_friction_fraction",
                "a fraction of the effort limit in [0, 1)", self.coulomb_friction_fraction)
        require_positive(f"{path}.friction_velocity_scale", self.friction_velocity_scale)
        if self.nominal_positions:
            require_vector(f"{path}.nominal_positions", self.nominal_positions,
                           len(self.nominal_positions))


def _is_number_or_inf(value):
    return isinstance(value, (int, float)) and not isinstance(value, bool) and not (
        math.isnan(value) or value == -math.inf)


def _is_between(value, low, high, closed_low=False):
    """low < value < high (low <= value with ``closed_low``), for a finite number."""
    return (isinstance(value, (int, float)) and not isinstance(value, bool)
            and math.isfinite(value) and (low <= value if closed_low else low < value)
            and value < high)
