"""ATI mini45 six-axis F/T sensor: constants, calibration matrix and simulation parameters.

Pure numpy, no Drake systems. Every wrench here is in Drake order, rotational first,
``[tau_x, tau_y, tau_z, f_x, f_y, f_z]`` in N*m and N, at the sensor's measuring frame S and
expressed in S. ATI's own files list forces first: the rows below are reordered accordingly.

Sources: /work/shared/reference/pa10-and-mini45-parameters.md ("the sheet"); values not on
the sheet are marked (est).
"""

import dataclasses
import typing

import numpy as np

from vfdrake.core.checks import require_positive, require_vector

MASS = 0.0917  # kg, sheet (mini45 datasheet)

# SI-145-5 calibration range, [tau; f] order: +-5 N*m, +-145 N Fx/Fy, +-290 N Fz (sheet).
CALIBRATION_RANGE = np.array([5.0, 5.0, 5.0, 145.0, 145.0, 290.0])

ADC_BITS = 16  # sheet ("16-bit ADC on +-10 V", issue 4)
ADC_FULL_SCALE = 10.0  # V, gauge outputs are +-10 V (sheet)
ADC_LSB = 2.0 * ADC_FULL_SCALE / 2**ADC_BITS  # V per count, 0.305 mV
ADC_MIN_COUNT = -(2 ** (ADC_BITS - 1))
ADC_MAX_COUNT = 2 ** (ADC_BITS - 1) - 1

# Calibration matrix: wrench [tau; f] (N*m, N) = CALIBRATION @ gauge voltages (V).
# Shaped like a mini45's: three spokes at 90, 210, 330 deg, each carrying an axial-bending
# gauge (0, 2, 4: Fz, Tx, Ty) and a tangential one (1, 3, 5: Fx, Fy, Tz), with small
# cross-couplings. The Fz row is the sheet's example row; the others are (est), sized so
# that the sheet's gauge noise (0.62-0.92 mV) gives the sheet's per-axis noise. Condition
# number 1.55 after scaling the rows by CALIBRATION_RANGE (90 unscaled, mixed units).
CALIBRATION = np.array([
    [0.58, 0.02, -0.29, -0.01, -0.30, 0.03],  # tau_x
    [0.01, -0.02, 0.50, 0.01, -0.51, -0.02],  # tau_y
    [0.02, 0.39, -0.01, 0.38, 0.02, 0.39],  # tau_z
    [0.3, -22.1, -0.6, 11.2, 0.4, 10.9],  # f_x
    [-0.2, 0.5, 0.9, -19.1, -0.7, 19.0],  # f_y
    [34.4, 1.7, 33.7, 1.5, 33.6, 1.2],  # f_z (sheet's example row)
])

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


def wrench_from_voltages(voltages, calibration=CALIBRATION):
    """Returns the wrench [tau; f] (N*m, N) at S in S for gauge voltages (V), shape (..., 6)."""
    return np.asarray(voltages, dtype=float) @ np.asarray(calibration).T


@dataclasses.dataclass
class FTSensorParams:
    """Configuration of the simulated mini45 (``vfdrake.systems.FTSensor``).

    Wrench-sized lists are in Drake order ``[tau_x, tau_y, tau_z, f_x, f_y, f_z]``, at S in S.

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

    sample_period: float = 1.0 / 1538.0
    seed: int = 0
    noise_std: typing.List[float] = dataclasses.field(default_factory=lambda: list(NOISE_STD))
    slow_noise_std: typing.List[float] = dataclasses.field(
        default_factory=lambda: list(SLOW_NOISE_STD))
    slow_noise_time_constant: float = SLOW_NOISE_TIME_CONSTANT
    initial_bias_std: typing.List[float] = dataclasses.field(
        default_factory=lambda: [0.05, 0.05, 0.05, 2.0, 2.0, 2.0])
    drift_rate: typing.List[float] = dataclasses.field(default_factory=lambda: list(DRIFT_RATE))
    calibration_range: typing.List[float] = dataclasses.field(
        default_factory=lambda: list(CALIBRATION_RANGE))

    def __post_init__(self):
        self.validate()

    def validate(self):
        """Raises ValueError naming the first bad field (also call after YAML loading)."""
        require_positive("FTSensorParams.sample_period", self.sample_period)
        if not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"seed must be an int >= 0, got {self.seed!r}")
        if not (np.isfinite(self.slow_noise_time_constant)
                and self.slow_noise_time_constant >= self.sample_period):
            raise ValueError("slow_noise_time_constant must be a float >= sample_period (s; "
                             f"faster noise is white), got {self.slow_noise_time_constant!r}")
        for name in ("noise_std", "slow_noise_std", "initial_bias_std", "calibration_range"):
            require_vector(f"FTSensorParams.{name}", getattr(self, name), 6, nonnegative=True)
        require_vector("FTSensorParams.drift_rate", self.drift_rate, 6)
