"""GuidedFixtureBase: the ports a fixture whose target and directions follow the TCP shares."""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import LeafSystem, ValueProducer

from vfdrake.core.fixtures import FixtureInWorld, VirtualFixture, with_linear_basis


class Guidance:
    """One tick's guidance: ``X_WT`` (RigidTransform), ``in_world`` (FixtureInWorld) and
    ``value`` (the subclass's figure: a PathPoint, or the region's signed distance)."""

    __slots__ = ("X_WT", "in_world", "value")

    def __init__(self, X_WT, in_world, value):
        self.X_WT, self.in_world, self.value = X_WT, in_world, value


class GuidedFixtureBase(LeafSystem):
    """Base of PathFixture and RegionFixture: X_WC in, a target X_WT and the fixture's
    directions in W out, for VFProjector's ``X_WT`` and ``fixture_in_world`` inputs.

    Ports:
      - ``X_WC`` (abstract RigidTransform): the TCP pose C in W, m (the controller's
        ``X_WC`` output).
      - ``X_WT`` (abstract RigidTransform): the target T in W, m: the point the tool is
        guided to, with the fixture's orientation target.
      - ``fixture_in_world`` (abstract vfdrake.core.fixtures.FixtureInWorld): the preferred
        subspace U in W at this tick: the translational directions the subclass chooses and
        the rotational units of ``rotations`` (rotated into W by their frame).

    Both outputs come from one computation per change of X_WC (or of the state).
    Subclasses implement ``_guide(context, X_WC)`` returning ``(p_WT, R_WT, linear_basis,
    value)``: the target's position (3,) and rotation (RotationMatrix), the (3, p)
    orthonormal translational directions in W and the figure kept in Guidance.value.

    Args:
        rotations: a VirtualFixture with angular units only (the rotations left free, in its
            frame: "world", "target" (T's) or "tcp"); no linear units (the subclass sets
            them).
    """

    def __init__(self, rotations: VirtualFixture):
        super().__init__()
        if not isinstance(rotations, VirtualFixture) or rotations.linear:
            raise ValueError("rotations: expected a VirtualFixture with angular units only "
                             "(the translational directions are the guided fixture's), got "
                             f"{rotations!r}")
        self._rotations = rotations
        pose = AbstractValue.Make(RigidTransform())
        self._X_WC = self.DeclareAbstractInputPort("X_WC", pose)
        blank = Guidance(RigidTransform(), rotations.in_world(np.eye(3)), None)
        self._guidance = self.DeclareCacheEntry(
            "guidance", ValueProducer(allocate=AbstractValue.Make(blank).Clone,
                                      calc=self._calc_guidance),
            {self._X_WC.ticket(), self.all_state_ticket()})
        self.DeclareAbstractOutputPort(
            "X_WT", pose.Clone, lambda context, value: value.set_value(
                self._guidance.Eval(context).X_WT), {self._guidance.ticket()})
        self.DeclareAbstractOutputPort(
            "fixture_in_world", AbstractValue.Make(blank.in_world).Clone,
            lambda context, value: value.set_value(self._guidance.Eval(context).in_world),
            {self._guidance.ticket()})

    def guidance(self, context) -> Guidance:
        """This tick's Guidance (target, fixture in W and the subclass's figure)."""
        return self._guidance.Eval(context)

    def _calc_guidance(self, context, abstract_value):
        X_WC = self._X_WC.Eval(context)
        p_WT, R_WT, linear_basis, value = self._guide(context, X_WC)
        X_WT = RigidTransform(R_WT, p_WT)
        rotations = self._rotations.in_world(self._rotations.rotation_to_world(X_WT, X_WC))
        in_world: FixtureInWorld = with_linear_basis(rotations, linear_basis)
        abstract_value.set_value(Guidance(X_WT, in_world, value))

    def _guide(self, context, X_WC):
        raise NotImplementedError
