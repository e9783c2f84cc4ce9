"""ManualCompensator: the push redirected toward the fixture (eqs. 15-17, after Bettini)."""

from vfdrake.core.compensation_law import ManualLaw
from vfdrake.systems.controller.compensator_base import checked_params
from vfdrake.systems.controller.law_compensator import LawCompensator


class ManualCompensator(LawCompensator):
    """``V_WC = A C_U (P_Ue + C_V P_Ve) gamma_e`` (eqs. 15-17): moves only while pushed.

    The preferred direction is redefined as ``D_e = (1 - k_d) P_U gamma + k_d |gamma| e_V``
    and pushes that increase the error are cut to their U part (eq. 17). Both are computed in
    the weighted metric of AdmittanceParams (manual_error_length, manual_error_angle), which
    the AdmittanceParams docstring explains. ``params.manual_coupling`` chooses eq. 15 on
    the whole 6-vector ("joint": any push corrects both kinds of deviation) or on each 3-D
    block ("per_type": forces correct position, moments orientation, as the paper's text
    describes). With k_d = 0 and c_V = 0 either equals eq. 6.

    .. pydrake_system::

        name: ManualCompensator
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
    gains), ``V_WC_command`` (6, rad/s; m/s, at C in W), ``V_WC_correction`` (6, always
    zero: nothing moves unless pushed). Direct feedthrough, stateless.

    The law is ``vfdrake.core.compensation_law.ManualLaw``.

    Args:
        params: AdmittanceParams (None: the defaults).
    """

    def __init__(self, params=None):
        params = checked_params("ManualCompensator", params)
        super().__init__(ManualLaw(params), params)
