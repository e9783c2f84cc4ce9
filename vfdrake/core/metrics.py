"""Error metrics of the paper's experiments (eq. 19), pure numpy.

The deviation error e_V (Drake order ``[e_Vr; e_Vp]``, in W, rad and m) comes in as the
controller's logged ``e_V``: an array of shape (6, N), one column per sample, as Drake's
VectorLog stores it.
"""

import numpy as np


def error_norms(e_V):
    """Eq. 19: returns (|e_Vp| in m, |e_Vr| in rad), each of shape (N,), for e_V (6, N)."""
    e_V = np.asarray(e_V, dtype=float)
    if e_V.ndim != 2 or e_V.shape[0] != 6:
        raise ValueError(f"e_V must have shape (6, N) (rows [e_Vr; e_Vp]), got {e_V.shape}")
    return np.linalg.norm(e_V[3:], axis=0), np.linalg.norm(e_V[:3], axis=0)


def settling_time(times, error, threshold):
    """First time after which ``error`` stays at or below ``threshold``; inf if it never does.

    Args:
        times: sample times (N,), s, increasing.
        error: error samples (N,).
        threshold: same units as ``error``.
    """
    times = np.asarray(times, dtype=float)
    above = np.flatnonzero(np.asarray(error, dtype=float) > threshold)
    if above.size == 0:
        return float(times[0])
    if above[-1] == len(times) - 1:
        return float("inf")
    return float(times[above[-1] + 1])


def trial_metrics(times, e_V, settle_fraction=0.1):
    """The per-trial figures: means over the trial of eq. 19 (as Tables I and II), maxima,
    final values, and the settling time of the position error to ``settle_fraction`` of its
    initial value (the k_d sweep's "how fast it corrects"; 0 when it starts at zero).

    Returns:
        dict of floats: mean_position_error_mm, mean_orientation_error_deg,
        max_position_error_mm, max_orientation_error_deg, final_position_error_mm,
        final_orientation_error_deg, position_settling_time_s (inf if it never settles).
    """
    position, orientation = error_norms(e_V)
    if position.size == 0:
        raise ValueError("e_V holds no samples")
    position_mm, orientation_deg = 1e3 * position, np.rad2deg(orientation)
    return {
        "mean_position_error_mm": float(np.mean(position_mm)),
        "mean_orientation_error_deg": float(np.mean(orientation_deg)),
        "max_position_error_mm": float(np.max(position_mm)),
        "max_orientation_error_deg": float(np.max(orientation_deg)),
        "final_position_error_mm": float(position_mm[-1]),
        "final_orientation_error_deg": float(orientation_deg[-1]),
        "position_settling_time_s": settling_time(times, position_mm,
                                                  settle_fraction * position_mm[0]),
    }
