"""TargetSource: the target pose X_WT, constant or moving with a constant twist."""

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import LeafSystem


class TargetSource(LeafSystem):
    """The virtual fixture's target T: X_WT(t) = exp(t [V_WT]) applied to X_WT0.

    The target's origin moves at ``v_WT`` (m/s, in W) and its frame turns at ``w_WT``
    (rad/s, in W, about its own origin). With a zero twist (the default, as in the paper's
    experiments) the output is computed once and cached.

    .. pydrake_system::

        name: TargetSource
        output_ports:
        - X_WT

    Output ports:
        X_WT: abstract RigidTransform, the target's pose in W (m).
    """

    def __init__(self, X_WT0, V_WT=None):
        """Args:
            X_WT0: RigidTransform, the target pose at t = 0.
            V_WT: twist [w (rad/s); v (m/s)] in W, (6,); None means a fixed target.
        """
        super().__init__()
        if not isinstance(X_WT0, RigidTransform):
            raise TypeError(f"X_WT0 must be a RigidTransform, got {type(X_WT0).__name__}")
        V_WT = np.zeros(6) if V_WT is None else np.asarray(V_WT, dtype=float)
        if V_WT.shape != (6,) or not np.all(np.isfinite(V_WT)):
            raise ValueError(f"V_WT must be a finite 6-vector [w; v] in W, got {V_WT!r}")
        self._X_WT0 = RigidTransform(X_WT0)
        self._V_WT = V_WT
        moving = np.any(V_WT != 0.0)
        self.DeclareAbstractOutputPort(
            "X_WT", lambda: AbstractValue.Make(RigidTransform()), self._calc_X_WT,
            prerequisites_of_calc={self.time_ticket() if moving else self.nothing_ticket()})

    def pose(self, t):
        """Returns X_WT at time t (s)."""
        w, v = self._V_WT[:3], self._V_WT[3:]
        angle = np.linalg.norm(w) * t
        R = (RotationMatrix(AngleAxis(angle, w / np.linalg.norm(w))) if angle > 0.0
             else RotationMatrix())
        return RigidTransform(R @ self._X_WT0.rotation(), self._X_WT0.translation() + v * t)

    def _calc_X_WT(self, context, output):
        output.set_value(self.pose(context.get_time()))
