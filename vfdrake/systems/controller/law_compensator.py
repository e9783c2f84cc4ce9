"""LawCompensator: the compensator system that wraps a CompensationLaw (a pure function)."""

from vfdrake.core.compensation_law import CompensationLaw
from vfdrake.systems.controller.compensator_base import CompensatorBase


class LawCompensator(CompensatorBase):
    """A ``vfdrake.CompensationLaw`` as the controller's compensator stage: at each
    evaluation the law's ``twists`` of this context's inputs.

    .. pydrake_system::

        name: LawCompensator
        input_ports:
        - wrench
        - P_U
        - P_V
        - e_V
        - X_WC (optional)
        output_ports:
        - V_WC_command
        - V_WC_correction

    Ports as CompensatorBase: ``wrench`` (6, N*m; N, at C in W), ``P_U``/``P_V`` (36,
    row-major), ``e_V`` (6, rad; m, in W), ``X_WC`` (abstract, read only when the law's
    ``needs_tcp_rotation``), ``V_WC_command`` (6, rad/s; m/s, at C in W),
    ``V_WC_correction`` (6, its part the robot makes on its own). Direct feedthrough,
    stateless (the law keeps no state).

    Args:
        law: the CompensationLaw.
        params: AdmittanceParams of the controller (None: the defaults); the law keeps its
            own parameters, these are only checked.
    """

    def __init__(self, law: CompensationLaw, params=None):
        if not isinstance(law, CompensationLaw):
            raise TypeError(f"LawCompensator.law: expected a vfdrake.CompensationLaw, got "
                            f"{type(law).__name__}")
        super().__init__(params, zero_correction=bool(law.zero_correction))
        self.law = law
        self._needs_rotation = bool(law.needs_tcp_rotation)
        self._law_twists = law.twists

    def _twists(self, context, gamma, P_U, P_V, e_V, R_WC):
        return self._law_twists(gamma, P_U, P_V, e_V, R_WC)
