"""Configs of the force/torque chain: the simulated mini45, the 200 Hz preprocessing, the tool.

Wrench-sized lists are in Drake order ``[tau_x, tau_y, tau_z, f_x, f_y, f_z]`` (N*m, N), at the
sensor frame S, expressed in S. Sources: /work/shared/reference/pa10-and-mini45-parameters.md
("the sheet"); values not on the sheet are marked (est). The mini45's calibration matrix and
ADC are in ``vfdrake.robots.mini45``.
"""

import dataclasses

from vfdrake.config.checked import Checked, check_ranges
from vfdrake.config.limits import MAX_DURATION, MAX_POSITION, MAX_SEED
from vfdrake.config.timing import CONTROLLER_PERIOD, SERVO_PERIOD
from vfdrake.core.checks import (
    in_range,
    require,
    require_int,
    require_number,
    require_period,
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

# Bounds of the per-axis lists, [tau; f] (N*m; N): generous, 10-100x any F/T sensor's figure.
MAX_NOISE = 100.0  # noise and bias 1 sigma, N*m or N
MAX_DRIFT_RATE = 10.0  # |drift|, N*m/s or N/s (the mini45's is ~5e-4 N/s)
CALIBRATION_BOUNDS = (1e-3, 1e5)  # a saturation threshold, N*m or N

# Zero drift (sheet): Fz moved 0.115 N in 4 min; torque about 1.2 mN*m/min. Fx, Fy (est)
# as Fz.
DRIFT_RATE = [1.2e-3 / 60, 1.2e-3 / 60, 1.2e-3 / 60, 0.115 / 240, 0.115 / 240, 0.115 / 240]


@dataclasses.dataclass
class FTSensorParams(Checked):
    """Configuration of the simulated mini45 (``vfdrake.systems.FTSensor``).

    Args:
        sample_period: ADC sampling period, s, in [1e-5, 1] s; defaults to the PA10 servo
            rate, 1/1538 s.
        update_period: how often the block's one event runs, s, in [sample_period, 1] s;
            defaults to the controller's 200 Hz. Every sample is still modelled (noise,
            drift, ADC, saturation per sample): the samples since the last event are
            synthesised together, each from the reaction force interpolated linearly
            between the last event and now (see FTSensor).
        seed: seed of the noise and of the initial bias, an integer in [0, 2**32 - 1];
            equal seeds give equal runs.
        noise_std: white noise per sample, 1 sigma, N*m and N (sheet, 2 kHz figures), each
            in [0, 100].
        slow_noise_std: stationary 1 sigma of the slow AR(1) noise, N*m and N (sheet, est),
            each in [0, 100].
        slow_noise_time_constant: correlation time of the slow noise, s (est), in
            [sample_period, 3600] s.
        initial_bias_std: 1 sigma of the zero offset the sensor starts with, N*m and N (est:
            strain-gauge offsets are arbitrary until biased), each in [0, 100].
        drift_rate: linear drift of the zero offset, N*m/s and N/s (sheet), each in
            [-10, 10].
        calibration_range: |wrench| per axis above which a sample is flagged saturated,
            N*m and N (SI-145-5, sheet), each in [1e-3, 1e5].
    """

    sample_period: float = SERVO_PERIOD
    update_period: float = CONTROLLER_PERIOD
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
        require_period(f"{path}.update_period", self.update_period)
        require(self.update_period >= self.sample_period * (1 - 1e-9),
                f"{path}.update_period",
                f"a period >= sample_period = {self.sample_period:.4g} s", self.update_period)
        require_int(f"{path}.seed", self.seed, 0, MAX_SEED)
        require(in_range(self.slow_noise_time_constant, self.sample_period, MAX_DURATION),
                f"{path}.slow_noise_time_constant",
                f"a number in [sample_period = {self.sample_period:.4g}, {MAX_DURATION:g}] s "
                "(faster noise is white)", self.slow_noise_time_constant)
        for name in ("noise_std", "slow_noise_std", "initial_bias_std"):
            require_vector(f"{path}.{name}", getattr(self, name), 6, low=0.0, high=MAX_NOISE)
        require_vector(f"{path}.drift_rate", self.drift_rate, 6, low=-MAX_DRIFT_RATE,
                       high=MAX_DRIFT_RATE)
        require_vector(f"{path}.calibration_range", self.calibration_range, 6,
                       low=CALIBRATION_BOUNDS[0], high=CALIBRATION_BOUNDS[1])


PREPROCESSOR_RANGES = {
    "bias_time": (0.0, 60.0, "s"),
    "filter_cutoff": (0.01, 1e4, "Hz"),
    "deadband_force": (0.0, 100.0, "N"),
    "deadband_torque": (0.0, 10.0, "N*m"),
    "drift_force_threshold": (0.0, 100.0, "N"),
    "drift_torque_threshold": (0.0, 10.0, "N*m"),
    "drift_velocity_threshold": (0.0, 10.0, "rad/s"),
    "drift_hold_time": (0.0, MAX_DURATION, "s"),
}
"""FTPreprocessorParams' number fields (but drift_time_constant) -> (low, high, unit)."""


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
        period: controller period, s (paper: 200 Hz), in [1e-5, 1] s.
        bias_time: start-up time over which the bias is averaged, nobody touching the handle,
            s, in [0, 60] s; the output is zero meanwhile.
        filter_cutoff: first-order low-pass cutoff, Hz (voluntary motion < 5 Hz, sheet), in
            [0.01, 1e4] Hz (above the clock's Nyquist frequency it passes everything).
        deadband_force: force deadband on |f|, N (continuous: |f| shrinks by this much), in
            [0, 100] N.
        deadband_torque: torque deadband on |tau|, N*m (continuous, as the force), in
            [0, 10] N*m.
        drift_force_threshold: |f| below which the handle may be "not held", N, in [0, 100].
        drift_torque_threshold: |tau| below which the handle may be "not held", N*m, in
            [0, 10].
        drift_velocity_threshold: max |v_i| of the robot below which it counts as still,
            rad/s (or m/s for prismatic joints), in [0, 10].
        drift_hold_time: how long the conditions must hold before the bias tracks, s, in
            [0, 3600].
        drift_time_constant: bias-tracking time constant while not held, s: 0 disables
            drift compensation, else in [period, 3600] s (a shorter one overshoots each tick).
        stale_cycles: consecutive ticks with no new sensor sample that set STALE (the first
            tick, at t = 0, never has one; 2 means 10 ms at 200 Hz), an integer in
            [1, 10000].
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
        check_ranges(self, path, PREPROCESSOR_RANGES)
        drift = self.drift_time_constant
        require(in_range(drift, 0.0, 0.0) or in_range(drift, self.period, MAX_DURATION),
                f"{path}.drift_time_constant",
                f"0 (no drift compensation) or a number in [period = {self.period:.4g}, "
                f"{MAX_DURATION:g}] s", drift)
        require_int(f"{path}.stale_cycles", self.stale_cycles, 1, 10000)


@dataclasses.dataclass
class ToolParams(Checked):
    """The tool (handle) carried by the F/T sensor.

    Args:
        mass: tool mass beyond the sensor's measuring face, kg (default: the PA10 model's
            handle, 0.45 kg, est), in [0, 10] kg (the PA10's payload).
        p_SScm: the tool's centre of mass in S, m (default 70 mm along z of S, est), each in
            [-10, 10] m (``MAX_POSITION``).
    """

    mass: float = 0.45
    p_SScm: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 0.07])

    def check(self, path):
        require_number(f"{path}.mass", self.mass, 0.0, 10.0, "kg")
        require_vector(f"{path}.p_SScm", self.p_SScm, 3, low=-MAX_POSITION, high=MAX_POSITION,
                       unit="m")
