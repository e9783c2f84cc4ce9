"""Configs of the force/torque chain: the simulated mini45, the 200 Hz preprocessing, the tool.

Wrench-sized lists are in Drake order ``[tau_x, tau_y, tau_z, f_x, f_y, f_z]`` (N*m, N), at the
sensor frame S, expressed in S. Sources: /work/shared/reference/pa10-and-mini45-parameters.md
("the sheet"); values not on the sheet are marked (est). The mini45's calibration matrix and
ADC are in ``vfdrake.robots.mini45``.
"""

import dataclasses

from vfdrake.config.checked import Checked
from vfdrake.config.timing import CONTROLLER_PERIOD, SERVO_PERIOD
from vfdrake.core.checks import (
    require,
    require_int,
    require_period,
    require_positive,
    require_vector,
)

# SI-145-5 calibration range, [tau; f] order: +-5 N*m, +-145 N Fx/Fy, +-290 N Fz (sheet).
CALIBRATION_RANGE = [5.0, 5.0, 5.0, 145.0, 145.0, 290.0]

# Noise at 2 kHz, 1 sigma (sheet, SI-145-5): Txy 0.53 mN*m, Tz 0.50 mN*m, Fx 0.020 N,
# Fy 0.019 N, Fz 0.050 N.
NOISE_STD = [0.53e-3, 0.53e-3, 0.50e-3, 0.020, 0.019, 0.050]
# Part of that noise that averaging does not remove: after 0.1 s of averaging the sheet
# reports 0.003 / 0.004 / 0.016 N (Fx, Fy, Fz), far above white noise's sigma/sqrt(200).
# Modelled as first-order (AR(1)) noise with a 1 s time constant (est); torques scaled
# like Fx (est).
SLOW_NOISE_STD = [0.08e-3, 0.08e-3, 0.08e-3, 0.003, 0.004, 0.016]
SLOW_NOISE_TIME_CONSTANT = 1.0  # s (est)

# Zero drift (sheet): Fz moved 0.115 N in 4 min; torque about 1.2 mN*m/min. Fx, Fy (est)
# as Fz.
DRIFT_RATE = [1.2e-3 / 60, 1.2e-3 / 60, 1.2e-3 / 60, 0.115 / 240, 0.115 / 240, 0.115 / 240]


@dataclasses.dataclass
class FTSensorParams(Checked):
    """Configuration of the simulated mini45 (``vfdrake.systems.FTSensor``).

    Args:
        sample_period: ADC sampling period, s; defaults to the PA10 servo rate, 1/1538 s.
        seed: seed of the noise and of the initial bias; equal seeds give equal runs.
        noise_std: white noise per sample, 1 sigma, N*m and N (sheet, 2 kHz figures).
        slow_noise_std: stationary 1 sigma of the slow AR(1) noise, N*m and N (sheet, est).
        slow_noise_time_constant: correlation time of the slow noise, s (est), at least
            sample_period.
        initial_bias_std: 1 sigma of the zero offset the sensor starts with, N*m and N (est:
            strain-gauge offsets are arbitrary until biased).
        drift_rate: linear drift of the zero offset, N*m/s and N/s (sheet).
        calibration_range: |wrench| per axis above which a sample is flagged saturated,
            N*m and N (SI-145-5, sheet).
    """

    sample_period: float = SERVO_PERIOD
    seed: int = 0
    noise_std: list[float] = dataclasses.field(default_factory=lambda: list(NOISE_STD))
    slow_noise_std: list[float] = dataclasses.field(default_factory=lambda: list(SLOW_NOISE_STD))
    slow_noise_time_constant: float = SLOW_NOISE_TIME_CONSTANT
    initial_bias_std: list[float] = dataclasses.field(
        default_factory=lambda: [0.05, 0.05, 0.05, 2.0, 2.0, 2.0])
    drift_rate: list[float] = dataclasses.field(default_factory=lambda: list(DRIFT_RATE))
    calibration_range: list[float] = dataclasses.field(
        default_factory=lambda: list(CALIBRATION_RANGE))

    def check(self, path):
        require_period(f"{path}.sample_period", self.sample_period)
        require_int(f"{path}.seed", self.seed)
        require_positive(f"{path}.slow_noise_time_constant", self.slow_noise_time_constant)
        require(self.slow_noise_time_constant >= self.sample_period,
                f"{path}.slow_noise_time_constant",
                f"at least sample_period = {self.sample_period:.4g} s (faster noise is white)",
                self.slow_noise_time_constant)
        for name in ("noise_std", "slow_noise_std", "initial_bias_std", "calibration_range"):
            require_vector(f"{path}.{name}", getattr(self, name), 6, nonnegative=True)
        require_vector(f"{path}.drift_rate", self.drift_rate, 6)


@dataclasses.dataclass
class FTPreprocessorParams(Checked):
    """Configuration of ``FTPreprocessor``. All thresholds (est) unless stated.

    "Not held" (for drift compensation): the hand-wrench estimate at S (after bias and tool
    gravity, filtered) stays below ``drift_force_threshold`` and ``drift_torque_threshold``
    and every joint speed below ``drift_velocity_threshold`` for ``drift_hold_time``. While
    not held the bias follows the residual with time constant ``drift_time_constant``. A
    steady push smaller than the thresholds with the robot still is indistinguishable from
    drift and is slowly absorbed: keep the thresholds near the deadband.

    Args:
        period: controller period, s (paper: 200 Hz).
        bias_time: start-up time over which the bias is averaged, nobody touching the handle,
            s; the output is zero meanwhile.
        filter_cutoff: first-order low-pass cutoff, Hz (voluntary motion < 5 Hz, sheet).
        deadband_force: force deadband on |f|, N (continuous: |f| shrinks by this much).
        deadband_torque: torque deadband on |tau|, N*m (continuous, as the force).
        drift_force_threshold: |f| below which the handle may be "not held", N.
        drift_torque_threshold: |tau| below which the handle may be "not held", N*m.
        drift_velocity_threshold: max |v_i| of the robot below which it counts as still,
            rad/s (or m/s for prismatic joints).
        drift_hold_time: how long the conditions must hold before the bias tracks, s.
        drift_time_constant: bias-tracking time constant while not held, s; 0 disables
            drift compensation.
        stale_cycles: consecutive ticks with no new sensor sample that set STALE (the first
            tick, at t = 0, never has one; 2 means 10 ms at 200 Hz).
    """

    period: float = CONTROLLER_PERIOD
    bias_time: float = 0.25
    filter_cutoff: float = 10.0
    deadband_force: float = 0.3
    deadband_torque: float = 0.02
    drift_force_threshold: float = 0.5
    drift_torque_threshold: float = 0.03
    drift_velocity_threshold: float = 0.005
    drift_hold_time: float = 1.0
    drift_time_constant: float = 5.0
    stale_cycles: int = 2

    def check(self, path):
        require_period(f"{path}.period", self.period)
        require_positive(f"{path}.filter_cutoff", self.filter_cutoff)
        for name in ("bias_time", "deadband_force", "deadband_torque", "drift_force_threshold",
                     "drift_torque_threshold", "drift_velocity_threshold", "drift_hold_time",
                     "drift_time_constant"):
            require_positive(f"{path}.{name}", getattr(self, name), allow_zero=True)
        require_int(f"{path}.stale_cycles", self.stale_cycles, low=1)


@dataclasses.dataclass
class ToolParams(Checked):
    """The tool (handle) carried by the F/T sensor.

    Args:
        mass: tool mass beyond the sensor's measuring face, kg (default: the PA10 model's
            handle, 0.45 kg, est).
        p_SScm: the tool's centre of mass in S, m (default 70 mm along z of S, est).
    """

    mass: float = 0.45
    p_SScm: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 0.07])

    def check(self, path):
        require_positive(f"{path}.mass", self.mass, allow_zero=True)
        require_vector(f"{path}.p_SScm", self.p_SScm, 3)
