"""Regions the tool moves freely inside: signed distance and outward normal of a box, a sphere
and a cone about an axis (a pivot's allowed region).

Pure math (numpy). Each region's ``signed_distance(p_W)`` returns ``(d, n_W)``: d the signed
distance of the point p_W (3,) to the region's boundary (m; < 0 inside, 0 on it, > 0
outside) and n_W (3,) the unit outward normal of the boundary at its closest point (outside:
the direction from that point to p_W; at an edge or a corner of a box, or off the cone's apex,
that direction blends the faces'). Positions in W, m; angles rad.
"""

import math

import numpy as np
from pydrake.math import RigidTransform

from vfdrake.core.checks import require
from vfdrake.core.spatial import cross3_floats

_TINY = 1e-12


def _unit(v, fallback):
    norm = float(np.linalg.norm(v))
    return v / norm if norm > _TINY else np.asarray(fallback, dtype=float)


def _any_normal_to(axis):
    """A unit vector (3 floats) normal to the unit vector ``axis`` (3 floats)."""
    magnitudes = [abs(x) for x in axis]
    helper = [0.0, 0.0, 0.0]
    helper[magnitudes.index(min(magnitudes))] = 1.0
    normal = cross3_floats(axis, helper)
    norm = math.sqrt(sum(x * x for x in normal))
    return [x / norm for x in normal]


class Box:
    """The box of half sizes ``half_extents`` (3, m, each > 0) centred at X_WB's origin,
    its edges along X_WB's axes."""

    def __init__(self, X_WB: RigidTransform, half_extents, field="region"):
        self.half_extents = np.asarray(half_extents, dtype=float)
        require(self.half_extents.shape == (3,) and bool(np.all(self.half_extents > 0.0)),
                f"{field}.size", "three sizes > 0 m (a box of positive volume)",
                (2.0 * self.half_extents).tolist())
        self.X_WB = RigidTransform(X_WB)
        self._R_WB = self.X_WB.rotation().matrix()
        self._p_WB = self.X_WB.translation()

    def signed_distance(self, p_W):
        p_B = self._R_WB.T @ (np.asarray(p_W, dtype=float) - self._p_WB)
        q = np.abs(p_B) - self.half_extents
        sign = np.where(p_B < 0.0, -1.0, 1.0)
        outside = np.maximum(q, 0.0)
        if np.any(q > 0.0):
            n_B = sign * outside / np.linalg.norm(outside)
            return float(np.linalg.norm(outside)), self._R_WB @ n_B
        face = int(np.argmax(q))  # inside: the nearest face (the first of ties)
        return float(q[face]), self._R_WB[:, face] * sign[face]


class Sphere:
    """The ball of ``radius`` (m, > 0) about ``center`` (3, in W, m)."""

    def __init__(self, center, radius, field="region"):
        require(isinstance(radius, (int, float)) and radius > 0.0, f"{field}.radius",
                "a radius > 0 m", radius)
        self.center = np.asarray(center, dtype=float)
        self.radius = float(radius)

    def signed_distance(self, p_W):
        r = np.asarray(p_W, dtype=float) - self.center
        norm = float(np.linalg.norm(r))
        return norm - self.radius, _unit(r, (0.0, 0.0, 1.0))


class Cone:
    """The infinite cone of points within ``half_angle`` (rad, in (0, pi/2)) of ``axis``
    (3, any non-zero length) seen from ``apex`` (3, in W, m): the region a tool pivoting
    about the apex (a trocar) sweeps with its tip."""

    def __init__(self, apex, axis, half_angle, field="region"):
        require(isinstance(half_angle, (int, float)) and 0.0 < half_angle < math.pi / 2,
                f"{field}.half_angle", "an angle in (0, pi/2) rad", half_angle)
        axis = np.asarray(axis, dtype=float)
        require(axis.shape == (3,) and float(np.linalg.norm(axis)) > _TINY, f"{field}.axis",
                "a non-zero 3-vector", axis.tolist())
        self.apex = np.asarray(apex, dtype=float)
        self.axis = axis / np.linalg.norm(axis)
        self.half_angle = float(half_angle)
        self._cos, self._sin = math.cos(half_angle), math.sin(half_angle)

    def signed_distance(self, p_W):
        r = np.asarray(p_W, dtype=float) - self.apex
        h = float(r @ self.axis)
        radial = r - h * self.axis
        rho = float(np.linalg.norm(radial))
        radial_unit = radial / rho if rho > _TINY else np.array(_any_normal_to(self.axis.tolist()))
        if h * self._cos + rho * self._sin < 0.0:
            # Behind the apex, beyond the surface's normals there: the apex is the closest.
            return float(np.linalg.norm(r)), _unit(r, -self.axis)
        d = rho * self._cos - h * self._sin
        return d, radial_unit * self._cos - self.axis * self._sin


def boundary_plane_basis(n_W) -> np.ndarray:
    """(3, 2) orthonormal columns spanning the plane normal to the unit vector n_W: the
    directions along a region's boundary."""
    n_W = [float(x) for x in n_W]
    first = _any_normal_to(n_W)
    return np.array([first, cross3_floats(n_W, first)]).T
