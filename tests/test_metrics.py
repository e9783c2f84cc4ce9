"""Metrics of eq. 19 (vfdrake.core.metrics)."""

import numpy as np
import pytest
from pydrake.math import RigidTransform, RotationMatrix

from vfdrake.core.fixtures import VirtualFixture, deviation_error, pose_error
from vfdrake.core.metrics import (
    error_norms,
    mean_interval,
    projected_deviation,
    reading_metrics,
    settling_time,
    student_t_quantile,
    trial_metrics,
)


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
    assert metrics["initial_position_error_mm"] == pytest.approx(6.0)
    assert metrics["final_position_error_mm"] == pytest.approx(6.0 * np.exp(-5.0))
    # exp(-5 t) <= 0.1 first at t = 0.5 on this grid (exp(-2.5) = 0.082).
    assert metrics["position_settling_time_s"] == pytest.approx(0.5)


def test_settling_time_is_inf_when_the_error_never_settles():
    assert settling_time([0.0, 1.0, 2.0], [1.0, 0.5, 2.0], 0.8) == float("inf")
    assert settling_time([0.0, 1.0, 2.0], [0.1, 0.5, 0.2], 0.8) == 0.0


def test_bad_shape_is_a_clear_error():
    with pytest.raises(ValueError, match=r"\(6, N\)"):
        error_norms(np.zeros((3, 5)))


@pytest.mark.parametrize("dof, table", [(1, 12.7062), (2, 4.3027), (4, 2.7764), (9, 2.2622),
                                        (30, 2.0423)])
def test_student_t_quantile_matches_the_tables(dof, table):
    assert student_t_quantile(0.975, dof) == pytest.approx(table, abs=1e-4)


def test_mean_interval_is_the_t_interval_of_the_mean_leaving_out_non_finite_values():
    mean, low, high = mean_interval([1.0, 2.0, 3.0, 4.0, None, float("inf")])
    half = 3.1824 * np.std([1, 2, 3, 4], ddof=1) / 2.0  # t_{0.975, 3} s / sqrt(4)
    assert mean == 2.5 and low == pytest.approx(2.5 - half, abs=1e-4)
    assert high == pytest.approx(2.5 + half, abs=1e-4)
    assert mean_interval([7.0])[0] == 7.0 and np.isnan(mean_interval([7.0])[1])
    assert np.isnan(mean_interval([None])[0])


@pytest.mark.parametrize("call, message", [
    (lambda: student_t_quantile(0.4, 3), "probability"),
    (lambda: student_t_quantile(0.975, 0), "dof"),
    (lambda: projected_deviation(np.zeros((3, 2)), np.eye(6)), r"e must have shape \(6, N\)"),
    (lambda: projected_deviation(np.zeros((6, 2)), np.eye(3)), r"P_V must have shape"),
])
def test_bad_arguments_name_the_argument(call, message):
    with pytest.raises(ValueError, match=message):
        call()


def test_readings_of_a_pivot_error_differ_only_in_orientation():
    """A half turn about the fixture's axis z plus a 0.01 rad tilt about x: the swing-twist
    deviation is the tilt alone; P_V e_r (eq. 14 literally) projects the log map, which mixes
    the twist into the tilt; the half angle halves either."""
    fixture = VirtualFixture(angular=[[0.0, 0.0, 1.0]])
    X_WC = RigidTransform()
    X_WT = RigidTransform(RotationMatrix.MakeZRotation(3.0) @ RotationMatrix.MakeXRotation(0.01),
                          [0.0, 0.0, 0.002])
    e = pose_error(X_WT, X_WC).reshape(6, 1)
    e_V = deviation_error(fixture, X_WT, X_WC).reshape(6, 1)
    P_V = np.eye(6) - fixture.projection(X_WT, X_WC)
    literal = projected_deviation(e, P_V)
    np.testing.assert_allclose(literal[3:], e_V[3:])  # position: the same in every reading
    metrics = reading_metrics(e_V, literal)
    assert metrics["mean_orientation_error_deg"] == pytest.approx(np.rad2deg(0.01), rel=1e-6)
    assert metrics["mean_orientation_error_half_angle_deg"] == pytest.approx(
        0.5 * metrics["mean_orientation_error_deg"])
    ratio = metrics["mean_orientation_error_projection_deg"] / metrics[
        "mean_orientation_error_deg"]
    assert ratio > 1.5 and metrics["max_orientation_reading_ratio"] == pytest.approx(ratio)
    assert metrics["mean_orientation_error_literal_deg"] == pytest.approx(
        0.5 * metrics["mean_orientation_error_projection_deg"])


def test_projected_deviation_takes_one_projection_per_sample():
    e = np.arange(12.0).reshape(6, 2)
    P_V = np.stack([np.eye(6), np.zeros((6, 6))])
    np.testing.assert_array_equal(projected_deviation(e, P_V), np.c_[e[:, 0], np.zeros(6)])
