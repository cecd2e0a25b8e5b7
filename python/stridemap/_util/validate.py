"""Argument checks of the public API, shared by every module.

Each public function checks its arguments once, on entry, with these helpers, and
passes the converted values on. A failed check raises

- ``TypeError`` when the value is not of the kind asked for: a string or None for a
  number, a bool for a number or a count (``True`` is not 1 m or one stride), a complex
  value for a real one (its imaginary part would be dropped silently), a float for a
  count;
- ``ValueError`` when it is of the right kind but out of range: non-finite, negative,
  zero where a size or a tolerance must be positive, a wrong shape, a name that no
  option knows.

Every message starts with the argument's name and shows the value.
"""
import math
import numbers

import numpy as np

__all__ = ["show", "number", "positive", "nonnegative", "finite", "leg_angle", "count", "flag", "choice", "vector",
           "array", "optional", "INT_MAX", "LONG_MAX"]

#: Largest count the C++ core takes as an ``int`` / a ``long``.
INT_MAX = 2 ** 31 - 1
LONG_MAX = 2 ** 63 - 1


def show(value, limit=80):
    """repr(value), cut to ``limit`` characters (for messages)."""
    try:
        text = repr(value)
    except ValueError:  # an int with more digits than sys.get_int_max_str_digits() allows
        text = f"<an int of {value.bit_length()} bits>"
    return text if len(text) <= limit else text[:limit - 3] + "..."


def _scalar(value):
    """A 0-d numpy array as its element (numpy reductions and indexing give these)."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        return value[()]
    return value


def number(name, value, *, minimum=None, maximum=None, exclusive=False, finite=True):
    """``value`` as a float: a real number (int, float or a numpy real scalar), finite
    unless ``finite=False``, and within [minimum, maximum] (open at both ends with
    ``exclusive=True``)."""
    value = _scalar(value)
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        kind = "complex" if isinstance(value, (complex, np.complexfloating)) else type(value).__name__
        raise TypeError(f"{name}: expected a real number, got {show(value)} ({kind})")
    try:
        v = float(value)
    except OverflowError:
        # an int (or Fraction) beyond the float range, e.g. 10**400
        raise ValueError(f"{name}: must be finite, got {show(value, 40)} (beyond the float range)") from None
    if finite and not math.isfinite(v):
        raise ValueError(f"{name}: must be finite, got {v}")
    if math.isnan(v):
        raise ValueError(f"{name}: must be a number, got nan")
    if minimum is not None and (v <= minimum if exclusive else v < minimum):
        raise ValueError(f"{name}: must be {'>' if exclusive else '>='} {minimum:g}, got {v:g}")
    if maximum is not None and (v >= maximum if exclusive else v > maximum):
        raise ValueError(f"{name}: must be {'<' if exclusive else '<='} {maximum:g}, got {v:g}")
    return v


def finite(name, value):
    """A finite real number as float."""
    return number(name, value)


def positive(name, value):
    """A finite real number > 0 as float (sizes, tolerances, time steps, masses)."""
    return number(name, value, minimum=0.0, exclusive=True)


def nonnegative(name, value):
    """A finite real number >= 0 as float."""
    return number(name, value, minimum=0.0)


def leg_angle(name, value):
    """A leg angle from the vertical (rad) as float: finite and in (-pi/2, pi/2); at
    +-pi/2 and beyond the toe is level with or above the hip."""
    v = number(name, value)
    if not abs(v) < 0.5 * math.pi:
        raise ValueError(f"{name}: a leg angle from the vertical must lie in (-pi/2, pi/2) rad, got {v:g}")
    return v


def count(name, value, *, minimum=1, maximum=INT_MAX):
    """An integer (int or numpy integer, not bool, not float) in [minimum, maximum], as int."""
    value = _scalar(value)
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name}: expected an integer, got {show(value)} ({type(value).__name__})")
    v = int(value)
    if v < minimum:
        raise ValueError(f"{name}: must be >= {minimum}, got {v}")
    if maximum is not None and v > maximum:
        raise ValueError(f"{name}: must be <= {maximum}, got {v}")
    return v


def flag(name, value):
    """True or False (a bool or numpy bool; not a string, a number or None)."""
    value = _scalar(value)
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name}: expected True or False, got {show(value)} ({type(value).__name__})")
    return bool(value)


def choice(name, value, options):
    """``value`` if it is one of ``options`` (a name that no option knows is an error,
    never a fallback to a default)."""
    options = list(options)
    value = _scalar(value)
    if not any(_same(value, o) for o in options):
        raise ValueError(f"{name}: must be one of {', '.join(repr(o) for o in options)}; got {show(value)}")
    return value


def _same(value, option):
    """value == option, of the same kind (a string for a string; True is not 1)."""
    if isinstance(value, (bool, np.bool_)) != isinstance(option, (bool, np.bool_)):
        return False
    if isinstance(option, str):
        return isinstance(value, str) and value == option
    if isinstance(option, numbers.Integral):
        return isinstance(value, numbers.Integral) and value == option
    if isinstance(option, numbers.Real):
        return isinstance(value, numbers.Real) and value == option
    return value is option


def array(name, value, shape=None, *, finite=True, ndim=None):
    """``value`` as a float ndarray: real numbers only (no bools, complex values, strings
    or objects), finite unless ``finite=False``, of ``shape`` (a tuple whose None entries
    match any length) or of ``ndim`` dimensions."""
    if isinstance(value, (str, bytes, dict, set)) or value is None:
        raise TypeError(f"{name}: expected an array of real numbers, got {show(value)} ({type(value).__name__})")
    try:
        a = np.asarray(value)
    except (TypeError, ValueError):
        raise TypeError(f"{name}: expected an array of real numbers, got {show(value)}") from None
    if a.dtype.kind == "O":
        # e.g. a list mixing numpy and Python scalars: every element must be a real number
        try:
            flat = [number(f"{name}[{i}]", v, finite=False) for i, v in enumerate(a.ravel())]
        except TypeError:
            raise TypeError(f"{name}: expected an array of real numbers, got {show(value)}") from None
        a = np.array(flat, dtype=float).reshape(a.shape)
    elif a.dtype.kind not in "fiu":
        kind = {"b": "bool", "c": "complex", "U": "str", "S": "bytes"}.get(a.dtype.kind, str(a.dtype))
        raise TypeError(f"{name}: expected an array of real numbers, got {kind} values: {show(value)}")
    a = a.astype(float)
    if ndim is not None and a.ndim != ndim:
        raise ValueError(f"{name}: expected a {ndim}-D array, got shape {a.shape}")
    if shape is not None:
        if a.ndim != len(shape) or any(s is not None and s != n for s, n in zip(shape, a.shape)):
            want = "(" + ", ".join("N" if s is None else str(s) for s in shape) + ("," if len(shape) == 1 else "") + ")"
            raise ValueError(f"{name}: expected shape {want}, got {a.shape}")
    if finite and not np.all(np.isfinite(a)):
        raise ValueError(f"{name}: every entry must be finite, got {show(a.tolist())}")
    return a


def vector(name, value, n=None, *, finite=True):
    """A 1-D float ndarray of length ``n`` (any length when None)."""
    return array(name, value, (n,), finite=finite)


def optional(check, name, value, *args, **kwargs):
    """None, or ``check(name, value, ...)``."""
    return None if value is None else check(name, value, *args, **kwargs)
