"""CompensatorBase: the ports and input handling every compensator system shares."""

from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import LeafSystem

from vfdrake.admittance import AdmittanceLaw
from vfdrake.params import AdmittanceParams


class CompensatorBase(LeafSystem):
    """Base of the compensators: wrench, projections and deviation in, commanded twist out.

    Ports (all at C in W, Drake order, rotation first):
      - ``wrench`` (6): [tau (N*m); f (N)] the hand applies to the tool at C, in W.
      - ``P_U`` (36), ``P_V`` (36): projections onto U and V, row-major (from VFProjector).
      - ``e_V`` (6): deviation error along V, [rad; m].
      - ``X_WC`` (abstract RigidTransform): TCP pose; read only when a gain is given per
        component (eq. 7, components in the TCP frame), may stay unconnected otherwise.
      - ``V_WC_command`` (6): commanded twist of C in W, [w (rad/s); v (m/s)].

    Subclasses implement ``_twist(context, gamma, P_U, P_V, e_V, R_WC)``.

    Args:
        params: AdmittanceParams (None: the defaults).
    """

    def __init__(self, params=None):
        super().__init__()
        self._law = AdmittanceLaw(AdmittanceParams() if params is None else params)
        self._wrench = self.DeclareVectorInputPort("wrench", 6)
        self._P_U = self.DeclareVectorInputPort("P_U", 36)
        self._P_V = self.DeclareVectorInputPort("P_V", 36)
        self._e_V = self.DeclareVectorInputPort("e_V", 6)
        self._X_WC = self.DeclareAbstractInputPort("X_WC", AbstractValue.Make(RigidTransform()))
        self.DeclareVectorOutputPort("V_WC_command", 6, self._calc_twist)

    def _rotation_if_needed(self, context):
        if not self._law.needs_tcp_rotation:
            return None
        if not self._X_WC.HasValue(context):
            raise ValueError(
                f"{self.get_name()}: per-component gains need the X_WC input connected")
        return self._X_WC.Eval(context).rotation().matrix()

    def _inputs(self, context):
        """(gamma, P_U, P_V, e_V, R_WC) from the input ports."""
        return (self._wrench.Eval(context), self._P_U.Eval(context).reshape(6, 6),
                self._P_V.Eval(context).reshape(6, 6), self._e_V.Eval(context),
                self._rotation_if_needed(context))

    def _calc_twist(self, context, output):
        output.SetFromVector(self._twist(context, *self._inputs(context)))

    def _twist(self, context, gamma, P_U, P_V, e_V, R_WC):
        raise NotImplementedError
