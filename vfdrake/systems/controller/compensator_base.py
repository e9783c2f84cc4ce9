"""CompensatorBase: the ports and input handling every compensator system shares."""

import warnings

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import LeafSystem, ValueProducer

from vfdrake.config import AdmittanceParams
from vfdrake.config.checked import validated
from vfdrake.core.admittance import AdmittanceLaw
from vfdrake.core.compensation_law import NO_CORRECTION


def checked_params(owner: str, params) -> AdmittanceParams:
    """``params`` (None: the defaults) checked as ``<owner>.params``."""
    return validated(AdmittanceParams() if params is None else params, AdmittanceParams,
                     f"{owner}.params")


class CompensatorBase(LeafSystem):
    """Base of the compensators: wrench, projections and deviation in, commanded twist out.

    Ports (all at C in W, Drake order, rotation first):
      - ``wrench`` (6): [tau (N*m); f (N)] the hand applies to the tool at C, in W.
      - ``P_U`` (36), ``P_V`` (36): projections onto U and V, row-major (from VFProjector).
      - ``e_V`` (6): deviation error along V, [rad; m].
      - ``X_WC`` (abstract RigidTransform): TCP pose; read only when a gain is given per
        component (eq. 7, components in the TCP frame), may stay unconnected otherwise.
      - ``V_WC_command`` (6): commanded twist of C in W, [w (rad/s); v (m/s)].
      - ``V_WC_correction`` (6): the part of V_WC_command that the robot makes on its own,
        the autonomous correction k_V e_V [rad/s; m/s] (zero for manual compensation), so
        that DifferentialIK can cap it (vfdrake.core.safety.cap_correction).

    A user's law is not a subclass: it is a ``vfdrake.CompensationLaw`` (a pure function
    object), which ``LawCompensator`` wraps. Inside the package, subclasses implement
    ``_twists(context, gamma, P_U, P_V, e_V, R_WC)`` returning ``(V_WC_command,
    V_WC_correction)``; both outputs share one computation per context. A subclass whose
    correction is always zero passes ``zero_correction=True``: then ``V_WC_correction`` is
    computed once and ``V_WC_command`` straight from the law (one Python call per tick
    instead of three).

    Args:
        params: AdmittanceParams (None: the defaults).
        zero_correction: whether V_WC_correction is always zero (None: the class's
            ``ZERO_CORRECTION``).
    """

    ZERO_CORRECTION = False
    """Whether V_WC_correction is always zero (the robot never moves on its own)."""

    def __init__(self, params=None, zero_correction: bool | None = None):
        super().__init__()
        if not type(self)._twists.__module__.startswith("vfdrake."):
            warnings.warn(f"{type(self).__name__}: a CompensatorBase subclass overriding "
                          "_twists is deprecated and will stop working in the next release; "
                          "write a vfdrake.CompensationLaw (README, 'Extending vfdrake')",
                          DeprecationWarning, stacklevel=2)
        self._law = AdmittanceLaw(checked_params(type(self).__name__, params))
        self._needs_rotation = self._law.needs_tcp_rotation
        self._wrench = self.DeclareVectorInputPort("wrench", 6)
        self._P_U = self.DeclareVectorInputPort("P_U", 36)
        self._P_V = self.DeclareVectorInputPort("P_V", 36)
        self._e_V = self.DeclareVectorInputPort("e_V", 6)
        self._X_WC = self.DeclareAbstractInputPort("X_WC", AbstractValue.Make(RigidTransform()))
        if self.ZERO_CORRECTION if zero_correction is None else zero_correction:
            self.DeclareVectorOutputPort("V_WC_command", 6, self._calc_command)
            self.DeclareVectorOutputPort(
                "V_WC_correction", 6, lambda context, output: output.SetFromVector(NO_CORRECTION),
                {self.nothing_ticket()})
            return
        self._results = self.DeclareCacheEntry(
            "V_WC_command, V_WC_correction",
            ValueProducer(allocate=AbstractValue.Make(np.zeros(12)).Clone,
                          calc=self._calc_twists))
        for name, part in (("V_WC_command", slice(0, 6)), ("V_WC_correction", slice(6, 12))):
            self.DeclareVectorOutputPort(name, 6, self._output(part), {self._results.ticket()})

    def _rotation_if_needed(self, context):
        if not self._needs_rotation:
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

    def _calc_command(self, context, output):
        output.SetFromVector(self._twists(context, *self._inputs(context))[0])

    def _calc_twists(self, context, abstract_value):
        results = abstract_value.get_mutable_value()
        results[:6], results[6:] = self._twists(context, *self._inputs(context))

    def _output(self, part):
        def calc(context, output):
            output.SetFromVector(self._results.Eval(context)[part])
        return calc

    def _twists(self, context, gamma, P_U, P_V, e_V, R_WC):
        raise NotImplementedError
