"""VFProjector: the fixture's projections and the pose and deviation errors, every tick."""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import LeafSystem, ValueProducer

from vfdrake.core.fixtures import VirtualFixture, projection_and_errors


class VFProjector(LeafSystem):
    """Projections onto the fixture's subspaces U and V, and the errors of C from T (eqs. 2-14).

    .. pydrake_system::

        name: VFProjector
        input_ports:
        - X_WT
        - X_WC
        output_ports:
        - P_U
        - P_V
        - e
        - e_V

    Ports (all in W, Drake order, rotation first):
      - ``X_WT`` (abstract RigidTransform): target pose T in W, m.
      - ``X_WC`` (abstract RigidTransform): TCP pose C in W, m.
      - ``P_U`` (36): projection onto U, 6x6 row-major, dimensionless.
      - ``P_V`` (36): I - P_U, row-major.
      - ``e`` (6): pose error [e_r (rad); e_p (m)] (eqs. 10-13).
      - ``e_V`` (6): deviation error along V [rad; m] (eq. 14, swing-twist; see
        ``vfdrake.core.fixtures.deviation_error``).

    All four outputs are direct feedthrough, computed together once per context change.

    Args:
        fixture: a VirtualFixture.
    """

    def __init__(self, fixture):
        super().__init__()
        if not isinstance(fixture, VirtualFixture):
            raise TypeError(f"fixture: expected a VirtualFixture, got {type(fixture).__name__}")
        self._fixture = fixture
        self._identity = np.eye(6).ravel()
        pose = AbstractValue.Make(RigidTransform())
        self._X_WT = self.DeclareAbstractInputPort("X_WT", pose)
        self._X_WC = self.DeclareAbstractInputPort("X_WC", pose)
        self._results = self.DeclareCacheEntry(
            "P_U, P_V, e, e_V",
            ValueProducer(allocate=AbstractValue.Make(np.zeros(84)).Clone, calc=self._calc),
            {self._X_WT.ticket(), self._X_WC.ticket()})
        for name, part in (("P_U", slice(0, 36)), ("P_V", slice(36, 72)),
                           ("e", slice(72, 78)), ("e_V", slice(78, 84))):
            self.DeclareVectorOutputPort(
                name, part.stop - part.start, self._output(part),
                {self._results.ticket()})

    def _calc(self, context, abstract_value):
        X_WT = self._X_WT.Eval(context)
        X_WC = self._X_WC.Eval(context)
        P_U, e, e_V = projection_and_errors(self._fixture, X_WT, X_WC)
        results = abstract_value.get_mutable_value()
        results[:36] = P_U.ravel()
        results[36:72] = self._identity - results[:36]
        results[72:78] = e
        results[78:] = e_V

    def _output(self, part):
        def calc(context, output):
            output.SetFromVector(self._results.Eval(context)[part])
        return calc
