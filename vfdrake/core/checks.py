"""Checks of config fields and arguments: a ValueError ``'<field>: expected <form>, got <value>'``
that names the field and the expected form, never a failure deep inside numpy or Drake.

Numbers are finite ints or floats (numpy's included), never bools or strings; a range check
states its bounds (and unit) in the message: ``hand.mass: expected a number in [0.05, 20] kg,
got nan``. The value quoted is shortened (``quote``), so a huge one never floods a message.
"""

import math
import reprlib

import numpy as np

MAX_QUOTED = 80
"""Characters of a value quoted in a message (``quote``); longer ones end in "..."."""

_REPR = reprlib.Repr()
_REPR.maxlevel, _REPR.maxlist, _REPR.maxtuple, _REPR.maxdict = 3, 8, 8, 6
_REPR.maxstring, _REPR.maxother, _REPR.maxlong = MAX_QUOTED, MAX_QUOTED, MAX_QUOTED


def quote(value, limit=MAX_QUOTED):
    """``repr(value)`` cut to ``limit`` characters (ending in "..."); a long list, string or
    deep nesting is abbreviated without being formatted whole."""
    text = _REPR.repr(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."


def require(condition, field, expected, value):
    """Raises ``ValueError("<field>: expected <expected>, got <value>")`` unless ``condition``;
    the value is quoted shortened (``quote``)."""
    if not condition:
        raise ValueError(f"{field}: expected {expected}, got {quote(value)}")


def require_loopback(field, host):
    """Raises ``'<field>: expected a loopback IPv4 address such as 127.0.0.1, got <host>'``
    unless ``host`` is one (127.0.0.0/8): what the project's own servers may bind."""
    import ipaddress

    try:
        loopback = ipaddress.IPv4Address(host).is_loopback
    except ValueError:
        loopback = False
    require(loopback, field, "a loopback IPv4 address such as 127.0.0.1", host)


def is_real(value):
    """An int or float (numpy's too), not a bool: finite or not."""
    return (isinstance(value, (int, float, np.integer, np.floating))
            and not isinstance(value, (bool, np.bool_)))


def _is_number(value):
    """A finite int or float (not a bool)."""
    return is_real(value) and math.isfinite(value)


def _bound(number):
    return str(number) if isinstance(number, int) else f"{number:g}"


def interval(low, high, unit="", open_low=False, open_high=False):
    """The range as written in messages: ``"[0, 1e+04] N/m"``, ``"(0, 1)"``."""
    text = (f"{'(' if open_low else '['}{_bound(low)}, {_bound(high)}"
            f"{')' if open_high else ']'}")
    return f"{text} {unit}" if unit else text


def in_range(value, low, high, open_low=False, open_high=False):
    """``value`` is a finite number within the range (bounds included unless open)."""
    return (_is_number(value) and (low < value if open_low else low <= value)
            and (value < high if open_high else value <= high))


def require_number(field, value, low, high, unit="", open_low=False, open_high=False):
    """Raises unless ``value`` is a finite number in the range, stated in the message with its
    unit: ``'<field>: expected a number in [low, high] unit, got <value>'``; returns it."""
    require(in_range(value, low, high, open_low, open_high), field,
            f"a number in {interval(low, high, unit, open_low, open_high)}", value)
    return value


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


def require_int(field, value, low=0, high=None):
    """Raises unless ``value`` is an integer >= ``low`` (and <= ``high`` if given; a bool is
    not an integer)."""
    ok = (isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))
          and value >= low and (high is None or value <= high))
    require(ok, field, f"an integer >= {low}" if high is None else
            f"an integer in [{low}, {high}]", value)


def require_choice(field, value, choices):
    """Raises unless ``value`` is one of ``choices`` (a bool is not the number 0 or 1, a
    float not an integer choice)."""
    ok = any(_kind(value) == _kind(choice) and value == choice for choice in choices)
    require(ok, field, f"one of {tuple(choices)}", value)


def _kind(value):
    integer = isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))
    return int if integer else type(value)


def real_array(value):
    """``value`` (a list, tuple or array of real numbers, nested or not) as a float array, or
    None if any item is not an int or float (a bool, a string, None, ...)."""
    if isinstance(value, np.ndarray):
        return value.astype(float) if value.dtype.kind in "iuf" else None
    if not isinstance(value, (list, tuple)):
        return None
    items = [real_array(item) if isinstance(item, (list, tuple, np.ndarray)) else item
             for item in value]
    if not all(isinstance(item, np.ndarray) or is_real(item) for item in items):
        return None
    try:
        return np.asarray(items, dtype=float)
    except ValueError:  # ragged
        return None


def require_vector(field, value, size, nonnegative=False, low=None, high=None, unit=""):
    """Returns ``value`` as a float array of ``size`` finite numbers (any length if ``size``
    is None), each >= 0 if ``nonnegative`` and in [low, high] if given, or raises naming
    ``field``."""
    array = real_array(value)
    ok = (array is not None and array.ndim == 1 and (size is None or array.shape == (size,))
          and bool(np.all(np.isfinite(array))))
    form = "a list of finite numbers" if size is None else f"a list of {size} finite numbers"
    if nonnegative:
        ok, form = ok and not np.any(array < 0), form + ", each >= 0"
    if low is not None:
        ok = ok and bool(np.all((array >= low) & (array <= high)))
        form += f", each in {interval(low, high, unit)}"
    require(ok, field, form, value)
    return array


def gain_vector(field, value, low=0.0, high=math.inf, unit=""):
    """A gain (scalar or 6 values) as a 6-vector, ValueError naming ``field`` if out of form."""
    array = np.asarray([value], dtype=float) if is_real(value) else real_array(value)
    array = np.full(1, np.nan) if array is None else array.reshape(-1)
    ok = array.size in (1, 6) and np.all(np.isfinite(array)) and np.all(
        (array >= low) & (array <= high))
    require(ok, field, f"a number or a list of 6 numbers, each in {interval(low, high, unit)}",
            value)
    return np.broadcast_to(array, (6,)).copy()
