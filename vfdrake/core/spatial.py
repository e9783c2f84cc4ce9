"""Spatial helpers written once: cross products, skew matrices, quaternions, rotation vectors.

Pure Python and numpy. The quaternion functions work on tuples ``(w, x, y, z)`` of Python
floats: on the controller's hot path scalar maths on floats is several times cheaper than
numpy calls on 3- and 4-vectors.
"""

import math

import numpy as np

Quaternion = tuple[float, float, float, float]


def cross3(a, b) -> np.ndarray:
    """``a x b`` for 3-vectors, written out (np.cross costs ~15 us on hot paths)."""
    return np.array(cross3_floats(a, b))


def cross3_floats(a, b) -> list[float]:
    """``cross3`` as a list of 3 floats, for callers working on floats."""
    return [a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0]]


def skew(v) -> np.ndarray:
    """The 3x3 matrix ``[v]x`` with ``[v]x u = v x u``."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def quaternion_rotation_vector(q: Quaternion) -> tuple[float, float, float]:
    """The rotation vector (axis * angle, angle in [0, pi], rad) of a unit quaternion, as 3
    floats."""
    w, x, y, z = q
    if w < 0:
        w, x, y, z = -w, -x, -y, -z
    s = math.sqrt(x * x + y * y + z * z)
    scale = 2.0 if s < 1e-12 else 2.0 * math.atan2(s, w) / s  # first order near identity
    return scale * x, scale * y, scale * z


def quaternion_product(a: Quaternion, b: Quaternion) -> Quaternion:
    """The Hamilton product ``a * b``."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw)


def quaternion_conjugate(q: Quaternion) -> Quaternion:
    """The conjugate (the inverse of a unit quaternion)."""
    return (q[0], -q[1], -q[2], -q[3])


def quaternion_of_matrix(R) -> Quaternion:
    """The unit quaternion (w >= 0) of the rotation matrix R (3x3 nested lists), by
    Shepperd's method: from the largest of the trace and the diagonal, so never 0 / 0."""
    (m00, m01, m02), (m10, m11, m12), (m20, m21, m22) = R
    trace = m00 + m11 + m22
    if trace >= m00 and trace >= m11 and trace >= m22:
        s = 2.0 * math.sqrt(1.0 + trace)
        q = (0.25 * s, (m21 - m12) / s, (m02 - m20) / s, (m10 - m01) / s)
    elif m00 >= m11 and m00 >= m22:
        s = 2.0 * math.sqrt(1.0 + m00 - m11 - m22)
        q = ((m21 - m12) / s, 0.25 * s, (m01 + m10) / s, (m02 + m20) / s)
    elif m11 >= m22:
        s = 2.0 * math.sqrt(1.0 + m11 - m00 - m22)
        q = ((m02 - m20) / s, (m01 + m10) / s, 0.25 * s, (m12 + m21) / s)
    else:
        s = 2.0 * math.sqrt(1.0 + m22 - m00 - m11)
        q = ((m10 - m01) / s, (m02 + m20) / s, (m12 + m21) / s, 0.25 * s)
    norm = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    if q[0] < 0:
        norm = -norm
    return tuple(c / norm for c in q)


def rotation_vector(R) -> np.ndarray:
    """The rotation vector (axis * angle, rad, angle in [0, pi]) of the 3x3 rotation matrix
    ``R`` (an array or nested lists): the shortest rotation, exact up to a half turn."""
    return np.array(quaternion_rotation_vector(
        quaternion_of_matrix(np.asarray(R, dtype=float).tolist())))


def deadband(vector, width: float) -> np.ndarray:
    """``vector`` (numpy) shrunk in norm by ``width`` (zero inside it): a continuous deadband."""
    norm = math.sqrt(float(vector @ vector))
    return vector * (max(0.0, 1.0 - width / norm) if norm > 0 else 0.0)


def deadband3(vector, width: float) -> list[float]:
    """``deadband`` of a 3-vector given as floats (a list or tuple), as a list (the same
    values within rounding)."""
    x, y, z = vector
    norm = math.sqrt(x * x + y * y + z * z)
    scale = max(0.0, 1.0 - width / norm) if norm > 0 else 0.0
    return [x * scale, y * scale, z * scale]
