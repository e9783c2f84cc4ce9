"""Metrics of eq. 19 (vfdrake.core.metrics)."""

import numpy as np
import pytest

from vfdrake.core.metrics import error_norms, settling_time, trial_metrics


def test_error_norms_split_rotation_and_position_rows():
    e_V = np.array([[0.0, 0.03], [0.0, 0.04], [0.0, 0.0], [0.003, 0.0], [0.004, 0.0], [0, 0]])
    position, orientation = error_norms(e_V)
    np.testing.assert_allclose(position, [0.005, 0.0])
    np.testing.assert_allclose(orientation, [0.0, 0.05])


def test_trial_metrics_are_means_in_mm_and_deg_and_settling_time():
    times = np.linspace(0.0, 1.0, 11)
    e_V = np.zeros((6, 11))
    e_V[5] = 0.006 * np.exp(-5.0 * times)  # 6 mm decaying along z
    e_V[2] = np.deg2rad(0.5)
    metrics = trial_metrics(times, e_V)
    assert metrics["mean_position_error_mm"] == pytest.approx(np.mean(6.0 * np.exp(-5 * times)))
    assert metrics["mean_orientation_error_deg"] == pytest.approx(0.5)
    assert metrics["max_position_error_mm"] == pytest.approx(6.0)
    # exp(-5 t) <= 0.1 first at t = 0.5 on this grid (exp(-2.5) = 0.082).
    assert metrics["position_settling_time_s"] == pytest.approx(0.5)


def test_settling_time_is_inf_when_the_error_never_settles():
    assert settling_time([0.0, 1.0, 2.0], [1.0, 0.5, 2.0], 0.8) == float("inf")
    assert settling_time([0.0, 1.0, 2.0], [0.1, 0.5, 0.2], 0.8) == 0.0


def test_bad_shape_is_a_clear_error():
    with pytest.raises(ValueError, match=r"\(6, N\)"):
        error_norms(np.zeros((3, 5)))
