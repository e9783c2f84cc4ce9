"""LiveCompensator: the compensation and its gains k_d, k_V, c_V switched while a simulation
runs (an interactive session), as one compensator system."""

import dataclasses

import numpy as np
from pydrake.common.value import AbstractValue

from vfdrake.config import CONTROLLER_PERIOD, AdmittanceParams, validated
from vfdrake.core.admittance import MANUAL, AdmittanceLaw
from vfdrake.core.checks import require_choice, require_period
from vfdrake.systems.controller.compensations import make_law
from vfdrake.systems.controller.compensator_base import CompensatorBase

LIVE_COMPENSATIONS = ("none", "manual", "autonomous", "hybrid")
"""The compensations a LiveCompensator switches between."""
LIVE_GAINS = ("k_d", "k_V", "c_V")
"""The AdmittanceParams gains a LiveCompensator changes while it runs."""
_MAX_BUILT = 64  # settings whose laws are kept built (a slider visits a few dozen values)


@dataclasses.dataclass(frozen=True)
class LiveSettings:
    """What a LiveCompensator applies.

    Args:
        compensation: one of LIVE_COMPENSATIONS.
        k_d, k_V, c_V: as in AdmittanceParams (a number, or 6 per-component values as a
            tuple).
    """

    compensation: str
    k_d: float
    k_V: float | tuple
    c_V: float | tuple


class LiveCompensator(CompensatorBase):
    """Any of the four built-in compensations, chosen, with its gains k_d, k_V and c_V,
    while the simulation runs.

    The settings (a LiveSettings) are an abstract parameter of the context, changed between
    two ``AdvanceTo`` calls with ``set_settings``; a batch run builds its named compensator
    instead and is untouched. At each evaluation it applies the registered law of that name
    ("none", "manual", "autonomous": the CompensationLaws ``AddCooperativeController`` wraps
    for those names, built with the settings' gains and kept for reuse); "hybrid" switches
    between the manual and the autonomous law on the weighted error norm with
    HybridCompensator's hysteresis (``AdmittanceLaw.next_mode``), its mode being discrete
    state stored at each controller tick, restarting in manual whenever hybrid is selected
    anew (as a new HybridCompensator starts).

    .. pydrake_system::

        name: LiveCompensator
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
    row-major), ``e_V`` (6, rad; m, in W), ``X_WC`` (abstract, read for per-component
    gains), ``V_WC_command`` (6, rad/s; m/s, at C in W), ``V_WC_correction`` (6, its part
    the robot makes on its own); plus ``mode`` (1, the stored hybrid CompensationMode:
    0 autonomous, 1 manual; 1 while another compensation is selected).

    Args:
        params: AdmittanceParams (None: the defaults): every gain but the live ones, and
            the live ones' start values.
        period: s, the controller tick (0.005: 200 Hz), at which the hybrid mode is stored.
        compensation: the start compensation, one of LIVE_COMPENSATIONS.
    """

    def __init__(self, params: AdmittanceParams | None = None,
                 period: float = CONTROLLER_PERIOD, compensation: str = "none"):
        super().__init__(params)
        require_period("LiveCompensator.period", period)
        require_choice("LiveCompensator.compensation", compensation, LIVE_COMPENSATIONS)
        self._params = self._law.params
        self._period = period
        self._built = {}
        start = LiveSettings(compensation,
                             *(_settings_form(getattr(self._params, gain)) for gain in LIVE_GAINS))
        self._settings = self.DeclareAbstractParameter(AbstractValue.Make(start))
        self._mode = self.DeclareDiscreteState(np.array([float(MANUAL)]))
        self.DeclareStateOutputPort("mode", self._mode)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._store_mode)

    def settings(self, root_context) -> LiveSettings:
        """The settings in ``root_context`` (a root context holding this system, or its own
        context when it stands alone)."""
        return self._settings_in(self.GetMyContextFromRoot(root_context))

    def _settings_in(self, context):
        return context.get_abstract_parameter(self._settings).get_value()

    def set_settings(self, root_context, compensation: str | None = None, k_d=None, k_V=None,
                     c_V=None) -> LiveSettings:
        """Changes the settings in ``root_context`` (as ``settings``); an argument left None
        keeps its value. Returns the new settings.

        Raises:
            ValueError: a compensation not in LIVE_COMPENSATIONS, or a gain out of
                AdmittanceParams' form (``AdmittanceParams.k_d: expected ...``).
        """
        changes = {name: _settings_form(value) for name, value in (
            ("compensation", compensation), ("k_d", k_d), ("k_V", k_V), ("c_V", c_V))
            if value is not None}
        settings = dataclasses.replace(self.settings(root_context), **changes)
        require_choice("LiveCompensator.compensation", settings.compensation,
                       LIVE_COMPENSATIONS)
        self._laws(settings)  # checks the gains
        self.GetMyMutableContextFromRoot(root_context).get_mutable_abstract_parameter(
            self._settings).set_value(settings)
        return settings

    def _laws(self, settings):
        """(AdmittanceLaw, {name: CompensationLaw}) for ``settings``: the registered laws it
        applies ("manual" and "autonomous" for hybrid), built with its gains."""
        built = self._built.get(settings)
        if built is None:
            params = validated(dataclasses.replace(self._params, **{
                gain: _params_form(getattr(settings, gain)) for gain in LIVE_GAINS}),
                AdmittanceParams, "LiveCompensator.params")
            names = (("manual", "autonomous") if settings.compensation == "hybrid"
                     else (settings.compensation,))
            built = (AdmittanceLaw(params),
                     {name: make_law(name, params, self._period) for name in names})
            if len(self._built) >= _MAX_BUILT:
                self._built.clear()
            self._built[settings] = built
        return built

    def _hybrid_mode(self, context, law, e_V):
        stored = context.get_discrete_state(self._mode).GetAtIndex(0)
        return law.next_mode(int(stored), e_V)

    def _store_mode(self, context, discrete_state):
        settings = self._settings_in(context)
        mode = (self._hybrid_mode(context, self._laws(settings)[0], self._e_V.Eval(context))
                if settings.compensation == "hybrid" else MANUAL)
        discrete_state.get_mutable_vector(self._mode).SetAtIndex(0, float(mode))

    def _twists(self, context, gamma, P_U, P_V, e_V, R_WC):
        settings = self._settings_in(context)
        law, laws = self._laws(settings)
        name = settings.compensation
        if name == "hybrid":
            name = "manual" if self._hybrid_mode(context, law, e_V) == MANUAL else "autonomous"
        if R_WC is None and law.needs_tcp_rotation:  # per-component live gains
            R_WC = self._X_WC.Eval(context).rotation().matrix()
        return laws[name].twists(gamma, P_U, P_V, e_V, R_WC)


def _settings_form(value):
    """A setting as LiveSettings holds it: a list of gains as a tuple (hashable)."""
    return tuple(value) if isinstance(value, (list, tuple, np.ndarray)) else value


def _params_form(value):
    """A gain as AdmittanceParams holds it: a tuple as a list."""
    return list(value) if isinstance(value, tuple) else value
