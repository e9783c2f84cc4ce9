"""Meshcat drawing primitives of a virtual-fixture scene: triads, arrows, the fixture, the
deviation marker, their colours and the default camera.

Every ``set_*`` function takes ``time``: the recording time in s (None: live only), so a
Meshcat recording (``vfdrake.visualization.replay``) captures the animation. Positions and
poses are in W, m.
"""

import math

import numpy as np
from pydrake.geometry import Box, Cylinder, Meshcat, MeshcatCone, Rgba, Sphere
from pydrake.math import RigidTransform, RotationMatrix

from vfdrake.config.visualization import VisualizationParams
from vfdrake.visualization.geometry import (
    arc_points,
    arrow_pose,
    linear_fixture_kind,
    linear_fixture_pose,
    rotation_z_along,
)

ROOT = "/vfdrake"

FIXTURE_RGBA = Rgba(0.15, 0.55, 0.95, 0.35)
ARC_RGBA = Rgba(0.15, 0.55, 0.95, 1.0)
TRAIL_RGBA = Rgba(0.9, 0.5, 0.1, 1.0)
ARROW_RGBA = {
    "force": Rgba(0.85, 0.2, 0.2, 1.0),
    "force_preferred": Rgba(0.1, 0.75, 0.25, 1.0),
    "torque": Rgba(0.6, 0.2, 0.8, 1.0),
    "torque_preferred": Rgba(0.1, 0.65, 0.65, 1.0),
}
DEVIATION_RGBA = {
    "ok": Rgba(0.1, 0.8, 0.2, 0.9),
    "warn": Rgba(1.0, 0.75, 0.0, 0.9),
    "bad": Rgba(0.9, 0.1, 0.1, 0.9),
}
DEVIATION_LEVELS = ("ok", "warn", "bad")


def add_triad(meshcat: Meshcat, path: str, length: float, radius: float | None = None,
              opacity: float = 1.0) -> None:
    """Adds x (red), y (green), z (blue) axes of ``length`` m (radius m, default length/25)
    under ``path``."""
    radius = radius or length / 25.0
    axes = (("x", RotationMatrix.MakeYRotation(math.pi / 2), [length / 2, 0, 0], (1, 0, 0)),
            ("y", RotationMatrix.MakeXRotation(-math.pi / 2), [0, length / 2, 0], (0, 1, 0)),
            ("z", RotationMatrix(), [0, 0, length / 2], (0, 0, 1)))
    for name, rotation, offset, rgb in axes:
        meshcat.SetObject(f"{path}/{name}", Cylinder(radius, length), Rgba(*rgb, opacity))
        meshcat.SetTransform(f"{path}/{name}", RigidTransform(rotation, offset))


def add_arrow(meshcat: Meshcat, path: str, rgba: Rgba, radius: float = 0.004) -> None:
    """Adds an arrow (shaft radius in m) under ``path`` that ``set_arrow`` points and
    stretches."""
    meshcat.SetObject(f"{path}/shaft", Cylinder(radius, 1.0), rgba)
    meshcat.SetObject(f"{path}/head", MeshcatCone(4 * radius, 2 * radius, 2 * radius), rgba)


def set_arrow(meshcat: Meshcat, path: str, p_WC: np.ndarray, vector: np.ndarray,
              scale: float, time: float | None = None) -> None:
    """Points the arrow at ``path`` from p_WC along ``vector`` (in W) with length
    |vector| * scale (m).

    A (near) zero vector hides the arrow.
    """
    X_WA = arrow_pose(p_WC, vector)
    meshcat.SetProperty(path, "visible", X_WA is not None, time)
    if X_WA is None:
        return
    length = max(float(np.linalg.norm(vector)) * scale, 1e-6)
    meshcat.SetTransform(path, X_WA, time)
    meshcat.SetTransform(f"{path}/shaft", RigidTransform([0.0, 0.0, length / 2.0]), time)
    meshcat.SetProperty(f"{path}/shaft", "scale", [1.0, 1.0, length], time)
    head = RigidTransform(RotationMatrix.MakeXRotation(math.pi), [0.0, 0.0, length + 0.016])
    meshcat.SetTransform(f"{path}/head", head, time)


def add_fixture(meshcat: Meshcat, path: str, angular: list[np.ndarray],
                linear: list[np.ndarray], params: VisualizationParams) -> None:
    """Adds the drawing of a fixture's units under ``path``: ``linear`` a line (1 unit) or a
    plane (2 units), ``angular_i`` an axis with an arc per angular unit.

    Args:
        angular, linear: the unit directions from ``geometry.split_directions`` (their number
            fixes what is drawn; their directions are set by ``set_fixture``).
        params: the sizes (``fixture_half_length``, ``arc_radius``, m).
    """
    meshcat.Delete(path)
    size = 2.0 * params.fixture_half_length
    kind = linear_fixture_kind(linear)
    if kind == "line":
        meshcat.SetObject(f"{path}/linear", Cylinder(0.002, size), FIXTURE_RGBA)
    elif kind == "plane":
        meshcat.SetObject(f"{path}/linear", Box(size, size, 0.001), FIXTURE_RGBA)
    for i in range(len(angular)):
        _add_angular_axis(meshcat, f"{path}/angular_{i}", size, params.arc_radius)


def _add_angular_axis(meshcat, path, size, arc_radius):
    """An axis of ``size`` m along z with an arc of ``arc_radius`` m ending in an arrowhead."""
    meshcat.SetObject(f"{path}/axis", Cylinder(0.002, size), FIXTURE_RGBA)
    arc = arc_points(arc_radius)
    meshcat.SetLine(f"{path}/arc", arc, 3.0, ARC_RGBA)
    end, before = arc[:, -1], arc[:, -2]
    meshcat.SetObject(f"{path}/arrow", MeshcatCone(0.015, 0.006, 0.006), ARC_RGBA)
    meshcat.SetTransform(f"{path}/arrow", RigidTransform(rotation_z_along(before - end), end))


def set_fixture(meshcat: Meshcat, path: str, angular: list[np.ndarray],
                linear: list[np.ndarray], p_WT: np.ndarray, time: float | None = None) -> None:
    """Poses the fixture drawing made by ``add_fixture`` at the target origin p_WT (m, in W),
    along the unit directions ``angular`` and ``linear`` (in W)."""
    X_WF = linear_fixture_pose(linear, p_WT)
    if X_WF is not None:
        meshcat.SetTransform(f"{path}/linear", X_WF, time)
    for i, axis in enumerate(angular):
        meshcat.SetTransform(f"{path}/angular_{i}",
                             RigidTransform(rotation_z_along(axis), p_WT), time)


def add_deviation_marker(meshcat: Meshcat, path: str, radius: float = 0.012) -> None:
    """Adds one sphere (radius m) per deviation level under ``path``; ``set_deviation`` shows
    one."""
    for level in DEVIATION_LEVELS:
        meshcat.SetObject(f"{path}/{level}", Sphere(radius), DEVIATION_RGBA[level])


def set_deviation(meshcat: Meshcat, path: str, p_WC: np.ndarray, level: int,
                  time: float | None = None) -> None:
    """Moves the deviation marker to p_WC (m, in W) and shows the sphere of ``level`` (0, 1
    or 2, from ``geometry.deviation_level``)."""
    meshcat.SetTransform(path, RigidTransform(p_WC), time)
    for i, name in enumerate(DEVIATION_LEVELS):
        meshcat.SetProperty(f"{path}/{name}", "visible", i == level, time)
