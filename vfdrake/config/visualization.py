"""VisualizationParams: how a virtual-fixture run is drawn in Meshcat, loadable with
``yaml_load_typed``.

Example::

    from pydrake.common.yaml import yaml_load_typed
    params = yaml_load_typed(schema=VisualizationParams, data="{force_scale: 0.02}")
"""

import dataclasses
import math

from vfdrake.config.checked import Checked, check_ranges, field_path
from vfdrake.core.checks import require_int

VISUALIZATION_RANGES = {
    "publish_period": (1e-3, 10.0, "s"),
    "force_scale": (1e-6, 1.0, "m/N"),
    "torque_scale": (1e-6, 10.0, "m/(N*m)"),
    "fixture_half_length": (1e-3, 10.0, "m"),
    "arc_radius": (1e-3, 10.0, "m"),
    "triad_length": (1e-3, 10.0, "m"),
    "trail_spacing": (0.0, 1.0, "m"),
    "position_tolerance": (1e-6, 1.0, "m"),
    "orientation_tolerance": (1e-6, math.pi, "rad"),
}
"""VisualizationParams' number fields -> (low, high, unit), closed ranges: drawable sizes (a
millimetre to 10 m) and a scene update at most every millisecond."""

MAX_TRAIL_POINTS = 1_000_000
"""VisualizationParams.trail_max_points' upper bound."""


CAMERA_OFFSET = (1.05, -1.1, 0.55)
"""m, in W: where the default camera sits relative to the TCP, which it looks at (in front of
the tool, to its left and above it, so the fixture's lines and the arm are in view)."""


@dataclasses.dataclass
class VisualizationParams(Checked):
    """How a run is drawn in Meshcat (SI units).

    Every number is finite and in the range given in brackets (``VISUALIZATION_RANGES``).

    Args:
        publish_period: seconds between scene updates (30 Hz; never every step). [1e-3, 10]
        force_scale: arrow length per newton of force, m/N. [1e-6, 1]
        torque_scale: arrow length per newton-metre of torque, m/(N*m). [1e-6, 10]
        fixture_half_length: half the length of a fixture line, half the side of a plane, m.
            [1e-3, 10]
        arc_radius: radius of the arc drawn around an angular unit's axis, m. [1e-3, 10]
        triad_length: length of the target and TCP triad axes, m. [1e-3, 10]
        trail_spacing: minimum distance between stored trail points, m (0: keep every point).
            [0, 1]
        trail_max_points: the trail keeps this many most recent points, an integer in
            [2, 1000000].
        position_tolerance: |e_V position| up to which the deviation shows green, m; up to 5x
            this it shows amber, beyond it red. [1e-6, 1]
        orientation_tolerance: the same for |e_V orientation|, rad. [1e-6, pi]
    """

    publish_period: float = 1.0 / 30.0
    force_scale: float = 0.01
    torque_scale: float = 0.2
    fixture_half_length: float = 0.25
    arc_radius: float = 0.08
    triad_length: float = 0.06
    trail_spacing: float = 0.0005
    trail_max_points: int = 5000
    position_tolerance: float = 0.001
    orientation_tolerance: float = math.radians(1.0)

    def check(self, path: str) -> None:
        """Raises ValueError ``'<path>.<field>: expected <form>, got <value>'``."""
        check_ranges(self, path, VISUALIZATION_RANGES)
        require_int(field_path(path, "trail_max_points"), self.trail_max_points, 2,
                    MAX_TRAIL_POINTS)
