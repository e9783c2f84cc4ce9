"""Draws a guided fixture's geometry in Meshcat: a PathFixture's curve, a RegionFixture's box,
sphere or cone (``/vfdrake/guidance``). Static: drawn once, so it is in every recording and
replay; the moving target (the curve's closest point, or the point a region guides back to)
is the FixtureVisualizer's ``target`` triad. Positions in W, m."""

import math

import numpy as np
from pydrake.geometry import Box, Meshcat, MeshcatCone, Rgba, Sphere
from pydrake.math import RigidTransform

from vfdrake.core import regions
from vfdrake.visualization.drawing import ROOT
from vfdrake.visualization.geometry import rotation_z_along

GUIDANCE = f"{ROOT}/guidance"
"""The Meshcat path of the guided fixture's drawing."""
PATH_RGBA = Rgba(0.15, 0.55, 0.95, 1.0)
REGION_RGBA = Rgba(0.15, 0.55, 0.95, 0.2)
CONE_DRAWN_LENGTH = 0.2
"""m: how much of an (infinite) cone is drawn, from its apex."""


def draw_guidance(meshcat: Meshcat, guided_fixture) -> None:
    """Draws ``guided_fixture`` (a PathFixture: its curve as a line; a RegionFixture: its
    region, translucent) under GUIDANCE, replacing what was there."""
    meshcat.Delete(GUIDANCE)
    if hasattr(guided_fixture, "path"):
        meshcat.SetLine(f"{GUIDANCE}/path", guided_fixture.path.points.T, 3.0, PATH_RGBA)
        return
    shape, X_WG = _region_shape(guided_fixture.region)
    meshcat.SetObject(f"{GUIDANCE}/region", shape, REGION_RGBA)
    meshcat.SetTransform(f"{GUIDANCE}/region", X_WG)


def _region_shape(region):
    """(shape, X_WG): the Meshcat shape of ``region`` and its pose in W."""
    if isinstance(region, regions.Box):
        return Box(*(2.0 * region.half_extents)), region.X_WB
    if isinstance(region, regions.Sphere):
        return Sphere(region.radius), RigidTransform(region.center)
    radius = CONE_DRAWN_LENGTH * math.tan(region.half_angle)
    return (MeshcatCone(CONE_DRAWN_LENGTH, radius, radius),
            RigidTransform(rotation_z_along(np.asarray(region.axis)), region.apex))
