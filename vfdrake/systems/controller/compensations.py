"""The compensation registry: the names ``AddCooperativeController``, scenarios, ``vfdrake
run`` and sweeps accept.

A name maps to a factory ``factory(params, period)`` that builds the law from the controller's
AdmittanceParams and its tick (s): a ``vfdrake.CompensationLaw`` (a pure function object,
which ``LawCompensator`` wraps) or, for a law with state of its own, a ``CompensatorBase``
system. Names come from three places, looked up in this order: the built-in laws, laws
registered in the running process (``register_compensation``, on the current registry), and
installed packages' entry points in the group ``vfdrake.compensations`` (``name = "module:
factory"`` in the package's ``pyproject.toml``; loaded when the name is first built). A
registry is an object: ``compensations().scoped()`` restores it on exit, so a test cannot
leak a name into the next. See the guide docs/guides/extending.md.
"""

import contextlib
import dataclasses
import sys
from collections.abc import Callable, Iterator
from importlib.metadata import entry_points

from vfdrake.config import AdmittanceParams
from vfdrake.core.compensation_law import AutonomousLaw, CompensationLaw, ManualLaw
from vfdrake.systems.controller.compensator_base import CompensatorBase
from vfdrake.systems.controller.hybrid_compensator import HybridCompensator
from vfdrake.systems.controller.law_compensator import LawCompensator

CompensatorFactory = Callable[[AdmittanceParams, float], CompensationLaw | CompensatorBase]

ENTRY_POINT_GROUP = "vfdrake.compensations"
"""The entry-point group an installed package registers its laws in."""

_BUILT_IN: dict[str, CompensatorFactory] = {
    "none": lambda params, period: AutonomousLaw(dataclasses.replace(params, k_V=0.0)),  # eq. 6
    "manual": lambda params, period: ManualLaw(params),  # eqs. 15-17
    "autonomous": lambda params, period: AutonomousLaw(params),  # eq. 18
    "hybrid": lambda params, period: HybridCompensator(params, period),  # sec. 6
}


class CompensationRegistry:
    """Names to factories: the built-in laws, those registered here, and the installed
    packages' entry points (group ``vfdrake.compensations``)."""

    def __init__(self):
        self._registered: dict[str, CompensatorFactory] = {}

    def register(self, name: str, factory: CompensatorFactory, replace: bool = False) -> None:
        """Makes ``name`` a compensation (see ``register_compensation``)."""
        if not (isinstance(name, str) and name):
            raise ValueError(
                f"register_compensation.name: expected a non-empty string, got {name!r}")
        if not callable(factory):
            raise TypeError(f"register_compensation.factory: expected a callable (params, "
                            f"period) -> CompensationLaw, got {type(factory).__name__}")
        if name in self.names() and not replace:
            raise ValueError(f"register_compensation.name: expected a new name (or "
                             f"replace=True), got {name!r}, already registered")
        self._registered[name] = factory

    def names(self) -> tuple[str, ...]:
        """Every name: built-in, registered (in registration order), then installed."""
        names = list(_BUILT_IN) + [name for name in self._registered if name not in _BUILT_IN]
        return tuple(names + sorted(set(_installed()) - set(names)))

    def factory(self, name: str) -> CompensatorFactory | None:
        """The factory of ``name`` (an installed one is imported here); None if unknown."""
        if name in self._registered:
            return self._registered[name]
        if name in _BUILT_IN:
            return _BUILT_IN[name]
        entry = _installed().get(name)
        if entry is None:
            return None
        try:
            factory = entry.load()
        except Exception as error:  # an installed package's import error, in one line
            raise ValueError(f"compensation {name!r}: the entry point {entry.value!r} of "
                             f"group {ENTRY_POINT_GROUP!r} failed to load: {error}") from None
        if not callable(factory):
            raise TypeError(f"compensation {name!r}: the entry point {entry.value!r} is not "
                            "a callable (params, period) -> CompensationLaw")
        return factory

    @contextlib.contextmanager
    def scoped(self) -> Iterator["CompensationRegistry"]:
        """Within it, registrations are undone on exit (a test's fixture)."""
        saved = dict(self._registered)
        try:
            yield self
        finally:
            self._registered = saved


_REGISTRY = CompensationRegistry()


def compensations() -> CompensationRegistry:
    """The process's registry (``compensations().scoped()`` for a temporary one)."""
    return _REGISTRY


def _installed() -> dict:
    """The entry points of group ``vfdrake.compensations`` by name (not loaded), read again
    only when ``sys.path`` changed (a scan costs tens of ms; a scenario's check asks)."""
    path = tuple(sys.path)
    if _INSTALLED.get("path") != path:
        _INSTALLED["path"] = path
        _INSTALLED["entries"] = {
            entry.name: entry for entry in entry_points(group=ENTRY_POINT_GROUP)}
    return _INSTALLED["entries"]


_INSTALLED: dict = {}  # the last scan: {"path": sys.path as a tuple, "entries": {...}}


def register_compensation(name: str, factory: CompensatorFactory,
                          replace: bool = False) -> None:
    """Makes ``name`` a compensation that ``AddCooperativeController``, scenario files,
    ``vfdrake run`` and sweeps accept, in this process (a package's entry point makes it one
    wherever the package is installed).

    Args:
        name: the law's name (as written in a scenario's ``compensation:``).
        factory: ``factory(params, period)`` returning a new ``vfdrake.CompensationLaw``
            (or a CompensatorBase system, for a law with its own state), where params is
            the controller's AdmittanceParams and period its tick in s.
        replace: allow replacing a law of the same name.

    Raises:
        ValueError: ``name`` is empty or already a compensation (and not ``replace``).
        TypeError: ``factory`` is not callable.
    """
    _REGISTRY.register(name, factory, replace)


def compensation_names() -> tuple[str, ...]:
    """The compensation names: built-in, registered in registration order, installed."""
    return _REGISTRY.names()


def _built(compensation, params, period):
    factory = _REGISTRY.factory(compensation) if isinstance(compensation, str) else None
    if factory is None:
        raise ValueError(f"compensation: expected one of {compensation_names()}, a "
                         f"CompensationLaw or a CompensatorBase instance, got {compensation!r}")
    built = factory(params, period)
    if not isinstance(built, (CompensationLaw, CompensatorBase)):
        raise TypeError(f"compensation {compensation!r}: its factory returned "
                        f"{type(built).__name__}, expected a CompensationLaw (or a "
                        "CompensatorBase)")
    return built


def make_law(compensation: str, params: AdmittanceParams, period: float) -> CompensationLaw:
    """The pure law of the compensation named ``compensation``.

    Raises:
        TypeError: its factory builds a system (a law with state, such as "hybrid").
    """
    law = _built(compensation, params, period)
    if not isinstance(law, CompensationLaw):
        raise TypeError(f"compensation {compensation!r}: expected a CompensationLaw, its "
                        f"factory builds a system ({type(law).__name__})")
    return law


def make_compensator(compensation, params: AdmittanceParams, period: float) -> CompensatorBase:
    """The compensator system for ``compensation``: a name, a CompensationLaw (wrapped in a
    LawCompensator) or a CompensatorBase instance used as it is (it keeps its own
    parameters)."""
    if isinstance(compensation, CompensatorBase):
        return compensation
    built = compensation if isinstance(compensation, CompensationLaw) else _built(
        compensation, params, period)
    return built if isinstance(built, CompensatorBase) else LawCompensator(built, params)
