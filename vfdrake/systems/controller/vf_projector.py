"""VFProjector: the fixture's projections and the pose and deviation errors, every tick."""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import LeafSystem, ValueProducer

from vfdrake.core.fixtures import VirtualFixture


class VFProjector(LeafSystem):
    """Projections onto the fixture's subspaces U and V, and the errors of C from T (eqs. 2-14).

    .. pydrake_system::

        name: VFProjector
        input_ports:
        - X_WT
        - X_WC
        - fixture_in_world (optional)
        output_ports:
        - P_U
        - P_V
        - e
        - e_V

    Ports (all in W, Drake order, rotation first):
      - ``X_WT`` (abstract RigidTransform): target pose T in W, m.
      - ``X_WC`` (abstract RigidTransform): TCP pose C in W, m.
      - ``fixture_in_world`` (abstract vfdrake.core.fixtures.FixtureInWorld): optional; when
        connected, the subspace U in W of this tick, replacing ``fixture``'s (a PathFixture's
        tangent, a RegionFixture's boundary plane); unconnected, ``fixture`` gives U.
      - ``P_U`` (36): projection onto U, 6x6 row-major, dimensionless.
      - ``P_V`` (36): I - P_U, row-major.
      - ``e`` (6): pose error [e_r (rad); e_p (m)] (eqs. 10-13).
      - ``e_V`` (6): deviation error along V [rad; m] (eq. 14, swing-twist; see
        ``vfdrake.core.fixtures.deviation_error``).

    All four outputs are direct feedthrough. P_U and P_V come from the fixture rotated into
    W (a FixtureInWorld), cached on the pose of the fixture's frame only: computed once for a
    world-fixed fixture, when X_WT changes for a target-fixed one, every tick for a
    tcp-fixed one. e and e_V are computed together once per change of X_WT or X_WC.
    Everything that changes lives in the Context's cache (no state in the system).

    Args:
        fixture: a VirtualFixture.
    """

    def __init__(self, fixture):
        super().__init__()
        if not isinstance(fixture, VirtualFixture):
            raise TypeError(f"fixture: expected a VirtualFixture, got {type(fixture).__name__}")
        self._fixture = fixture
        pose = AbstractValue.Make(RigidTransform())
        self._X_WT = self.DeclareAbstractInputPort("X_WT", pose)
        self._X_WC = self.DeclareAbstractInputPort("X_WC", pose)
        in_world = AbstractValue.Make(fixture.in_world(np.eye(3)))
        self._given = self.DeclareAbstractInputPort("fixture_in_world", in_world)
        frame_pose = {"world": self.nothing_ticket(), "target": self._X_WT.ticket(),
                      "tcp": self._X_WC.ticket()}[fixture.frame]
        self._in_world = self.DeclareCacheEntry(
            "the fixture in W", ValueProducer(allocate=in_world.Clone, calc=self._calc_in_world),
            {frame_pose, self._given.ticket()})
        # A world-fixed fixture's FixtureInWorld, read directly (None: the cache entry's).
        self._world_fixed = fixture.in_world(None) if fixture.frame == "world" else None
        self._errors = self.DeclareCacheEntry(
            "e, e_V", ValueProducer(allocate=AbstractValue.Make((np.zeros(6), np.zeros(6))).Clone,
                                    calc=self._calc_errors),
            {self._X_WT.ticket(), self._X_WC.ticket(), self._in_world.ticket()})
        for name, entries in (("P_U", "P_U_entries"), ("P_V", "P_V_entries")):
            self.DeclareVectorOutputPort(name, 36, self._projection_output(entries),
                                         {self._in_world.ticket()})
        for name, index in (("e", 0), ("e_V", 1)):
            self.DeclareVectorOutputPort(name, 6, self._error_output(index),
                                         {self._errors.ticket()})

    def _calc_in_world(self, context, abstract_value):
        if self._given.HasValue(context):
            abstract_value.set_value(self._given.Eval(context))
            return
        frame = self._fixture.frame
        if frame == "world":
            abstract_value.set_value(self._fixture.in_world(None))
            return
        R_WF = (self._X_WC if frame == "tcp" else self._X_WT).Eval(context).rotation().matrix()
        abstract_value.set_value(self._fixture.in_world(R_WF))

    def _calc_errors(self, context, abstract_value):
        in_world = ((not self._given.HasValue(context) and self._world_fixed)
                    or self._in_world.Eval(context))
        e, e_V = in_world.errors(
            self._X_WT.Eval(context).GetAsMatrix34(), self._X_WC.Eval(context).GetAsMatrix34())
        abstract_value.set_value((np.array(e), np.array(e_V)))

    def _projection_output(self, entries):
        def calc(context, output):
            output.SetFromVector(getattr(self._in_world.Eval(context), entries))
        return calc

    def _error_output(self, index):
        def calc(context, output):
            output.SetFromVector(self._errors.Eval(context)[index])
        return calc
