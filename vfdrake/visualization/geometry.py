"""The pure geometry of a virtual-fixture drawing (numpy and RigidTransform, no Meshcat).

Conventions: D is 6 x (p+k) in W, Drake order (rows 0-2 angular, rows 3-5 linear); deviation
errors are ``[e_r; e_p]`` (rad, m); positions in W, m.
"""

import math

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from vfdrake.core.spatial import cross3

# Norm below which a direction (or a cross product of two) counts as zero.
_DIRECTION_TOLERANCE = 1e-9


def split_directions(D: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Splits a direction matrix into its angular and linear unit directions.

    Args:
        D: 6 x n direction matrix in W, Drake order (rows 0-2 angular, 3-5 linear).

    Returns:
        (angular, linear): lists of unit 3-vectors in W. A column goes to the list of the
        block (angular or linear) with the larger norm; all-zero columns are dropped.
    """
    D = np.asarray(D, dtype=float)
    if D.ndim != 2 or D.shape[0] != 6:
        raise ValueError(f"D must be a 6 x n direction matrix, got shape {D.shape}")
    angular, linear = [], []
    for column in D.T:
        w, v = column[:3], column[3:]
        block, target = (w, angular) if np.linalg.norm(w) >= np.linalg.norm(v) else (v, linear)
        norm = np.linalg.norm(block)
        if norm > _DIRECTION_TOLERANCE:
            target.append(block / norm)
    return angular, linear


def rotation_z_along(direction: np.ndarray) -> RotationMatrix:
    """A rotation R_WF whose z axis is ``direction`` (a nonzero 3-vector in W)."""
    return RotationMatrix.MakeFromOneVector(np.asarray(direction, dtype=float), 2)


def linear_fixture_pose(linear: list[np.ndarray], p_WT: np.ndarray) -> RigidTransform | None:
    """Pose X_WF of the drawing of the linear units, or None when there is nothing to draw.

    One unit: F's z axis along the line. Two units: F's x axis along the first, z the plane's
    normal. Zero or three units (no translation allowed, or all allowed) draw nothing.

    Args:
        linear: the linear unit directions in W (from ``split_directions``).
        p_WT: the target origin in W, m (F's origin).
    """
    if len(linear) == 1:
        return RigidTransform(rotation_z_along(linear[0]), p_WT)
    if len(linear) == 2:
        x = linear[0]
        z = cross3(linear[0], linear[1])
        if np.linalg.norm(z) < _DIRECTION_TOLERANCE:
            return RigidTransform(rotation_z_along(x), p_WT)
        z = z / np.linalg.norm(z)
        R = np.column_stack([x, cross3(z, x), z])
        return RigidTransform(RotationMatrix(R), p_WT)
    return None


def linear_fixture_kind(linear: list[np.ndarray]) -> str | None:
    """``"line"``, ``"plane"`` or None for a list of linear unit directions (in W)."""
    if len(linear) == 1:
        return "line"
    if len(linear) == 2:
        if np.linalg.norm(cross3(linear[0], linear[1])) < _DIRECTION_TOLERANCE:
            return "line"
        return "plane"
    return None


def arc_points(radius: float, sweep: float = 1.5 * math.pi, count: int = 48) -> np.ndarray:
    """3 x count points (m) of an arc of ``radius`` (m) in the xy plane, angle 0 to ``sweep``
    (rad)."""
    angles = np.linspace(0.0, sweep, count)
    return np.vstack([radius * np.cos(angles), radius * np.sin(angles), np.zeros(count)])


def deviation_level(e_V: np.ndarray, position_tolerance: float,
                    orientation_tolerance: float) -> int:
    """Index into ``drawing.DEVIATION_LEVELS`` (0 ok, 1 warn, 2 bad) for a deviation error.

    The worse of the two parts, each relative to its tolerance: <= 1 ok, <= 5 warn, else bad
    (a non-finite error is bad).

    Args:
        e_V: the deviation error [e_r; e_p] (rad, m).
        position_tolerance: m.
        orientation_tolerance: rad.
    """
    e_V = np.asarray(e_V, dtype=float)
    if not np.all(np.isfinite(e_V)):
        return 2
    ratio = max(np.linalg.norm(e_V[3:]) / position_tolerance,
                np.linalg.norm(e_V[:3]) / orientation_tolerance)
    if ratio > 5.0:
        return 2
    return 0 if ratio <= 1.0 else 1


def arrow_pose(p_WC: np.ndarray, vector: np.ndarray) -> RigidTransform | None:
    """Pose X_WA of an arrow at p_WC (m, in W) whose z axis is along ``vector`` (in W), or
    None for a (near) zero vector."""
    if not np.linalg.norm(vector) > _DIRECTION_TOLERANCE:
        return None
    return RigidTransform(rotation_z_along(vector), p_WC)
