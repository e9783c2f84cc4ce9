"""The one way configs are checked: ``validate(obj, path)``, a walk over a config dataclass.

Every config class derives from :class:`Checked` and states its own rules in ``check(self,
path)``; ``validate`` walks nested configs (and lists of them) first, then calls ``check`` on
the outer one, so each rule is written once and every message names its dotted path in the
form ``'<path>.<field>: expected <form>, got <value>'``.

``validate`` runs at construction (``Checked.__post_init__``), at every assignment of a field
afterwards (``Checked.__setattr__``: so Drake's ``yaml_load_typed``, which builds the default
and then assigns the file's fields one by one in field order, validates too), in the project's
YAML loader and in every consumer that accepts a config.

An assignment raises as soon as its error cannot depend on the fields declared after the
assigned one (those ``yaml_load_typed`` may still write; tried by scaling each). An error a
later field may change (``bandwidth_hz`` above the Nyquist limit of ``period``, declared
after it) waits for the next assignment, so a file may set both in any order; a config left
invalid that way is still refused by ``validate`` in the loader and by every consumer. So is
an empty list or None, which ``yaml_load_typed`` writes as a placeholder before the value.
"""

import contextlib
import contextvars
import dataclasses

from vfdrake.core.checks import require_number


def field_path(path: str, name: str) -> str:
    """``path.name``, or ``name`` alone at the root (``path`` empty)."""
    return f"{path}.{name}" if path else name


class Checked:
    """Base of vfdrake's config dataclasses: construction validates the whole config.

    Subclasses override ``check(path)`` with their own fields' rules (nested configs are
    checked by the walk, not by their owner).
    """

    def __post_init__(self):
        validate(self)
        object.__setattr__(self, "_constructed", True)

    def __setattr__(self, name: str, value) -> None:
        """Assigns, then validates as the module docstring says (the old value is restored
        when it raises)."""
        old = self.__dict__.get(name, _MISSING)
        object.__setattr__(self, name, value)
        if not self.__dict__.get("_constructed") or _DEFERRED.get() or value is None or (
                isinstance(value, list) and not value):
            return  # dataclass __init__ (__post_init__ validates), or a loader's placeholder
        try:
            validate(self)
        except ValueError:
            if _rule_is_settled(self, name):
                _restore(self, name, old)
                raise

    def check(self, path: str) -> None:
        """Raises ValueError naming ``path.<field>`` for the first bad field of this class."""


def validate(obj: Checked, path: str | None = None) -> Checked:
    """Checks ``obj`` and every config nested in it (inner first); returns ``obj``.

    Args:
        obj: a config dataclass (a ``Checked``).
        path: the dotted path that names ``obj`` in messages; None: its class name (so a
            standalone config reports ``SafetyParams.max_force: ...``), "" for the root of a
            file (a scenario reports ``controller.safety.max_force: ...``).

    Raises:
        ValueError: ``'<path>.<field>: expected <form>, got <value>'``.
        TypeError: ``obj`` is not a config dataclass.
    """
    if not (dataclasses.is_dataclass(obj) and isinstance(obj, Checked)):
        raise TypeError(f"{path or 'config'}: expected a vfdrake config dataclass, "
                        f"got {type(obj).__name__}")
    path = type(obj).__name__ if path is None else path
    for field in dataclasses.fields(obj):
        value = getattr(obj, field.name)
        inner = field_path(path, field.name)
        if isinstance(value, Checked):
            validate(value, inner)
        elif isinstance(value, list):
            for i, item in enumerate(value):
                if isinstance(item, Checked):
                    validate(item, f"{inner}[{i}]")
    obj.check(path)
    return obj


_MISSING = object()
_DEFERRED = contextvars.ContextVar("vfdrake_deferred_validation", default=False)


@contextlib.contextmanager
def deferred_validation():
    """Within it, assignments do not validate: for a loader that validates the whole file
    afterwards, naming each field by its dotted path from the file's root."""
    token = _DEFERRED.set(True)
    try:
        yield
    finally:
        _DEFERRED.reset(token)



def _restore(obj, name, old):
    if old is _MISSING:
        object.__delattr__(obj, name)
    else:
        object.__setattr__(obj, name, old)


_TRIAL_SCALES = (0.0, -1.0, 1e-6, 1e-3, 1e3, 1e6)


def _first_error(obj) -> str | None:
    try:
        validate(obj, "")
    except (ValueError, TypeError, ArithmeticError) as error:
        return f"{type(error).__name__}: {error}"
    return None


def _trials(value) -> list:
    """Other values of a later field that may change a rule's outcome: a number or list of
    numbers scaled, a string emptied, a nested config at its defaults."""
    if isinstance(value, str):
        return ["", value + "_"]
    if isinstance(value, Checked):
        return [type(value)()]
    numbers = value if isinstance(value, list) else [value]
    if not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in numbers):
        return []
    scaled = [[type(x)(x * scale) for x in numbers] for scale in _TRIAL_SCALES]
    return scaled if isinstance(value, list) else [trial[0] for trial in scaled]


def _rule_is_settled(obj: Checked, assigned: str) -> bool:
    """Whether the error ``obj`` now has stays whatever values the fields declared after
    ``assigned`` take (tried: each such field scaled, one at a time; a trial that makes
    another field fail first says nothing)."""
    names = [field.name for field in dataclasses.fields(obj)]
    if assigned not in names:
        return True
    error = _first_error(obj)
    where = error.split(":")[1]  # "ValueError: <path>.<field>: expected ..."
    for name in names[names.index(assigned) + 1:]:
        value = getattr(obj, name)
        try:
            for trial in _trials(value):
                object.__setattr__(obj, name, trial)
                outcome = _first_error(obj)
                if outcome is None or (outcome != error and outcome.split(":")[1] == where):
                    return False
        finally:
            object.__setattr__(obj, name, value)
    return True


def check_ranges(obj: Checked, path: str, ranges: dict) -> None:
    """Checks each field named in ``ranges`` (name -> (low, high, unit)) is a finite number
    in [low, high] (vfdrake.core.checks.require_number), naming ``path.<field>``."""
    for name, (low, high, unit) in ranges.items():
        require_number(field_path(path, name), getattr(obj, name), low, high, unit)


def validated(obj, kind: type, path: str):
    """``obj`` checked as a config of class ``kind`` (what a consumer calls on a config it
    was given); TypeError naming ``path`` if it is another type, ValueError as ``validate``."""
    if not isinstance(obj, kind):
        name = kind.__name__
        raise TypeError(f"{path}: expected {_article(name)} {name}, got {type(obj).__name__}")
    return validate(obj, path)


def _article(word: str) -> str:
    return "an" if word[:1].upper() in "AEIOU" else "a"
