"""The tool on the F/T sensor: its parameters and their identification by least squares.

Model of a static reading of the sensor (wrench the tool exerts on the sensor, at S in S,
Drake order [tau; f]) at orientation R_WS, with g_S = R_WS^T g_W:

    f_S   = bias_f   + m g_S
    tau_S = bias_tau + p_SScm x (m g_S)

linear in (m p_SScm, m, bias): 6 equations per orientation, 10 unknowns. Three orientations
whose gravity directions in S span 3-D make it well posed.
"""

import numpy as np

from vfdrake.config import ToolParams
from vfdrake.core.spatial import cross3, cross3_floats, skew

STANDARD_GRAVITY_W = np.array([0.0, 0.0, -9.81])  # m/s^2, as MultibodyPlant's default


def gravity_wrench_S(tool, R_SW, gravity_W=STANDARD_GRAVITY_W):
    """Returns the wrench [tau; f] the tool's weight exerts on the sensor, at S in S.

    Args:
        tool: ToolParams.
        R_SW: 3x3 rotation matrix (numpy) from W to S.
        gravity_W: gravity acceleration in W, m/s^2.
    """
    f = tool.mass * (R_SW @ gravity_W)
    return np.concatenate([cross3(tool.p_SScm, f), f])


def identify_tool(R_WS_list, wrenches_S, gravity_W=STANDARD_GRAVITY_W):
    """Estimates tool mass, centre of mass and sensor bias from static readings.

    Call it after changing the tool: hold the robot still at three or more orientations
    (nobody touching the handle), average the sensor's wrench (C @ mean voltages) at each,
    and pass the orientations and averages. Feed the result to ``FTPreprocessor`` as its
    ``tool``; the bias is informative (the preprocessor re-estimates it at start-up).

    Args:
        R_WS_list: N >= 3 rotations of S in W (RotationMatrix or 3x3 arrays).
        wrenches_S: N x 6 measured wrenches [tau; f] at S in S, N*m and N.
        gravity_W: gravity acceleration in W, m/s^2.

    Returns:
        (ToolParams, bias): the tool and the sensor's zero offset (6,), [tau; f].

    Raises:
        ValueError: fewer than 3 orientations, mismatched sizes, non-finite data, or
            orientations whose gravity directions do not span 3-D.
    """
    rotations = [np.asarray(R.matrix() if hasattr(R, "matrix") else R, dtype=float)
                 for R in R_WS_list]
    wrenches = np.asarray(wrenches_S, dtype=float)
    if len(rotations) < 3 or wrenches.shape != (len(rotations), 6):
        raise ValueError("identify_tool needs N >= 3 rotations and an N x 6 array of "
                         f"wrenches_S, got {len(rotations)} and shape {wrenches.shape}")
    if not np.all(np.isfinite(wrenches)) or any(R.shape != (3, 3) for R in rotations):
        raise ValueError("R_WS_list must hold 3x3 rotations and wrenches_S finite values")
    rows = []
    for R_WS in rotations:
        g_S = R_WS.T @ np.asarray(gravity_W, dtype=float)
        # unknowns x = [m p_SScm (3), m, bias_tau (3), bias_f (3)]
        torque_rows = np.hstack([-skew(g_S), np.zeros((3, 1)), np.eye(3), np.zeros((3, 3))])
        force_rows = np.hstack([np.zeros((3, 3)), g_S[:, None], np.zeros((3, 3)), np.eye(3)])
        rows.append(np.vstack([torque_rows, force_rows]))
    A = np.vstack(rows)
    x, _, rank, _ = np.linalg.lstsq(A, wrenches.reshape(-1), rcond=None)
    if rank < 10:
        raise ValueError("the orientations' gravity directions in S do not span 3-D: use "
                         "three or more orientations with independent tool axes")
    mass = x[3]
    if mass <= 0:
        raise ValueError(f"identified mass {mass:.4g} kg is not positive: check the data")
    return ToolParams(mass=float(mass), p_SScm=list(x[:3] / mass)), x[4:]


def gravity_wrench_S_of_rows(tool, R_WS, gravity_W) -> list[float]:
    """``gravity_wrench_S`` on floats: R_WS as three rows (lists of >= 3 floats, e.g. the
    rows of ``RigidTransform.GetAsMatrix34().tolist()``), gravity_W as 3 floats; returns
    [tau; f] as a list. The same values as ``gravity_wrench_S(tool, R_WS.T, gravity_W)``
    within rounding (bit-identical when gravity_W has two zero components)."""
    gx, gy, gz = gravity_W
    r0, r1, r2 = R_WS
    m = tool.mass
    f = [m * (r0[j] * gx + r1[j] * gy + r2[j] * gz) for j in range(3)]
    return cross3_floats(tool.p_SScm, f) + f
