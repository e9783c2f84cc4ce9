"""Fixtures, projections (eqs. 2-4), pose error (eqs. 10-13) and deviation error (eq. 14)."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix

from vfdrake.core.fixtures import (
    VirtualFixture,
    deviation_error,
    pose_error,
    projection_matrices,
)

finite = st.floats(-1.0, 1.0, allow_nan=False)
vector3 = st.tuples(finite, finite, finite).map(np.array)
angle = st.floats(-np.pi, np.pi, allow_nan=False)
rotation = st.tuples(angle, angle, angle).map(lambda rpy: RotationMatrix(RollPitchYaw(rpy)))


def independent(vectors):
    return not vectors or np.linalg.svd(np.column_stack(vectors), compute_uv=False)[-1] > 0.1


unit_sets = st.lists(vector3, max_size=3).filter(independent)
fixtures = st.builds(VirtualFixture, unit_sets, unit_sets,
                     st.sampled_from(["world", "target", "tcp"]))
poses = st.builds(RigidTransform, rotation, vector3)


@given(fixtures, poses, poses)
def test_projections_are_complementary_orthogonal_projectors(fixture, X_WT, X_WC):
    D = fixture.direction_matrix(X_WT, X_WC)
    P_U, P_V = projection_matrices(D)
    rank = len(fixture.linear) + len(fixture.angular)
    np.testing.assert_allclose(P_U, P_U.T, atol=1e-10)
    np.testing.assert_allclose(P_U @ P_U, P_U, atol=1e-9)
    np.testing.assert_allclose(P_U + P_V, np.eye(6), atol=1e-12)
    assert np.trace(P_U) == pytest.approx(rank, abs=1e-9)
    np.testing.assert_allclose(P_U @ D, D, atol=1e-9)


@given(fixtures, poses, st.lists(finite, min_size=36, max_size=36))
def test_projection_does_not_depend_on_the_basis(fixture, X_W, mixing):
    D = fixture.direction_matrix(X_W, X_W)
    m = D.shape[1]
    M = np.eye(m) + 0.3 * np.reshape(mixing, (6, 6))[:m, :m]
    k = len(fixture.angular)
    M[:k, k:] = 0.0  # mix angular with angular and linear with linear units only
    M[k:, :k] = 0.0
    if m and abs(np.linalg.det(M)) < 0.1:
        return
    np.testing.assert_allclose(projection_matrices(D @ M)[0], projection_matrices(D)[0],
                               atol=1e-8)


def test_empty_direction_matrix_gives_zero_P_U():
    P_U, P_V = projection_matrices(np.zeros((6, 0)))
    np.testing.assert_array_equal(P_U, np.zeros((6, 6)))
    np.testing.assert_array_equal(P_V, np.eye(6))


def test_direction_matrix_is_in_drake_order_and_follows_its_frame():
    fixture = VirtualFixture(linear=[[0, 2, 0]], angular=[[0, 0, 1]], frame="tcp")
    X_WC = RigidTransform(RotationMatrix.MakeXRotation(np.pi / 2), [1, 2, 3])
    D = fixture.direction_matrix(RigidTransform(), X_WC)
    np.testing.assert_allclose(D[:, 0], [0, -1, 0, 0, 0, 0], atol=1e-12)  # z_C in W, angular
    np.testing.assert_allclose(D[:, 1], [0, 0, 0, 0, 0, 1], atol=1e-12)  # y_C in W, linear


@given(poses, poses)
def test_pose_error_drives_C_to_T_from_any_orientation(X_WT, X_WC):
    k, dt = 5.0, 0.01
    for _ in range(300):
        e = pose_error(X_WT, X_WC)
        step = RigidTransform(RotationMatrix(_exp(k * dt * e[:3])), np.zeros(3))
        X_WC = RigidTransform(step.rotation().multiply(X_WC.rotation()),
                              X_WC.translation() + k * dt * e[3:])
    assert np.linalg.norm(pose_error(X_WT, X_WC)) < 1e-5


def _exp(rotation_vector):
    angle = np.linalg.norm(rotation_vector)
    if angle < 1e-15:
        return RotationMatrix()
    return RotationMatrix(AngleAxis(angle, rotation_vector / angle))


def test_pose_error_matches_the_definition():
    R_WC = RotationMatrix(RollPitchYaw(0.3, -0.2, 0.1))
    e_r = np.array([0.2, -0.1, 0.4])
    X_WT = RigidTransform(_exp(e_r).multiply(R_WC), [1.0, 0.5, 0.0])
    e = pose_error(X_WT, RigidTransform(R_WC, [0.9, 0.5, 0.2]))
    np.testing.assert_allclose(e, np.concatenate((e_r, [0.1, 0.0, -0.2])), atol=1e-12)


@given(rotation, rotation, st.sampled_from([0.0, np.pi - 1e-9, np.pi]))
def test_pose_error_matches_drakes_quaternion_at_any_angle(R_WT, R_WC, half_turn):
    """e_r equals the rotation vector of Drake's R_WT R_WC^T quaternion (hemisphere w >= 0),
    also for (near) half turns about each axis, where every branch of the conversion runs."""
    for axis in np.eye(3):
        R_T = RotationMatrix(AngleAxis(half_turn, axis)).multiply(R_WC) if half_turn else R_WT
        q = R_T.multiply(R_WC.inverse()).ToQuaternion().wxyz()
        q = q if q[0] >= 0 else -q
        angle = 2 * np.arctan2(np.linalg.norm(q[1:]), q[0])
        axis_angle = q[1:] * angle / max(np.sin(angle / 2), 1e-300)
        e_r = pose_error(RigidTransform(R_T, np.zeros(3)), RigidTransform(R_WC, np.zeros(3)))[:3]
        if abs(angle - np.pi) > 1e-6:  # (a half turn's sign is arbitrary)
            np.testing.assert_allclose(e_r, axis_angle, atol=1e-9)
        assert np.linalg.norm(e_r) == pytest.approx(angle, abs=1e-7)


@pytest.mark.parametrize("order", ["tilt_then_pivot", "pivot_then_tilt"])
def test_deviation_error_is_exact_for_a_full_pivot_with_a_small_tilt(order):
    # Paper sec. 5.2.2: pivot 360 deg about world z while the tool keeps its inclination.
    fixture = VirtualFixture(angular=[[0, 0, 1]], frame="world")
    R_WT = RotationMatrix(RollPitchYaw(np.radians([45, 0, 0])))
    X_WT = RigidTransform(R_WT, [0.6, 0.0, 0.5])
    tilt, tilt_axis = 0.01, np.array([1.0, 1.0, 0.0]) / np.sqrt(2)
    for pivot in np.radians(np.arange(-360, 361, 7.5)):
        R_pivot, R_tilt = RotationMatrix.MakeZRotation(pivot), _exp(tilt * tilt_axis)
        R = R_tilt.multiply(R_pivot) if order == "tilt_then_pivot" else R_pivot.multiply(R_tilt)
        X_WC = RigidTransform(R.multiply(R_WT), X_WT.translation())
        e_V = deviation_error(fixture, X_WT, X_WC)
        assert np.linalg.norm(e_V[:3]) == pytest.approx(tilt, abs=1e-12)
        assert e_V[2] == pytest.approx(0.0, abs=1e-12)  # nothing along the free axis
        np.testing.assert_array_equal(e_V[3:], 0.0)


def test_literal_eq14_would_show_a_spurious_error_near_a_half_turn():
    """Why deviation_error is not P_V e: the log map tilts its axis by tilt / sin(angle / 2),
    so its projection overstates a tilt by up to pi/2 near a half turn."""
    fixture = VirtualFixture(angular=[[0, 0, 1]])
    R_WC = _exp([0.01, 0, 0]).multiply(RotationMatrix.MakeZRotation(np.radians(179.9)))
    X_WT, X_WC = RigidTransform(), RigidTransform(R_WC, np.zeros(3))
    P_V = projection_matrices(fixture.direction_matrix(X_WT, X_WC))[1]
    literal = np.linalg.norm((P_V @ pose_error(X_WT, X_WC))[:3])
    assert literal > 1.5 * 0.01
    assert np.linalg.norm(deviation_error(fixture, X_WT, X_WC)[:3]) == pytest.approx(0.01)


@given(fixtures, poses, poses)
def test_deviation_error_lies_in_V_and_vanishes_for_motion_along_U(fixture, X_WT, X_WC):
    e_V = deviation_error(fixture, X_WT, X_WC)
    P_V = projection_matrices(fixture.direction_matrix(X_WT, X_WC))[1]
    np.testing.assert_allclose(P_V @ e_V, e_V, atol=1e-9)
    # Moving C from T only along U leaves no deviation (world-fixed fixtures).
    world = VirtualFixture(fixture.linear, fixture.angular, "world")
    D = world.direction_matrix(X_WT, X_WT)
    motion = D @ np.linspace(0.2, 0.9, D.shape[1]) if len(world.angular) < 2 else None
    if motion is not None:
        X_WC_on = RigidTransform(_exp(motion[:3]).multiply(X_WT.rotation()),
                                 X_WT.translation() + motion[3:])
        np.testing.assert_allclose(deviation_error(world, X_WT, X_WC_on), 0.0, atol=1e-9)


@given(poses, poses)
def test_deviation_error_correction_reaches_the_fixture(X_WT, X_WC):
    """w = k e_Vr (and v = k e_Vp) brings C onto the fixture's orbit of T."""
    fixture = VirtualFixture(linear=[[1, 0, 0]], angular=[[0, 1, 1]], frame="target")
    k, dt = 5.0, 0.01
    for _ in range(300):
        e_V = deviation_error(fixture, X_WT, X_WC)
        X_WC = RigidTransform(_exp(k * dt * e_V[:3]).multiply(X_WC.rotation()),
                              X_WC.translation() + k * dt * e_V[3:])
    assert np.linalg.norm(deviation_error(fixture, X_WT, X_WC)) < 1e-5


@pytest.mark.parametrize("kwargs, message", [
    (dict(linear=[[0, 0, 0]]), r"VirtualFixture\.linear\[0\]: expected a finite non-zero"),
    (dict(angular=[[1, 0, 0], [0, np.nan, 1]]), r"angular\[1\]: expected a finite non-zero"),
    (dict(linear=[[1, 0, 0], [2, 0, 0]]), r"linear: expected linearly independent units"),
    (dict(angular=[[1, 0]]), r"angular\[0\]: expected a finite non-zero 3-vector"),
    (dict(linear=[[1, 0, 0]] * 4), r"linear: expected at most 3 units"),
    (dict(frame="tool"), r"VirtualFixture\.frame: expected one of"),
    (dict(linear=[["a", 0, 0]]), r"linear: expected a list of 3-vectors"),
])
def test_bad_fixture_raises_naming_the_unit(kwargs, message):
    with pytest.raises(ValueError, match=message):
        VirtualFixture(**kwargs)


def test_projection_rejects_a_wrong_shape():
    with pytest.raises(ValueError, match=r"shape \(6, m\)"):
        projection_matrices(np.zeros((3, 1)))


@given(fixtures, poses, poses)
def test_fast_projection_equals_eq3(fixture, X_WT, X_WC):
    np.testing.assert_allclose(
        fixture.projection(X_WT, X_WC),
        projection_matrices(fixture.direction_matrix(X_WT, X_WC))[0], atol=1e-12)


def test_fixtures_compare_by_value_with_normalised_units():
    assert VirtualFixture(linear=[[0, 2, 0]]) == VirtualFixture(linear=[(0.0, 1.0, 0.0)])
    assert VirtualFixture(angular=[[0, 0, 1]]) != VirtualFixture(angular=[[0, 0, 1]], frame="tcp")
