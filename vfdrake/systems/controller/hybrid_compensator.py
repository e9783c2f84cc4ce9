"""HybridCompensator: manual far from the fixture, autonomous near it (paper sec. 6)."""

import numpy as np

from vfdrake.config import CONTROLLER_PERIOD, AdmittanceParams
from vfdrake.core.admittance import MANUAL
from vfdrake.core.checks import require_period
from vfdrake.core.compensation_law import AutonomousLaw, ManualLaw
from vfdrake.systems.controller.compensator_base import CompensatorBase


class HybridCompensator(CompensatorBase):
    """Manual compensation (eqs. 15-17) while the error is large, autonomous (eq. 18) once
    the TCP is near the fixture, with hysteresis so it does not chatter.

    The paper's safety argument (sec. 6): a fixture defined far from the TCP must not make
    the robot move on its own; autonomous correction only *keeps* the TCP on the fixture.
    The switch uses the weighted error norm |W e_V| (AdmittanceParams): to manual above
    ``hybrid_manual_above``, to autonomous below ``hybrid_autonomous_below``. It starts in
    manual. The mode is discrete state, stored at each controller tick; between ticks the
    output already applies the switch to the current error, so output and stored mode agree.

    .. pydrake_system::

        name: HybridCompensator
        input_ports:
        - wrench
        - P_U
        - P_V
        - e_V
        - X_WC (optional)
        output_ports:
        - V_WC_command
        - V_WC_correction
        - mode

    Ports as CompensatorBase: ``wrench`` (6, N*m; N, at C in W), ``P_U``/``P_V`` (36,
    row-major), ``e_V`` (6, rad; m, in W), ``X_WC`` (abstract, only for per-component
    gains), ``V_WC_command`` (6, rad/s; m/s, at C in W), ``V_WC_correction`` (6, its
    k_V e_V part, zero in manual mode); plus ``mode`` (1, the stored
    CompensationMode: 0 autonomous, 1 manual).

    Args:
        params: AdmittanceParams (None: the defaults).
        period: s, the controller tick at which the mode is stored (0.005: 200 Hz).
    """

    def __init__(self, params: AdmittanceParams | None = None,
                 period: float = CONTROLLER_PERIOD):
        super().__init__(params)
        require_period("HybridCompensator.period", period)
        self._manual = ManualLaw(self._law.params)
        self._autonomous = AutonomousLaw(self._law.params)
        self._mode = self.DeclareDiscreteState(np.array([float(MANUAL)]))
        self.DeclareStateOutputPort("mode", self._mode)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._store_mode)

    def _current_mode(self, context):
        stored = context.get_discrete_state(self._mode).GetAtIndex(0)
        return self._law.next_mode(int(stored), self._e_V.Eval(context))

    def _store_mode(self, context, discrete_state):
        discrete_state.get_mutable_vector(self._mode).SetAtIndex(
            0, float(self._current_mode(context)))

    def _twists(self, context, gamma, P_U, P_V, e_V, R_WC):
        law = self._manual if self._current_mode(context) == MANUAL else self._autonomous
        return law.twists(gamma, P_U, P_V, e_V, R_WC)
