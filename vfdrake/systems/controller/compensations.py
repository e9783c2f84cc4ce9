"""The compensation registry: the names ``AddCooperativeController`` and scenarios accept.

A compensation law is a ``CompensatorBase`` subclass (its ports fixed by the base: ``wrench``,
``P_U``, ``P_V``, ``e_V``, ``X_WC`` in; ``V_WC_command``, ``V_WC_correction`` out). A name maps
to a factory ``factory(params, period) -> CompensatorBase`` that builds the law from the
controller's AdmittanceParams and its tick (s). The built-in laws are registered here; a
user's law is registered from the user's own code (``register_compensation``) or passed to
``AddCooperativeController`` as an instance. See the guide docs/guides/extending.md.
"""

import dataclasses
from collections.abc import Callable

from vfdrake.config import AdmittanceParams
from vfdrake.systems.controller.autonomous_compensator import AutonomousCompensator
from vfdrake.systems.controller.compensator_base import CompensatorBase
from vfdrake.systems.controller.hybrid_compensator import HybridCompensator
from vfdrake.systems.controller.manual_compensator import ManualCompensator

CompensatorFactory = Callable[[AdmittanceParams, float], CompensatorBase]

_REGISTRY: dict[str, CompensatorFactory] = {}


def register_compensation(name: str, factory: CompensatorFactory,
                          replace: bool = False) -> None:
    """Makes ``name`` a compensation that ``AddCooperativeController`` and scenario files
    accept.

    Args:
        name: the law's name (as written in a scenario's ``compensation:``).
        factory: ``factory(params, period)`` returning a new CompensatorBase, where params is
            the controller's AdmittanceParams and period its tick in s.
        replace: allow replacing a registered law of the same name.

    Raises:
        ValueError: ``name`` is empty or already registered (and not ``replace``).
        TypeError: ``factory`` is not callable.
    """
    if not (isinstance(name, str) and name):
        raise ValueError(f"register_compensation.name: expected a non-empty string, got {name!r}")
    if not callable(factory):
        raise TypeError(f"register_compensation.factory: expected a callable (params, period) "
                        f"-> CompensatorBase, got {type(factory).__name__}")
    if name in _REGISTRY and not replace:
        raise ValueError(f"register_compensation.name: expected a new name (or replace=True), "
                         f"got {name!r}, already registered")
    _REGISTRY[name] = factory


def compensation_names() -> tuple[str, ...]:
    """The registered compensation names, in registration order."""
    return tuple(_REGISTRY)


def make_compensator(compensation, params: AdmittanceParams, period: float) -> CompensatorBase:
    """The compensator system for ``compensation``: a registered name, or a CompensatorBase
    instance used as it is (it keeps its own parameters)."""
    if isinstance(compensation, CompensatorBase):
        return compensation
    factory = _REGISTRY.get(compensation) if isinstance(compensation, str) else None
    if factory is None:
        raise ValueError(f"compensation: expected one of {compensation_names()} or a "
                         f"CompensatorBase instance, got {compensation!r}")
    compensator = factory(params, period)
    if not isinstance(compensator, CompensatorBase):
        raise TypeError(f"compensation {compensation!r}: its factory returned "
                        f"{type(compensator).__name__}, expected a CompensatorBase")
    return compensator


register_compensation(  # eq. 6: guidance only (autonomous with k_V = 0)
    "none", lambda params, period: AutonomousCompensator(dataclasses.replace(params, k_V=0.0)))
register_compensation("manual", lambda params, period: ManualCompensator(params))  # eqs. 15-17
register_compensation("autonomous", lambda params, period: AutonomousCompensator(params))
register_compensation("hybrid", lambda params, period: HybridCompensator(params, period))
