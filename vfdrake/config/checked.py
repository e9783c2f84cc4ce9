"""The one way configs are checked: ``validate(obj, path)``, a walk over a config dataclass.

Every config class derives from :class:`Checked` and states its own rules in ``check(self,
path)``; ``validate`` walks nested configs (and lists of them) first, then calls ``check`` on
the outer one, so each rule is written once and every message names its dotted path in the
form ``'<path>.<field>: expected <form>, got <value>'``.

``validate`` runs at construction (``Checked.__post_init__``), in the YAML loader (Drake's
``yaml_load_typed`` assigns fields after construction, so it cannot run there) and in every
consumer that accepts a config (a block given a config someone built and then changed).
"""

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
