"""VisualizationParams: how a virtual-fixture run is drawn in Meshcat, loadable with
``yaml_load_typed``.

Example::

    from pydrake.common.yaml import yaml_load_typed
    params = yaml_load_typed(schema=VisualizationParams, data="{force_scale: 0.02}")
"""

import dataclasses
import math

from vfdrake.config.checked import Checked, field_path
from vfdrake.core.checks import require, require_positive

# Fields that must be finite numbers > 0.
_POSITIVE_FIELDS = ("publish_period", "force_scale", "torque_scale", "fixture_half_length",
                    "arc_radius", "triad_length", "position_tolerance",
                    "orientation_tolerance")


@dataclasses.dataclass
class VisualizationParams(Checked):
    """How a run is drawn in Meshcat (SI units).

    Args:
        publish_period: seconds between scene updates (30 Hz; never every step).
        force_scale: arrow length per newton of force, m/N.
        torque_scale: arrow length per newton-metre of torque, m/(N*m).
        fixture_half_length: half the length of a fixture line, half the side of a plane, m.
        arc_radius: radius of the arc drawn around an angular unit's axis, m.
        triad_length: length of the target and TCP triad axes, m.
        trail_spacing: minimum distance between stored trail points, m (0: keep every point).
        trail_max_points: the trail keeps this many most recent points (an int >= 2).
        position_tolerance: |e_V position| up to which the deviation shows green, m; up to 5x
            this it shows amber, beyond it red.
        orientation_tolerance: the same for |e_V orientation|, rad.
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
        for name in _POSITIVE_FIELDS:
            require_positive(field_path(path, name), getattr(self, name))
        require_positive(field_path(path, "trail_spacing"), self.trail_spacing,
                         allow_zero=True)
        points = self.trail_max_points
        require(isinstance(points, int) and points >= 2, field_path(path, "trail_max_points"),
                "an int >= 2", points)
