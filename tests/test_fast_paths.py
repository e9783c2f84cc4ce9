"""The controller's per-tick fast paths against the straightforward numpy formulas.

The fast paths (FixtureInWorld.errors on floats, the P_U/P_V cache of VFProjector, the
solver's list arithmetic) only reorder floating-point operations relative to the references
written here, so they agree to 1e-12 (absolute, on quantities of order 1: radians, metres,
entries of a projection). Against the code they replaced they are bit-identical only where
numpy sums short dot products in the order they do, which depends on the CPU's BLAS kernel:
so on the Intel Xeon where most were written (checked on 6- and 7-DOF closed loops), not on
an AMD EPYC, where the reproduction's metrics move by at most ~1e-11 relative.
"""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix

from vfdrake.config import AdmittanceParams, DifferentialIKParams
from vfdrake.core.admittance import AdmittanceLaw
from vfdrake.core.fixtures import (
    VirtualFixture,
    _off_units,
    pose_error,
    projection_and_errors,
    projection_matrices,
)
from vfdrake.core.velocity_solver import JointVelocitySolver
from vfdrake.systems.controller.vf_projector import VFProjector

TOLERANCE = 1e-12

finite = st.floats(-1.0, 1.0, allow_nan=False)
vector3 = st.tuples(finite, finite, finite).map(np.array)
angle = st.floats(-np.pi, np.pi, allow_nan=False)
rotation = st.tuples(angle, angle, angle).map(lambda rpy: RotationMatrix(RollPitchYaw(rpy)))
poses = st.builds(RigidTransform, rotation, vector3)


def independent(vectors):
    return not vectors or np.linalg.svd(np.column_stack(vectors), compute_uv=False)[-1] > 0.1


unit_sets = st.lists(vector3, max_size=3).filter(independent)
fixtures = st.builds(VirtualFixture, unit_sets, unit_sets,
                     st.sampled_from(["world", "target", "tcp"]))


def reference_rotation_vector(R):
    """The log map of a rotation matrix, from Drake's quaternion (w >= 0)."""
    q = RotationMatrix(R).ToQuaternion().wxyz()
    q = q if q[0] >= 0 else -q
    s = np.linalg.norm(q[1:])
    return q[1:] * (2.0 * np.arctan2(s, q[0]) / s if s > 1e-12 else 2.0)


def quaternion(R):
    q = RotationMatrix(R).ToQuaternion().wxyz()
    return q if q[0] >= 0 else -q


def product(a, b):
    return np.r_[a[0] * b[0] - a[1:] @ b[1:], a[0] * b[1:] + b[0] * a[1:] + np.cross(a[1:], b[1:])]


def swing(q, axis):
    """q = twist * swing with the twist about ``axis``: swing = twist^-1 q."""
    twist = np.r_[q[0], (q[1:] @ axis) * axis]
    norm = np.linalg.norm(twist)
    return q if norm < 1e-12 else product(np.r_[twist[0], -twist[1:]] / norm, q)


def vector_of(q):
    q = q if q[0] >= 0 else -q
    s = np.linalg.norm(q[1:])
    return q[1:] * (2.0 * np.arctan2(s, q[0]) / s if s > 1e-12 else 2.0)


def reference_errors(fixture, X_WT, X_WC):
    """(P_U, e, e_V) from D (eq. 3), the log map and the swing-twist rule, in numpy."""
    D = fixture.direction_matrix(X_WT, X_WC)
    P_U, _ = projection_matrices(D)
    R_err = X_WT.rotation().matrix() @ X_WC.rotation().matrix().T
    e = np.r_[reference_rotation_vector(R_err), X_WT.translation() - X_WC.translation()]
    k = len(fixture.angular)
    P_V_linear = np.eye(3) - P_U[3:, 3:]
    if k == 0:
        e_Vr = e[:3]
    elif k == 3:
        e_Vr = np.zeros(3)
    elif k == 1:
        e_Vr = vector_of(swing(quaternion(R_err), D[:3, 0] / np.linalg.norm(D[:3, 0])))
    else:
        normal = np.cross(*np.linalg.qr(D[:3, :2])[0].T)
        q = quaternion(R_err)
        s = swing(q, normal / np.linalg.norm(normal))
        e_Vr = vector_of(product(q, np.r_[s[0], -s[1:]]))
    return P_U, e, np.r_[e_Vr, P_V_linear @ e[3:]]


def test_reference_swing_matches_an_exact_tilt():
    tilt = RotationMatrix(RollPitchYaw(0.01, 0, 0)).matrix()
    pivot = RotationMatrix.MakeZRotation(2.0).matrix()
    fixture = VirtualFixture(angular=[[0, 0, 1]])
    e_V = reference_errors(fixture, RigidTransform(RotationMatrix(pivot @ tilt), np.zeros(3)),
                           RigidTransform())[2]
    np.testing.assert_allclose(e_V, [0.01, 0, 0, 0, 0, 0], atol=1e-12)


@given(fixtures, poses, poses)
def test_projection_and_errors_equal_the_numpy_reference(fixture, X_WT, X_WC):
    P_U, e, e_V = projection_and_errors(fixture, X_WT, X_WC)
    reference = reference_errors(fixture, X_WT, X_WC)
    if np.linalg.norm(reference[1][:3]) > np.pi - 1e-6:
        return  # a half turn's axis sign is arbitrary
    for fast, slow in zip((P_U, e, e_V), reference):
        np.testing.assert_allclose(fast, slow, rtol=0, atol=TOLERANCE)
    np.testing.assert_array_equal(e, pose_error(X_WT, X_WC))


def projector_outputs(projector, context):
    return [projector.GetOutputPort(name).Eval(context).copy()
            for name in ("P_U", "P_V", "e", "e_V")]


@given(fixtures, st.lists(st.tuples(poses, poses), min_size=1, max_size=4))
def test_vf_projector_equals_projection_and_errors_as_poses_change(fixture, pose_pairs):
    """The P_U/P_V cache (on the fixture frame's pose only) never serves a stale value."""
    projector = VFProjector(fixture)
    context = projector.CreateDefaultContext()
    for X_WT, X_WC in pose_pairs + pose_pairs[:1]:
        projector.GetInputPort("X_WT").FixValue(context, X_WT)
        projector.GetInputPort("X_WC").FixValue(context, X_WC)
        P_U, e, e_V = projection_and_errors(fixture, X_WT, X_WC)
        expected = [P_U.ravel(), (np.eye(6) - P_U).ravel(), e, e_V]
        for output, value in zip(projector_outputs(projector, context), expected):
            np.testing.assert_array_equal(output, value)


def random_jacobian(seed, dof):
    rng = np.random.default_rng(seed)
    return rng.normal(size=(6, dof)), rng.normal(size=6), rng.uniform(-1.0, 1.0, size=dof)


@pytest.mark.parametrize("dof", [6, 7])
@given(st.integers(0, 2 ** 32 - 1))
def test_solver_equals_damped_least_squares_formula(dof, seed):
    """Away from the joint limits, solve is J^T (J J^T + lambda^2 I)^-1 V, scaled into the
    speed limits; solve_floats is the same numbers as a list."""
    J, V, q = random_jacobian(seed, dof)
    params = DifferentialIKParams(singular_value_threshold=0.05, max_damping=0.05)
    solver = JointVelocitySolver(np.full(dof, -10.0), np.full(dof, 10.0), np.full(dof, 1e3),
                                 params, 0.005)
    s_min = np.linalg.svd(J, compute_uv=False)[-1]
    free = J.T @ np.linalg.solve(J @ J.T + solver.damping_squared(s_min) * np.eye(6), V)
    limits = params.velocity_limit_scale * 1e3
    expected = free * min(1.0, limits / np.abs(free).max())
    v = solver.solve(J, V, q)
    np.testing.assert_allclose(v, expected, rtol=1e-9, atol=1e-9)
    np.testing.assert_array_equal(solver.solve_floats(J, V, q.tolist()), v)


def reference_manual(law, gamma, P_U, e_V, R_WC):
    """AdmittanceLaw.manual as it was written in numpy (eqs. 15-17 in the weighted metric)."""
    k_d, weights = law.params.k_d, law.params.error_weights()
    x, error = weights * law.params.admittance() * gamma, weights * e_V

    def redirected(x, error, P_U):
        x_along_U = P_U @ x
        direction = (1.0 - k_d) * x_along_U + (k_d * np.sqrt(x @ x)) * error
        x_effective = x_along_U if error @ x < 0.0 else x
        norm_squared = direction @ direction
        along_Ue = direction * ((direction @ x_effective) / norm_squared) if (
            norm_squared > 1e-24) else np.zeros(x.size)
        return along_Ue, x_effective

    if law.params.manual_coupling == "per_type":
        parts = [redirected(x[b], error[b], P_U[b, b]) for b in (slice(0, 3), slice(3, 6))]
        along_Ue, x_effective = (np.concatenate(part) for part in zip(*parts))
    else:
        along_Ue, x_effective = redirected(x, error, P_U)
    return law._guide(along_Ue, x_effective - along_Ue, R_WC) / weights


@pytest.mark.parametrize("coupling", ["joint", "per_type"])
@pytest.mark.parametrize("gains", [{}, {"c_U": [1, 1, 1, 0.5, 0.5, 0.5], "c_V": 0.3},
                                   {"c_U": [1, 0.5, 1, 1, 1, 0.2], "c_V": 0.3}])
@given(st.integers(0, 2 ** 32 - 1), st.sampled_from([0.0, 0.5, 0.9, 1.0]))
def test_manual_law_equals_the_numpy_formula(coupling, gains, seed, k_d):
    """AdmittanceLaw.manual on floats (P_U x still in numpy) equals the numpy code it
    replaced within rounding, on any P_U (NaN where it gives NaN)."""
    law = AdmittanceLaw(AdmittanceParams(k_d=k_d, manual_coupling=coupling, **gains))
    rng = np.random.default_rng(seed)
    P_U = rng.normal(size=(6, 6))
    P_U = P_U + P_U.T if seed % 2 else projection_matrices(rng.normal(size=(6, 2)))[0]
    gamma, e_V = rng.normal(size=6) * 10.0, rng.normal(size=6) * 0.01
    R_WC = RotationMatrix(RollPitchYaw(rng.uniform(-3, 3, size=3))).matrix()
    for e in (e_V, np.zeros(6), -e_V):
        np.testing.assert_allclose(law.manual(gamma, P_U, e, R_WC),
                                   reference_manual(law, gamma, P_U, e, R_WC), atol=TOLERANCE)
    for gamma in (np.zeros(6), np.full(6, np.nan)):  # no push; a non-finite wrench
        np.testing.assert_allclose(law.manual(gamma, P_U, e_V, R_WC),
                                   reference_manual(law, gamma, P_U, e_V, R_WC), atol=TOLERANCE)


@given(vector3.filter(lambda u: np.linalg.norm(u) > 0.1), st.sampled_from(["world", "target"]),
       vector3, rotation)
def test_one_linear_unit_deviation_equals_numpy(unit, frame, e_p, R_WF):
    """With one linear unit, e_Vp = e_p - L (L^T e_p) on floats equals numpy's."""
    world = VirtualFixture(linear=[unit], frame=frame).in_world(R_WF.matrix())
    L = world.linear_basis
    reference = e_p - L @ (L.T @ e_p)
    np.testing.assert_allclose(_off_units(e_p.tolist(), L, world.linear_unit), reference,
                               atol=TOLERANCE)
