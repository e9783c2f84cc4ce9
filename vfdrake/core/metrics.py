"""Error metrics of the paper's experiments (eq. 19), their readings and their spread over
seeds, pure numpy.

The deviation error e_V (Drake order ``[e_Vr; e_Vp]``, in W, rad and m) comes in as the
controller's logged ``e_V``: an array of shape (6, N), one column per sample, as Drake's
VectorLog stores it.

Readings the paper leaves open (``reading_metrics``), for the report only (the controller
always uses the rotation angle and the swing-twist deviation, ``vfdrake.core.fixtures``):

- eqs. 12-13 literally: the quaternion is written ``[cos phi, e' sin phi]`` and ``e_r = phi
  e'``, so phi is *half* the rotation angle; the code's e_r is the rotation vector (the whole
  angle). The half-angle reading halves every orientation error exactly.
- eq. 14 literally: ``e_V = P_V [e_r; e_p]``, a projection of the log map; the code's e_Vr is
  a swing-twist decomposition (exact for any rotation along U, see ``deviation_error``). The
  two differ only when the fixture has angular units (for a translational fixture the
  rotational block of P_V is the identity) and most near a half turn about them.

The position part is the same in every reading (P_V is block diagonal, eq. 2).

Spread over seeds (``mean_interval``): the 95 % t-interval of the mean, ``mean +- t_{0.975,
n-1} s / sqrt(n)`` with s the sample standard deviation (ddof 1), the Student t quantile from
``student_t_quantile``.
"""

import math

import numpy as np

INTERVAL_LEVEL = 0.95
"""The confidence level of ``mean_interval``'s interval."""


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
        max_position_error_mm, max_orientation_error_deg, initial_position_error_mm,
        initial_orientation_error_deg (the first sample), final_position_error_mm,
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
        "initial_position_error_mm": float(position_mm[0]),
        "initial_orientation_error_deg": float(orientation_deg[0]),
        "final_position_error_mm": float(position_mm[-1]),
        "final_orientation_error_deg": float(orientation_deg[-1]),
        "position_settling_time_s": settling_time(times, position_mm,
                                                  settle_fraction * position_mm[0]),
    }


def path_metrics(times, progress):
    """A path trial's progress from the PathFixture's logged ``progress`` (2, N): rows arc
    length s (m) and fraction, at ``times`` (N,) s.

    Returns:
        dict of floats: path_travel_mm (the arc length travelled, sum of |ds|),
        path_progress_rate_mm_s (that over the trial's duration), path_max_fraction (the
        farthest point reached, as a fraction of the length).
    """
    progress = np.asarray(progress, dtype=float)
    travel = float(np.sum(np.abs(np.diff(progress[0])))) * 1e3
    span = float(times[-1] - times[0]) if len(times) > 1 else 0.0
    return {"path_travel_mm": travel,
            "path_progress_rate_mm_s": travel / span if span > 0.0 else 0.0,
            "path_max_fraction": float(np.max(progress[1]))}


def region_metrics(times, signed_distance):
    """A region trial's excursions from the logged ``signed_distance`` (1, N) or (N,), m (> 0
    outside), at ``times`` (N,) s, the samples equally spaced.

    Returns:
        dict of floats: region_time_outside_s (samples outside times the log period),
        region_fraction_outside, region_worst_excursion_mm (the largest distance outside,
        0 if never outside).
    """
    distance = np.asarray(signed_distance, dtype=float).ravel()
    outside = distance > 0.0
    period = float(np.mean(np.diff(times))) if len(times) > 1 else 0.0
    return {"region_time_outside_s": float(np.count_nonzero(outside)) * period,
            "region_fraction_outside": float(np.mean(outside)),
            "region_worst_excursion_mm": max(float(np.max(distance)), 0.0) * 1e3}


def projected_deviation(e, P_V):
    """Eq. 14 read literally: ``e_V = P_V e`` for each sample, in W, Drake order (6, N).

    Args:
        e: the pose error [e_r; e_p] (6, N), rad and m, in W (eqs. 10-13: e_r the rotation
            vector).
        P_V: the projection onto V (eq. 4) in W, (6, 6) for every sample or (N, 6, 6).
    """
    e = np.asarray(e, dtype=float)
    P_V = np.asarray(P_V, dtype=float)
    if e.ndim != 2 or e.shape[0] != 6:
        raise ValueError(f"e must have shape (6, N) (rows [e_r; e_p]), got {e.shape}")
    if P_V.shape not in ((6, 6), (e.shape[1], 6, 6)):
        raise ValueError(f"P_V must have shape (6, 6) or (N, 6, 6) with N = {e.shape[1]}, "
                         f"got {P_V.shape}")
    return P_V @ e if P_V.ndim == 2 else np.einsum("nij,jn->in", P_V, e)


READINGS = {
    "mean_orientation_error_deg": "rotation angle, swing-twist deviation (the code's)",
    "mean_orientation_error_half_angle_deg": "half angle (eqs. 12-13 literally), swing-twist",
    "mean_orientation_error_projection_deg": "rotation angle, P_V e_r (eq. 14 literally)",
    "mean_orientation_error_literal_deg": "half angle and P_V e_r (eqs. 12-14 literally)",
}
"""The orientation metric under each reading of eqs. 12-14: metric name -> what it reads."""


def reading_metrics(e_V, e_V_projection):
    """The mean orientation error (eq. 19, deg) under each reading of ``READINGS``.

    Args:
        e_V: the swing-twist deviation error (6, N), rad and m, as logged.
        e_V_projection: ``projected_deviation`` of the same samples (6, N).

    Returns:
        dict metric name -> float, deg; also ``max_orientation_reading_ratio``, the largest
        ratio |P_V e_r| / |e_Vr| over the samples where |e_Vr| > 1e-3 deg (1 when none is).
    """
    swing = error_norms(e_V)[1]
    projection = error_norms(e_V_projection)[1]
    # Eqs. 12-13 literally: phi in [cos phi, e' sin phi] is half the rotation angle.
    means = {"": swing, "_half_angle": 0.5 * swing, "_projection": projection,
             "_literal": 0.5 * projection}
    metrics = {f"mean_orientation_error{key}_deg": float(np.rad2deg(np.mean(norm)))
               for key, norm in means.items()}
    visible = swing > np.deg2rad(1e-3)
    ratio = projection[visible] / swing[visible]
    metrics["max_orientation_reading_ratio"] = float(np.max(ratio)) if ratio.size else 1.0
    return metrics


def student_t_quantile(probability: float, dof: int) -> float:
    """The quantile ``t_{p, dof}`` of Student's t distribution, p in (0.5, 1), dof >= 1.

    The t density's integral from 0 (trapezoids on 4096 intervals, relative error < 1e-6)
    solved for ``p - 1/2`` by bisection; e.g. ``student_t_quantile(0.975, 9)`` = 2.2622.
    """
    if not 0.5 < probability < 1.0:
        raise ValueError(f"probability: expected a number in (0.5, 1), got {probability!r}")
    if isinstance(dof, bool) or not isinstance(dof, int) or dof < 1:
        raise ValueError(f"dof: expected an integer >= 1, got {dof!r}")
    log_scale = (math.lgamma(0.5 * (dof + 1)) - math.lgamma(0.5 * dof)
                 - 0.5 * math.log(dof * math.pi))

    def mass(x):  # P(0 < T < x)
        t = np.linspace(0.0, x, 4097)
        return float(np.trapezoid(np.exp(log_scale - 0.5 * (dof + 1) * np.log1p(t * t / dof)), t))

    target, low, high = probability - 0.5, 0.0, 1.0
    while mass(high) < target:
        low, high = high, 2.0 * high
    for _ in range(50):
        middle = 0.5 * (low + high)
        low, high = (middle, high) if mass(middle) < target else (low, middle)
    return 0.5 * (low + high)


def mean_interval(values, level: float = INTERVAL_LEVEL):
    """``(mean, low, high)`` of ``values`` (a sequence of floats, e.g. one metric over seeds):
    the mean and the ``level`` t-interval of the mean, ``mean +- t_{(1 + level)/2, n-1} s /
    sqrt(n)``, s the sample standard deviation (ddof 1). Non-finite values are left out;
    (nan, nan, nan) when none is left, the interval nan when one is."""
    finite = np.asarray([v for v in values if v is not None and math.isfinite(v)], dtype=float)
    if finite.size == 0:
        return math.nan, math.nan, math.nan
    mean = float(np.mean(finite))
    if finite.size == 1:
        return mean, math.nan, math.nan
    half = (student_t_quantile(0.5 * (1.0 + level), int(finite.size - 1))
            * float(np.std(finite, ddof=1)) / math.sqrt(finite.size))
    return mean, mean - half, mean + half
