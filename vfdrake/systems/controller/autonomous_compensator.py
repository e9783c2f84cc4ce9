"""AutonomousCompensator: guidance plus the robot's own correction along V (eq. 18)."""

from vfdrake.core.compensation_law import AutonomousLaw
from vfdrake.systems.controller.compensator_base import checked_params
from vfdrake.systems.controller.law_compensator import LawCompensator


class AutonomousCompensator(LawCompensator):
    """``V_WC = A C_U (P_U + C_V P_V) gamma + k_V e_V`` (eq. 18); k_V = 0 is eq. 6 ("none").

    .. pydrake_system::

        name: AutonomousCompensator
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
    row-major), ``e_V`` (6, rad; m, in W), ``X_WC`` (abstract, only for per-component
    gains), ``V_WC_command`` (6, rad/s; m/s, at C in W), ``V_WC_correction`` (6, its
    k_V e_V part). Direct feedthrough, stateless.

    The law is ``vfdrake.core.compensation_law.AutonomousLaw``.

    Args:
        params: AdmittanceParams (None: the defaults). For "none" pass k_V = 0.
    """

    def __init__(self, params=None):
        params = checked_params("AutonomousCompensator", params)
        super().__init__(AutonomousLaw(params), params)
