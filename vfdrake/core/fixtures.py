"""Virtual fixtures, their projections and the pose and deviation errors (paper eqs. 1-4, 10-14).

Pure math (numpy + RigidTransform), no systems. Every 6-vector and every row of D is in
Drake order, rotational first: ``[w; v]``, ``[tau; f]``, ``[e_r; e_p]`` (the paper writes
``[linear; angular]``). Everything is expressed in the world frame W at the TCP point C.
"""

import dataclasses
import math

import numpy as np

from vfdrake.core.checks import interval, real_array, require, require_choice
from vfdrake.core.spatial import (
    cross3,
    quaternion_conjugate,
    quaternion_of_matrix,
    quaternion_product,
    quaternion_rotation_vector,
)

FIXTURE_FRAMES = ("world", "target", "tcp")

MAX_UNIT_COMPONENT = 1e6
"""A unit (a direction, normalised where used) may have any length, but each component at most
this in magnitude: its squared norm stays far from overflow."""

# Units whose smallest singular value (of the normalised set) is below this are dependent.
_INDEPENDENCE_TOLERANCE = 1e-6


def validated_units(field, units):
    """``units`` normalised, as a tuple of 3-tuples of floats; ValueError naming ``field`` (and
    the bad unit's index) unless they are at most 3 finite, non-zero, independent 3-vectors."""
    vectors = ([real_array(unit) for unit in units]
               if isinstance(units, (list, tuple, np.ndarray)) else None)
    require(vectors is not None and all(v is not None for v in vectors), field,
            "a list of 3-vectors", units)
    require(len(vectors) <= 3, field, "at most 3 units", units)
    for i, vector in enumerate(vectors):
        require(vector.shape == (3,) and bool(np.all(np.abs(vector) <= MAX_UNIT_COMPONENT))
                and np.linalg.norm(vector) >= 1e-12, f"{field}[{i}]",
                f"a finite non-zero 3-vector, each component in "
                f"{interval(-MAX_UNIT_COMPONENT, MAX_UNIT_COMPONENT)}", units[i])
    normalised = tuple(tuple((v / np.linalg.norm(v)).tolist()) for v in vectors)
    if normalised:
        singular_values = np.linalg.svd(np.column_stack(normalised), compute_uv=False)
        require(singular_values[-1] >= _INDEPENDENCE_TOLERANCE, field,
                "linearly independent units", [v.tolist() for v in vectors])
    return normalised


def _orthonormal_basis(units):
    """Orthonormal columns (3, m) spanning ``units`` (m = len(units), possibly 0)."""
    if not units:
        return np.zeros((3, 0))
    q, _ = np.linalg.qr(np.column_stack(units))
    return q


def _block_projection(angular_basis, linear_basis):
    """blockdiag(B_a B_a^T, B_l B_l^T): the projection onto the units' span (eq. 3)."""
    P_U = np.zeros((6, 6))
    P_U[:3, :3] = angular_basis @ angular_basis.T
    P_U[3:, 3:] = linear_basis @ linear_basis.T
    return P_U


@dataclasses.dataclass(frozen=True, init=False)
class VirtualFixture:
    """The preferred subspace U of a virtual fixture (paper eqs. 1-2).

    Args:
        linear: up to 3 linearly independent 3-vectors ``l_i`` along which C may translate.
        angular: up to 3 linearly independent 3-vectors ``alpha_i`` about which C may rotate.
        frame: the frame the units are written in, rotated into W every tick: ``"world"``
            (fixed in W), ``"target"`` (moves with T, e.g. a pivot about the target's axis) or
            ``"tcp"`` (moves with C, e.g. "along the tool axis").

    Units are stored normalised, as tuples of floats (so fixtures compare and hash). A zero,
    non-finite, wrong-sized or dependent unit, more than three of a kind, or an unknown frame
    raises ValueError naming the unit.
    """

    linear: tuple
    angular: tuple
    frame: str

    def __init__(self, linear=(), angular=(), frame="world"):
        require_choice("VirtualFixture.frame", frame, FIXTURE_FRAMES)
        object.__setattr__(self, "linear", validated_units("VirtualFixture.linear", linear))
        object.__setattr__(self, "angular", validated_units("VirtualFixture.angular", angular))
        object.__setattr__(self, "frame", frame)
        # Orthonormal bases of the units' spans in the fixture frame, for the errors.
        object.__setattr__(self, "_linear_basis", _orthonormal_basis(self.linear))
        object.__setattr__(self, "_angular_basis", _orthonormal_basis(self.angular))
        # Both bases as the columns (angular, then linear) of one (6, k + p) matrix, zero
        # off their blocks; as (2, 3, k + p) it rotates into W in one product.
        k, p = len(self.angular), len(self.linear)
        basis = np.zeros((6, k + p))
        basis[:3, :k], basis[3:, k:] = self._angular_basis, self._linear_basis
        object.__setattr__(self, "_basis_in_F", basis)
        object.__setattr__(self, "_basis_blocks_in_F", basis.reshape(2, 3, k + p))
        in_world = FixtureInWorld(_block_projection(self._angular_basis, self._linear_basis),
                                  self._angular_basis, self._linear_basis)
        for array in (in_world.P_U, in_world.P_U_entries, in_world.P_V_entries, basis):
            array.setflags(write=False)
        object.__setattr__(self, "_in_world", in_world)

    def rotation_to_world(self, X_WT, X_WC):
        """R_WF (3x3), the rotation from the fixture frame F into W."""
        if self.frame == "world":
            return np.eye(3)
        X = X_WT if self.frame == "target" else X_WC
        return X.rotation().matrix()

    def direction_matrix(self, X_WT, X_WC):
        """D in W, shape (6, k + p), Drake order (eq. 2 reordered).

        Columns are the k angular units first (rows 0-2), then the p linear units (rows 3-5).
        """
        R_WF = self.rotation_to_world(X_WT, X_WC)
        k, p = len(self.angular), len(self.linear)
        D = np.zeros((6, k + p))
        if k:
            D[:3, :k] = R_WF @ np.column_stack(self.angular)
        if p:
            D[3:, k:] = R_WF @ np.column_stack(self.linear)
        return D

    def projection(self, X_WT, X_WC):
        """P_U in W (6x6, read-only): eq. 3 from the units' orthonormal bases, no solve."""
        return self.in_world(self.rotation_to_world(X_WT, X_WC)).P_U

    def in_world(self, R_WF):
        """The fixture at the rotation R_WF (3x3 array, fixture frame F to W) of its frame,
        as a FixtureInWorld (for a world-fixed fixture always the same one, R_WF unused)."""
        if self.frame == "world":
            return self._in_world
        return self._make_in_world(R_WF)

    def _make_in_world(self, R_WF):
        k = len(self.angular)
        basis = (R_WF @ self._basis_blocks_in_F).reshape(self._basis_in_F.shape)
        return FixtureInWorld(basis @ basis.T, basis[:3, :k], basis[3:, k:])


class FixtureInWorld:
    """A fixture's subspace U in W at one pose of the fixture frame: what VFProjector
    recomputes only when that pose changes (never for a world-fixed fixture). Read-only by
    convention (the world-fixed fixture's arrays are flagged so).

    Attributes:
        P_U: (6, 6), the projection onto U in W (eq. 3; zero off the diagonal blocks).
        P_U_entries, P_V_entries: (36,), P_U and P_V = I - P_U row-major.
        angular: orthonormal basis (in W) of U's rotational part, a list of 3-lists of floats.
        linear_basis: (3, p), orthonormal columns spanning U's translational part in W.
        linear_unit: with one linear unit, that column as 3 floats; else None.
        normal: with two angular units, the plane's normal (3 floats, in W); else None.
    """

    __slots__ = ("P_U", "P_U_entries", "P_V_entries", "angular", "linear_basis", "linear_unit",
                 "normal")

    def __init__(self, P_U, angular_basis, linear_basis):
        """P_U (6, 6) and the bases as (3, k) and (3, p) arrays of orthonormal columns."""
        self.P_U = P_U
        self.P_U_entries = P_U.ravel()
        self.P_V_entries = _IDENTITY_ENTRIES - self.P_U_entries
        self.angular = angular_basis.T.tolist()
        self.linear_basis = linear_basis
        self.linear_unit = (tuple(linear_basis[:, 0].tolist()) if linear_basis.shape[1] == 1
                            else None)
        self.normal = None
        if len(self.angular) == 2:  # V's single rotational direction, the plane's normal
            self.normal = tuple(cross3(*self.angular).tolist())

    def errors(self, T, C):
        """``(e, e_V)``, each a list of 6 floats in W, Drake order [rad; m]: the pose error
        (eqs. 10-13) and the deviation error (eq. 14, see deviation_error), from the 3x4
        arrays [R | p] of X_WT and X_WC."""
        q_err, e = _pose_error(T, C)
        e_V = e[:3] if not self.angular else _rotational_deviation(q_err, self.angular,
                                                                   self.normal)
        return e, e_V + _off_units(e[3:], self.linear_basis, self.linear_unit)


_IDENTITY_ENTRIES = np.eye(6).ravel()


def projection_matrices(D):
    """``(P_U, P_V)``, the orthogonal projections onto Ran(D) and its complement (eqs. 3-4).

    Args:
        D: (6, m) direction matrix with independent columns, m = 0 allowed (then P_U = 0).
    """
    D = np.asarray(D, dtype=float)
    if D.ndim != 2 or D.shape[0] != 6:
        raise ValueError(f"projection_matrices: D must have shape (6, m), got {D.shape}")
    if D.shape[1] == 0:
        return np.zeros((6, 6)), np.eye(6)
    P_U = D @ np.linalg.solve(D.T @ D, D.T)
    P_U = 0.5 * (P_U + P_U.T)
    return P_U, np.eye(6) - P_U


def _pose_error(T, C):
    """(q_err, e) from the 3x4 arrays [R | p] of X_WT and X_WC: q_err the quaternion of
    R_WT R_WC^T (takes C's orientation onto T's, in W, w >= 0) and e the pose error (a list of
    6 floats)."""
    q_err = quaternion_of_matrix((T[:, :3] @ C[:, :3].T).tolist())
    return q_err, [*quaternion_rotation_vector(q_err), *(T[:, 3] - C[:, 3]).tolist()]


def _off_units(e_p, linear_basis, linear_unit=None):
    """``e_p - L (L^T e_p)`` (a list of 3 floats) for e_p (3 floats) and L the (3, p)
    orthonormal columns ``linear_basis`` (numpy, whose summation order is the reference).
    With one unit (``linear_unit``, its 3 floats), on floats."""
    if linear_unit is not None:
        u_x, u_y, u_z = linear_unit
        along = u_x * e_p[0] + u_y * e_p[1] + u_z * e_p[2]
        return [e - u * along for e, u in zip(e_p, linear_unit)]
    if not linear_basis.shape[1]:
        return e_p
    e_p = np.array(e_p)
    return (e_p - linear_basis @ (linear_basis.T @ e_p)).tolist()


def pose_error(X_WT, X_WC):
    """``[e_r; e_p]`` in W (eqs. 10-13 in Drake order): ``R_WT = exp([e_r]x) R_WC``, ``e_p =
    p_WT - p_WC``; the shortest rotation, so that ``w = k e_r`` moves C toward T.

    Args:
        X_WT: the target's pose T in W (RigidTransform).
        X_WC: the TCP's pose C in W (RigidTransform).
    """
    return np.array(_pose_error(X_WT.GetAsMatrix34(), X_WC.GetAsMatrix34())[1])


def _swing(q, axis):
    """The swing of the decomposition ``q = q_twist * q_swing``, q_twist a rotation about the
    unit vector ``axis`` (3 floats) and q_swing a rotation about an axis normal to it."""
    w, x, y, z = q
    ax, ay, az = axis
    along = x * ax + y * ay + z * az
    norm = math.hypot(w, along)
    if norm < 1e-12:  # a half turn about an axis normal to ``axis``: no twist part
        return q
    k = -along / norm
    return quaternion_product((w / norm, k * ax, k * ay, k * az), q)


def _rotational_deviation(q_err, angular, normal):
    """e_Vr in W (a list of 3 floats) for 1 to 3 angular units (``angular``, orthonormal
    3-lists in W; ``normal`` the plane's normal for 2): the part of the error rotation that
    no rotation about U can remove."""
    if len(angular) == 3:
        return [0.0, 0.0, 0.0]
    if len(angular) == 1:
        return list(quaternion_rotation_vector(_swing(q_err, angular[0])))
    # 2 units: V's single rotational direction is the plane's normal n; the error is the twist
    # about n (what remains after removing the swing, a rotation about an axis inside U).
    twist = quaternion_product(q_err, quaternion_conjugate(_swing(q_err, normal)))
    return list(quaternion_rotation_vector(twist))


def deviation_error(fixture, X_WT, X_WC):
    """e_V in W, Drake order ``[e_Vr; e_Vp]``: the deviation of C from T along V (eq. 14).

    The linear part is eq. 14 as written: ``e_p`` projected onto the complement of the linear
    units. The angular part is not a projection of the log map (that shows a spurious error
    near a half turn of a pivot); it is a swing-twist decomposition of the error rotation
    ``R_WT R_WC^T = R_twist R_swing``:

      - one angular unit a: the twist is about a (free), e_Vr is the swing's rotation vector
        (normal to a), exact for any rotation about a, at any angle;
      - two units (a plane): the swing is about an axis in the plane (free), e_Vr is the twist
        about the plane's normal;
      - none: e_Vr = e_r; three: e_Vr = 0.

    With the swing on the right, ``w = k e_Vr`` rotates C exactly onto the fixture's orbit of T.

    Args:
        fixture: the VirtualFixture (its units rotated into W by its frame).
        X_WT: the target's pose T in W (RigidTransform).
        X_WC: the TCP's pose C in W (RigidTransform).
    """
    return projection_and_errors(fixture, X_WT, X_WC)[2]


def projection_and_errors(fixture, X_WT, X_WC):
    """``(P_U, e, e_V)`` as arrays: fixture.projection, pose_error and deviation_error in
    one pass (VFProjector uses FixtureInWorld directly)."""
    world = fixture.in_world(fixture.rotation_to_world(X_WT, X_WC))
    e, e_V = world.errors(X_WT.GetAsMatrix34(), X_WC.GetAsMatrix34())
    return world.P_U, np.array(e), np.array(e_V)


def with_linear_basis(in_world: FixtureInWorld, linear_basis) -> FixtureInWorld:
    """``in_world``'s rotational units with the translational ones replaced by the columns of
    ``linear_basis`` ((3, p) orthonormal, in W, p = 0 to 3): a fixture whose preferred
    directions change every tick (a path's tangent, a region's boundary plane)."""
    linear_basis = np.asarray(linear_basis, dtype=float).reshape(3, -1)
    angular_basis = np.array(in_world.angular, dtype=float).reshape(-1, 3).T
    return FixtureInWorld(_block_projection(angular_basis, linear_basis), angular_basis,
                          linear_basis)
