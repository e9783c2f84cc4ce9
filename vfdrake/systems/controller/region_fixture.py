"""RegionFixture: free motion inside a volume, guidance back in from its boundary."""

import numpy as np
from pydrake.math import RotationMatrix

from vfdrake.core.checks import require_number
from vfdrake.core.fixtures import VirtualFixture
from vfdrake.core.regions import boundary_plane_basis
from vfdrake.systems.controller.guided_fixture_base import GuidedFixtureBase

DEFAULT_MARGIN = 1e-3
"""m: how far inside the boundary the target of a tool outside lies."""

MAX_MARGIN = 0.1
"""m: the largest margin."""

_FREE = np.eye(3)


class RegionFixture(GuidedFixtureBase):
    """A fixture inside a region (a vfdrake.core.regions Box, Sphere or Cone): inside, every
    translation is preferred (U holds all three) and T is C's own position, so e_V's
    translation is zero; outside, the outward normal n joins V (U's translations are the
    boundary's tangent plane) and T lies ``margin`` inside the boundary, so that e_V =
    -(d + margin) n and manual or autonomous compensation push the tool back in with the
    same laws as for a fixed subspace. The margin brings the tool strictly inside, where it
    is free again (guidance, not the safety walls' stop).

    .. pydrake_system::

        name: RegionFixture
        input_ports:
        - X_WC
        output_ports:
        - X_WT
        - fixture_in_world
        - signed_distance

    Ports: ``X_WC``, ``X_WT`` and ``fixture_in_world`` as GuidedFixtureBase's (T's rotation
    is ``R_WT``); ``signed_distance`` (1): C's signed distance to the boundary, m (< 0
    inside), direct feedthrough.

    Args:
        region: a Box, Sphere or Cone of vfdrake.core.regions.
        rotations: VirtualFixture of the rotations kept free (angular units only).
        R_WT: the orientation target (RotationMatrix; the rotations not in ``rotations``
            are guided to it).
        margin: m, in [0, 0.1].
    """

    def __init__(self, region, rotations: VirtualFixture, R_WT: RotationMatrix,
                 margin: float = DEFAULT_MARGIN):
        if not hasattr(region, "signed_distance"):
            raise TypeError(f"region: expected a Box, Sphere or Cone, got "
                            f"{type(region).__name__}")
        require_number("margin", margin, 0.0, MAX_MARGIN, "m")
        self._region, self._R_WT, self._margin = region, RotationMatrix(R_WT), float(margin)
        super().__init__(rotations)
        self.DeclareVectorOutputPort("signed_distance", 1, self._calc_distance,
                                     {self.all_input_ports_ticket()})

    @property
    def region(self):
        """The region."""
        return self._region

    def _guide(self, context, X_WC):
        p_WC = X_WC.translation()
        d, n_W = self._region.signed_distance(p_WC)
        if d <= 0.0:
            return p_WC, self._R_WT, _FREE, d
        return p_WC - (d + self._margin) * n_W, self._R_WT, boundary_plane_basis(n_W), d

    def _calc_distance(self, context, output):
        output.SetAtIndex(0, self.guidance(context).value)
