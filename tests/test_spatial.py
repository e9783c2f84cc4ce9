"""vfdrake.core.spatial: the cross product, skew matrices, quaternions and rotation vectors."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from pydrake.common.eigen_geometry import AngleAxis, Quaternion
from pydrake.math import RollPitchYaw, RotationMatrix

from vfdrake.core.spatial import (
    cross3,
    quaternion_conjugate,
    quaternion_of_matrix,
    quaternion_product,
    rotation_vector,
    skew,
)

angles = st.floats(-np.pi, np.pi)


def test_cross3_and_skew_match_numpy():
    a, b = np.array([0.3, -1.2, 2.0]), np.array([-0.7, 0.1, 0.5])
    np.testing.assert_allclose(cross3(a, b), np.cross(a, b), atol=1e-15)
    np.testing.assert_allclose(skew(a) @ b, np.cross(a, b), atol=1e-15)


@pytest.mark.parametrize("angle", [0.0, 1e-9, 0.3, 2.0, 3.1])
def test_rotation_vector_inverts_an_axis_angle_rotation(angle):
    axis = np.array([1.0, -2.0, 0.5]) / np.linalg.norm([1.0, -2.0, 0.5])
    R = AngleAxis(angle, axis).rotation() if angle else np.eye(3)
    np.testing.assert_allclose(rotation_vector(R), angle * axis, atol=1e-12)


@given(angles, angles, angles)
def test_quaternion_of_matrix_matches_drake_up_to_sign(roll, pitch, yaw):
    R = RotationMatrix(RollPitchYaw(roll, pitch, yaw))
    expected = R.ToQuaternion().wxyz()
    q = np.array(quaternion_of_matrix(R.matrix().tolist()))
    assert q[0] >= 0
    np.testing.assert_allclose(q, expected if expected[0] >= 0 else -expected, atol=1e-12)


@given(angles, angles, angles, angles, angles, angles)
def test_quaternion_product_and_conjugate_compose_rotations(r1, p1, y1, r2, p2, y2):
    A = RotationMatrix(RollPitchYaw(r1, p1, y1))
    B = RotationMatrix(RollPitchYaw(r2, p2, y2))
    qa = tuple(A.ToQuaternion().wxyz())
    qb = tuple(B.ToQuaternion().wxyz())
    product = RotationMatrix(Quaternion(np.array(quaternion_product(qa, qb))))
    np.testing.assert_allclose(product.matrix(), (A @ B).matrix(), atol=1e-12)
    identity = quaternion_product(qa, quaternion_conjugate(qa))
    np.testing.assert_allclose(identity, [1.0, 0.0, 0.0, 0.0], atol=1e-12)
