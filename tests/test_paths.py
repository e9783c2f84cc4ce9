"""Paths (vfdrake.core.paths) and PathFixture: closest-point tracking, ends, tangent, errors."""

import math

import numpy as np
import pytest
from pydrake.math import RigidTransform, RotationMatrix

from vfdrake.core.fixtures import VirtualFixture
from vfdrake.core.paths import Path
from vfdrake.systems.controller.path_fixture import PathFixture
from vfdrake.systems.controller.vf_projector import VFProjector

RADIUS = 0.05


def _path(points, **kwargs):
    return Path([RigidTransform(np.asarray(p, dtype=float)) for p in points], **kwargs)


def _circle(count=12, closed=True):
    angles = np.linspace(0.0, 2 * math.pi, count, endpoint=not closed)
    return [[RADIUS * math.cos(a), RADIUS * math.sin(a), 0.0] for a in angles]


def test_arc_length_and_points_on_a_circle():
    path = _path(_circle(), ends="wrap")
    assert path.length == pytest.approx(2 * math.pi * RADIUS, rel=2e-3)
    assert np.allclose(np.linalg.norm(path.points[:, :2], axis=1), RADIUS, atol=2e-4)


def test_tangent_is_the_circles():
    path = _path(_circle(), ends="wrap")
    point = path.closest([0.0, 0.06, 0.0], path.length / 4, 0.01)
    assert point.p_W == pytest.approx([0.0, RADIUS, 0.0], abs=3e-4)
    assert point.tangent_W == pytest.approx([-1.0, 0.0, 0.0], abs=1e-2)
    assert np.linalg.norm(point.tangent_W) == pytest.approx(1.0)


def test_tracking_stays_on_its_branch_where_the_curve_comes_back():
    # A hairpin whose two branches run 10 mm apart: a point between them, nearer the other
    # branch, stays on the tracked one.
    turn = [[0.1 + 0.005 * math.cos(a), 0.005 + 0.005 * math.sin(a), 0.0]
            for a in np.linspace(-math.pi / 2, math.pi / 2, 7)[1:-1]]
    path = _path([[x, 0.0, 0.0] for x in np.arange(0.0, 0.101, 0.01)] + turn
                 + [[x, 0.01, 0.0] for x in np.arange(0.1, -0.001, -0.01)])
    on_first = path.closest([0.05, 0.006, 0.0], 0.05, 0.01)
    assert on_first.s == pytest.approx(0.05, abs=2e-3)
    assert abs(on_first.p_W[1]) < 1e-3
    assert abs(path.closest_global([0.05, 0.006, 0.0]).p_W[1] - 0.01) < 1e-3


def test_tracking_through_a_self_crossing():
    # A figure-eight crossing itself at the origin: tracked along the branch it is on.
    t = np.linspace(0.0, 2 * math.pi, 16, endpoint=False)
    path = _path(np.column_stack([0.05 * np.sin(t), 0.05 * np.sin(t) * np.cos(t),
                                  np.zeros_like(t)]), ends="wrap")
    crossings = path.s[np.linalg.norm(path.points, axis=1) < 1e-3]
    s_first, s_second = crossings.min(), path.length / 2
    for s_last in (s_first, s_second):
        point = path.closest([0.0, 0.0, 0.0], s_last, 0.005)
        assert abs(point.s - s_last) < 5e-3


def test_open_ends_stop_and_report_beyond():
    path = _path([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.2, 0.02, 0.0]])
    before = path.closest([-0.05, 0.01, 0.0], 0.0, 0.01)
    assert before.s == 0.0 and before.beyond_end
    after = path.closest([0.3, 0.05, 0.0], path.length, 0.01)
    assert after.s == pytest.approx(path.length) and after.beyond_end
    assert not path.closest([0.1, 0.01, 0.0], 0.1, 0.01).beyond_end


def test_closed_path_wraps():
    path = _path(_circle(), ends="wrap")
    near_start = [RADIUS * math.cos(-0.05), RADIUS * math.sin(-0.05), 0.0]
    point = path.closest(near_start, 0.001, 0.01)  # just past s = 0, going back
    assert point.s == pytest.approx(path.length - 0.05 * RADIUS, abs=3e-4)
    assert not point.beyond_end


@pytest.mark.parametrize("points, message", [
    ([[0.0, 0.0, 0.0]], "at least two waypoints"),
    ([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.1, 0.0, 0.0]], "no repeated waypoints"),
    ([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.0, 0.001, 0.0]], "without cusps"),
])
def test_bad_waypoints(points, message):
    with pytest.raises(ValueError, match=message) as error:
        _path(points)
    assert "path.waypoints" in str(error.value) and "\n" not in str(error.value)


def _fixture_context(path, p_WC, initial_s=0.0):
    system = PathFixture(path, VirtualFixture(angular=[[1, 0, 0], [0, 1, 0], [0, 0, 1]]),
                         initial_s=initial_s)
    context = system.CreateDefaultContext()
    system.GetInputPort("X_WC").FixValue(context, RigidTransform(np.asarray(p_WC)))
    return system, context


def test_path_fixture_feeds_the_projector():
    path = _path(_circle(), ends="wrap")
    system, context = _fixture_context(path, [0.0, 0.06, 0.001], initial_s=path.length / 4)
    X_WT = system.GetOutputPort("X_WT").Eval(context)
    in_world = system.GetOutputPort("fixture_in_world").Eval(context)
    projector = VFProjector(VirtualFixture())
    projector_context = projector.CreateDefaultContext()
    projector.GetInputPort("X_WT").FixValue(projector_context, X_WT)
    projector.GetInputPort("X_WC").FixValue(projector_context,
                                             RigidTransform([0.0, 0.06, 0.001]))
    projector.GetInputPort("fixture_in_world").FixValue(projector_context, in_world)
    e_V = projector.GetOutputPort("e_V").Eval(projector_context)
    assert e_V[3:] == pytest.approx([0.0, -0.01, -0.001], abs=3e-4)
    P_U = projector.GetOutputPort("P_U").Eval(projector_context).reshape(6, 6)
    assert P_U[3:, 3:] == pytest.approx(np.diag([1.0, 0.0, 0.0]), abs=2e-2)
    assert P_U[:3, :3] == pytest.approx(np.eye(3))


def test_path_fixture_tracks_progress_and_holds_at_the_end():
    path = _path([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]])
    system, context = _fixture_context(path, [0.004, 0.001, 0.0])
    system.EvalUniquePeriodicDiscreteUpdate(context)
    update = system.EvalUniquePeriodicDiscreteUpdate(context).get_vector().CopyToVector()
    assert update == pytest.approx([0.004, 0.04], abs=1e-9)
    system, end = _fixture_context(path, [0.12, 0.0, 0.0], initial_s=0.1)
    in_world = system.GetOutputPort("fixture_in_world").Eval(end)
    assert in_world.linear_basis.shape == (3, 0)  # beyond the end: no free translation
    assert system.GetOutputPort("X_WT").Eval(end).translation() == pytest.approx([0.1, 0, 0])


def test_path_fixture_rejects_linear_units():
    with pytest.raises(ValueError, match="rotations: expected a VirtualFixture with angular"):
        PathFixture(_path([[0, 0, 0], [0.1, 0, 0]]), VirtualFixture(linear=[[1, 0, 0]]))


def test_target_orientation_follows_the_waypoints():
    poses = [RigidTransform(RotationMatrix.MakeZRotation(a), [0.1 * a, 0.0, 0.0])
             for a in (0.0, 1.0)]
    point = Path(poses).closest([0.05, 0.0, 0.0], 0.05, 0.01)
    expected = RotationMatrix.MakeZRotation(0.5).matrix()
    assert point.R_WP.matrix() == pytest.approx(expected, abs=1e-3)
