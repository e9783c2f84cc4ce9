"""Regions (vfdrake.core.regions) and RegionFixture: signed distance and outward normal at
faces, edges, corners and the cone's apex; guidance back inside."""

import math

import numpy as np
import pytest
from pydrake.math import RigidTransform, RotationMatrix

from vfdrake.core.fixtures import VirtualFixture
from vfdrake.core.regions import Box, Cone, Sphere, boundary_plane_basis
from vfdrake.systems.controller.region_fixture import RegionFixture

BOX = Box(RigidTransform([1.0, 0.0, 0.0]), [0.1, 0.2, 0.3])
SQRT_HALF = math.sqrt(0.5)


@pytest.mark.parametrize("p, d, n", [
    ([1.0, 0.0, 0.0], -0.1, [1.0, 0.0, 0.0]),            # centre: the nearest face (x)
    ([1.15, 0.0, 0.0], 0.05, [1.0, 0.0, 0.0]),           # outside a face
    ([1.0, -0.19, 0.0], -0.01, [0.0, -1.0, 0.0]),        # inside, near a face
    ([1.2, 0.3, 0.0], math.hypot(0.1, 0.1), [SQRT_HALF, SQRT_HALF, 0.0]),  # off an edge
    ([1.1, 0.2, 0.3], 0.0, None),                        # on a corner
    ([0.8, -0.3, -0.4], math.sqrt(0.03), [-1 / math.sqrt(3)] * 3),  # off a corner
])
def test_box_distance_and_normal(p, d, n):
    distance, normal = BOX.signed_distance(p)
    assert distance == pytest.approx(d, abs=1e-12)
    assert np.linalg.norm(normal) == pytest.approx(1.0)
    if n is not None:
        assert normal == pytest.approx(n)


def test_rotated_box_normal_is_in_world():
    box = Box(RigidTransform(RotationMatrix.MakeZRotation(math.pi / 2), [0, 0, 0]),
              [0.1, 0.2, 0.3])
    distance, normal = box.signed_distance([0.25, 0.0, 0.0])  # along the box's y
    assert distance == pytest.approx(0.05) and normal == pytest.approx([1.0, 0.0, 0.0])


def test_sphere():
    sphere = Sphere([0.0, 0.0, 1.0], 0.1)
    assert sphere.signed_distance([0.0, 0.3, 1.0])[0] == pytest.approx(0.2)
    assert sphere.signed_distance([0.0, 0.3, 1.0])[1] == pytest.approx([0.0, 1.0, 0.0])
    assert sphere.signed_distance([0.0, 0.0, 1.0])[0] == pytest.approx(-0.1)


CONE = Cone([0.0, 0.0, 0.0], [0.0, 0.0, -2.0], math.radians(30))


@pytest.mark.parametrize("p, d, n", [
    ([0.0, 0.0, -0.1], -0.1 * math.sin(math.radians(30)), None),   # on the axis, inside
    ([0.1, 0.0, -0.1], 0.1 * math.cos(math.radians(30)) - 0.1 * math.sin(math.radians(30)),
     [math.cos(math.radians(30)), 0.0, math.sin(math.radians(30))]),  # outside the side
    ([0.0, 0.0, 0.05], 0.05, [0.0, 0.0, 1.0]),       # behind the apex, on the axis
    ([0.1, 0.0, 0.1], math.hypot(0.1, 0.1), [SQRT_HALF, 0.0, SQRT_HALF]),  # off the apex
    ([0.0, 0.0, 0.0], 0.0, None),                    # the apex itself
])
def test_cone_distance_and_normal(p, d, n):
    distance, normal = CONE.signed_distance(p)
    assert distance == pytest.approx(d, abs=1e-12)
    assert np.linalg.norm(normal) == pytest.approx(1.0)
    if n is not None:
        assert normal == pytest.approx(n)


def test_cone_distance_is_continuous_across_the_apex_region():
    # Just on either side of the line normal to the surface through the apex.
    alpha = math.radians(30)
    edge = np.array([math.cos(alpha), 0.0, math.sin(alpha)])  # outward normal at the apex
    for eps in (1e-6, -1e-6):
        along = np.array([math.sin(alpha), 0.0, -math.cos(alpha)])  # down the surface
        distance, _ = CONE.signed_distance(0.1 * edge + eps * along)
        assert distance == pytest.approx(0.1, abs=1e-5)


@pytest.mark.parametrize("make, message", [
    (lambda: Box(RigidTransform(), [0.1, 0.0, 0.1]), "region.size: expected three sizes > 0"),
    (lambda: Box(RigidTransform(), [0.1, -0.1, 0.1]), "region.size"),
    (lambda: Sphere([0, 0, 0], 0.0), "region.radius: expected a radius > 0"),
    (lambda: Cone([0, 0, 0], [0, 0, 1], 0.0), "region.half_angle"),
    (lambda: Cone([0, 0, 0], [0, 0, 1], math.pi / 2), "region.half_angle"),
    (lambda: Cone([0, 0, 0], [0, 0, 0], 0.3), "region.axis"),
])
def test_bad_regions(make, message):
    with pytest.raises(ValueError, match=message):
        make()


def test_boundary_plane_basis_is_orthonormal_and_normal():
    n = np.array([1.0, 2.0, -2.0]) / 3.0
    basis = boundary_plane_basis(n)
    assert basis.T @ basis == pytest.approx(np.eye(2))
    assert n @ basis == pytest.approx([0.0, 0.0])


def _region_fixture(p_WC):
    system = RegionFixture(Sphere([0.0, 0.0, 0.0], 0.1), VirtualFixture(), RotationMatrix(),
                           margin=0.002)
    context = system.CreateDefaultContext()
    system.GetInputPort("X_WC").FixValue(context, RigidTransform(np.asarray(p_WC)))
    return system, context


def test_region_fixture_inside_is_free():
    system, context = _region_fixture([0.05, 0.0, 0.0])
    in_world = system.GetOutputPort("fixture_in_world").Eval(context)
    assert in_world.P_U[3:, 3:] == pytest.approx(np.eye(3))
    assert system.GetOutputPort("X_WT").Eval(context).translation() == pytest.approx(
        [0.05, 0.0, 0.0])
    assert system.GetOutputPort("signed_distance").Eval(context)[0] == pytest.approx(-0.05)


def test_region_fixture_outside_guides_back_along_the_normal():
    system, context = _region_fixture([0.0, 0.13, 0.0])
    in_world = system.GetOutputPort("fixture_in_world").Eval(context)
    assert in_world.P_U[3:, 3:] == pytest.approx(np.diag([1.0, 0.0, 1.0]))
    assert system.GetOutputPort("X_WT").Eval(context).translation() == pytest.approx(
        [0.0, 0.098, 0.0])
    e, e_V = in_world.errors(system.GetOutputPort("X_WT").Eval(context).GetAsMatrix34(),
                             RigidTransform([0.0, 0.13, 0.0]).GetAsMatrix34())
    assert e_V[3:] == pytest.approx([0.0, -0.032, 0.0])
