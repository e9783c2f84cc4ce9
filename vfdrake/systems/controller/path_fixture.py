"""PathFixture: a virtual fixture along a curve, the target its closest point to the TCP."""

import numpy as np
from pydrake.systems.framework import BasicVector

from vfdrake.config import CONTROLLER_PERIOD
from vfdrake.core.checks import require_period, require_positive
from vfdrake.core.fixtures import VirtualFixture
from vfdrake.core.paths import Path
from vfdrake.systems.controller.guided_fixture_base import GuidedFixtureBase

DEFAULT_WINDOW = 0.01
"""m: how far along the curve (either way) the closest point is searched from the last one."""

_NO_LINEAR = np.zeros((3, 0))


class PathFixture(GuidedFixtureBase):
    """A fixture along a Path: at each tick the target T is the closest point of the curve to
    the TCP, searched within ``window`` of arc length of the last one (so a curve that comes
    back near itself never makes T jump), the preferred translation is the curve's tangent
    there, and e_V (VFProjector's) the deviation from that point.

    .. pydrake_system::

        name: PathFixture
        input_ports:
        - X_WC
        output_ports:
        - X_WT
        - fixture_in_world
        - progress

    Ports: ``X_WC``, ``X_WT`` and ``fixture_in_world`` as GuidedFixtureBase's (T's rotation
    is the path's at that point); ``progress`` (2): the tracked point's [arc length s (m);
    fraction s / length], the discrete state, updated every ``period`` (the value at the
    last tick). At an end of an open path ("stop") with the TCP beyond it, the tangent leaves
    U: T is the end point and the whole offset from it is deviation (the tool is held there);
    on a closed path ("wrap") s wraps to [0, length).

    Args:
        path: a vfdrake.core.paths.Path.
        rotations: VirtualFixture of the rotations kept free (angular units only).
        period: s, the tick at which the tracked arc length is stored (the controller's).
        window: m, > 0, the search's reach along the curve from the last point; it must
            exceed the tool's travel in one tick.
        initial_s: m, the arc length tracking starts from (e.g. ``path.closest_global`` of
            the start pose).
    """

    def __init__(self, path: Path, rotations: VirtualFixture, period: float = CONTROLLER_PERIOD,
                 window: float = DEFAULT_WINDOW, initial_s: float = 0.0):
        if not isinstance(path, Path):
            raise TypeError(f"path: expected a vfdrake.core.paths.Path, got "
                            f"{type(path).__name__}")
        require_period("period", period)
        require_positive("window", window)
        self._path, self._window = path, float(window)
        super().__init__(rotations)
        start = self._initial_s = path.point_at(initial_s).s
        state = self.DeclareDiscreteState(BasicVector([start, start / path.length]))
        self.DeclareStateOutputPort("progress", state)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._store)

    @property
    def path(self) -> Path:
        """The Path followed."""
        return self._path

    @property
    def initial_s(self) -> float:
        """m, the arc length tracking starts from."""
        return self._initial_s

    def _guide(self, context, X_WC):
        s_last = context.get_discrete_state_vector().GetAtIndex(0)
        point = self._path.closest(X_WC.translation(), s_last, self._window)
        basis = _NO_LINEAR if point.beyond_end else point.tangent_W.reshape(3, 1)
        return point.p_W, point.R_WP, basis, point

    def _store(self, context, discrete_state):
        s = self.guidance(context).value.s
        discrete_state.get_mutable_vector().SetFromVector([s, s / self._path.length])
