"""Configs of the guided fixtures: a path (PathParams) and a region (RegionParams). SI units
(m, rad); positions and directions in W. Imports pydrake (the path is checked by building it);
not re-exported by ``vfdrake.config``."""

import dataclasses
import math

from pydrake.math import RigidTransform, RotationMatrix

from vfdrake.config.checked import Checked, field_path
from vfdrake.config.limits import MAX_POSITION
from vfdrake.core.checks import require, require_choice, require_number, require_vector
from vfdrake.core.paths import PATH_ENDS, Path
from vfdrake.core.regions import Box, Cone, Sphere

WINDOW_RANGE = (1e-4, 1.0)
"""m: PathParams.window's range."""

REGION_SHAPES = ("none", "box", "sphere", "cone")
REGION_STARTS = ("inside", "any")
MARGIN_RANGE = (0.0, 0.1)
"""m: RegionParams.margin's range."""


@dataclasses.dataclass
class PathParams(Checked):
    """A path fixture (``vfdrake.systems.controller.path_fixture.PathFixture``): the tool
    slides along a curve through waypoints, the target its closest point.

    Args:
        waypoints: positions in W (m, each component in [-10, 10]): none (no path, the
            default) or at least two, consecutive ones at least 0.1 mm apart, making a curve
            without cusps (a cubic through them, ``vfdrake.core.paths.Path``). The path's
            orientation is the scenario's X_WT rotation throughout.
        ends: "stop" (an open curve: the tool is held at its ends) or "wrap" (closed: the
            last waypoint joins the first; at least three).
        window: m, in [1e-4, 1]: how far along the curve, either way, the closest point is
            searched from the last one (more than the tool travels in a tick, less than the
            arc length between two branches that come near each other).
    """

    waypoints: list[list[float]] = dataclasses.field(default_factory=list)
    ends: str = "stop"
    window: float = 0.01

    @property
    def enabled(self) -> bool:
        """Whether a path is given (any waypoint)."""
        return bool(self.waypoints)

    def check(self, path):
        require_choice(field_path(path, "ends"), self.ends, PATH_ENDS)
        require_number(field_path(path, "window"), self.window, *WINDOW_RANGE, "m")
        require(isinstance(self.waypoints, list), field_path(path, "waypoints"),
                "a list of [x, y, z] positions", self.waypoints)
        for i, point in enumerate(self.waypoints):
            require_vector(f"{field_path(path, 'waypoints')}[{i}]", point, 3,
                           low=-MAX_POSITION, high=MAX_POSITION, unit="m")
        if self.enabled:
            self.to_path(RotationMatrix(), field_path(path, "waypoints"))

    def to_path(self, R_WT: RotationMatrix, field: str = "path.waypoints") -> Path:
        """The Path through the waypoints, at orientation R_WT throughout."""
        return Path([RigidTransform(R_WT, point) for point in self.waypoints], self.ends,
                    field=field)


@dataclasses.dataclass
class RegionParams(Checked):
    """A region fixture (``vfdrake.systems.controller.region_fixture.RegionFixture``): free
    inside, guided back in from outside.

    Args:
        shape: "none" (no region, the default), "box", "sphere" or "cone".
        center: the box's or sphere's centre in W, m (each in [-10, 10]).
        size: the box's edge lengths along W's x, y, z, m, each > 0 and at most 10.
        radius: the sphere's radius, m, in (0, 10].
        apex: the cone's apex in W, m (each in [-10, 10]), e.g. a trocar's pivot point.
        axis: the cone's axis from the apex into the region, in W (any non-zero length).
        half_angle: the cone's half opening angle, rad, in (0, pi/2).
        margin: m, in [0, 0.1]: how far inside the boundary a tool outside is guided.
        start: "inside" (the TCP's start must lie in the region, checked) or "any".
    """

    shape: str = "none"
    center: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 0.0])
    size: list[float] = dataclasses.field(default_factory=lambda: [0.1, 0.1, 0.1])
    radius: float = 0.05
    apex: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 0.0])
    axis: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, -1.0])
    half_angle: float = 0.3
    margin: float = 0.001
    start: str = "inside"

    @property
    def enabled(self) -> bool:
        """Whether a region is given (a shape other than "none")."""
        return self.shape != "none"

    def check(self, path):
        require_choice(field_path(path, "shape"), self.shape, REGION_SHAPES)
        require_choice(field_path(path, "start"), self.start, REGION_STARTS)
        require_number(field_path(path, "margin"), self.margin, *MARGIN_RANGE, "m")
        for name in ("center", "apex"):
            require_vector(field_path(path, name), getattr(self, name), 3, low=-MAX_POSITION,
                           high=MAX_POSITION, unit="m")
        require_vector(field_path(path, "size"), self.size, 3, low=-MAX_POSITION,
                       high=MAX_POSITION, unit="m")
        require_vector(field_path(path, "axis"), self.axis, 3, low=-1e6, high=1e6)
        require_number(field_path(path, "radius"), self.radius, -MAX_POSITION, MAX_POSITION,
                       "m")
        require_number(field_path(path, "half_angle"), self.half_angle, -math.pi, math.pi,
                       "rad")
        if self.enabled:
            self.to_region(path)

    def to_region(self, field: str = "region"):
        """The Box, Sphere or Cone (vfdrake.core.regions); ValueError naming the field for
        a region of zero or negative size."""
        if self.shape == "box":
            return Box(RigidTransform(self.center), [0.5 * x for x in self.size], field)
        if self.shape == "sphere":
            return Sphere(self.center, float(self.radius), field)
        return Cone(self.apex, self.axis, float(self.half_angle), field)
