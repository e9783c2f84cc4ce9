"""Checks of config fields and arguments: a ValueError ``'<field>: expected <form>, got <value>'``
that names the field and the expected form, never a failure deep inside numpy or Drake."""

import math

import numpy as np


def require(condition, field, expected, value):
    """Raises ``ValueError("<field>: expected <expected>, got <value>")`` unless ``condition``."""
    if not condition:
        raise ValueError(f"{field}: expected {expected}, got {value!r}")


def _is_number(value):
    """A finite int or float (not a bool)."""
    return (isinstance(value, (int, float)) and not isinstance(value, bool)
            and math.isfinite(value))


def require_positive(field, value, allow_zero=False):
    """Raises unless ``value`` is a finite number > 0 (>= 0 with ``allow_zero``)."""
    ok = _is_number(value) and (value >= 0 if allow_zero else value > 0)
    require(ok, field, "a finite number >= 0" if allow_zero else "a finite number > 0", value)


MIN_PERIOD = 1e-5
"""s: the shortest clock period accepted (100 kHz), well below the PA10 servo's 1/1538 s."""
MAX_PERIOD = 1.0
"""s: the longest clock period accepted."""


def require_period(field, value):
    """Raises unless ``value`` is a clock period in [MIN_PERIOD, MAX_PERIOD] s."""
    ok = _is_number(value) and MIN_PERIOD <= value <= MAX_PERIOD
    require(ok, field, f"a period in [{MIN_PERIOD:g}, {MAX_PERIOD:g}] s", value)


def require_int(field, value, low=0):
    """Raises unless ``value`` is an integer >= ``low`` (a bool is not an integer)."""
    ok = isinstance(value, int) and not isinstance(value, bool) and value >= low
    require(ok, field, f"an integer >= {low}", value)


def require_choice(field, value, choices):
    """Raises unless ``value`` is one of ``choices``."""
    require(value in choices, field, f"one of {tuple(choices)}", value)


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


def gain_vector(field, value, low=0.0, high=math.inf):
    """A gain (scalar or 6 values) as a 6-vector, ValueError naming ``field`` if out of form."""
    try:
        array = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        array = np.full(1, np.nan)
    ok = array.size in (1, 6) and np.all(np.isfinite(array)) and np.all(
        (array >= low) & (array <= high))
    require(ok, field, f"a number or a list of 6 numbers, each in [{low}, {high}]", value)
    return np.broadcast_to(array, (6,)).copy()
