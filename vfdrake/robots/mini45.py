"""ATI mini45 six-axis F/T sensor: datasheet constants, ADC and calibration matrix.

Pure numpy, no Drake systems. Every wrench here is in Drake order, rotational first,
``[tau_x, tau_y, tau_z, f_x, f_y, f_z]`` in N*m and N, at the sensor's measuring frame S and
expressed in S. ATI's own files list forces first: the rows below are reordered accordingly.

Sources: /work/shared/reference/pa10-and-mini45-parameters.md ("the sheet"); values not on
the sheet are marked (est).
"""

import numpy as np

from vfdrake.config import sensing

MASS = 0.0917  # kg, sheet (mini45 datasheet)

# SI-145-5 calibration range, [tau; f] order (sheet); the noise and drift figures are the
# simulated sensor's defaults, in vfdrake.config.sensing (FTSensorParams).
CALIBRATION_RANGE = np.array(sensing.CALIBRATION_RANGE)
NOISE_STD = sensing.NOISE_STD
SLOW_NOISE_STD = sensing.SLOW_NOISE_STD
DRIFT_RATE = sensing.DRIFT_RATE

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

def wrench_from_voltages(voltages, calibration=CALIBRATION):
    """Returns the wrench [tau; f] (N*m, N) at S in S for gauge voltages (V), shape (..., 6)."""
    return np.asarray(voltages, dtype=float) @ np.asarray(calibration).T


