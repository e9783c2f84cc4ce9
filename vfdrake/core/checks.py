"""Checks of config fields and arguments: a ValueError that names the field and the expected
form, never a failure deep inside numpy or Drake."""

import math

import numpy as np


def require(condition, field, expected, value):
    """Raises ``ValueError("<field>: expected <expected>, got <value>")`` unless ``condition``."""
    if not condition:
        raise ValueError(f"{field}: expected {expected}, got {value!r}")


def require_positive(field, value, allow_zero=False):
    """Raises unless ``value`` is a finite number > 0 (>= 0 with ``allow_zero``)."""
    ok = isinstance(value, (int, float)) and math.isfinite(value) and (
        value >= 0 if allow_zero else value > 0)
    require(ok, field, "a finite number >= 0" if allow_zero else "a finite number > 0", value)


def require_vector(field, value, size, nonnegative=False):
    """Returns ``value`` as a float array of ``size`` finite numbers (each >= 0 if
    ``nonnegative``), or raises naming ``field``."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        array = None
    ok = array is not None and array.shape == (size,) and bool(np.all(np.isfinite(array)))
    require(ok and not (nonnegative and np.any(array < 0)), field,
            f"a list of {size} finite numbers" + (", each >= 0" if nonnegative else ""), value)
    return array
