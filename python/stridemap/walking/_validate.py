"""Argument checks of the walking modules: the package's shared checks
(:mod:`stridemap._validate`) and the wrapper that turns arithmetic overflow into a
ValueError naming the arguments."""
import numpy as np

from .._validate import array, choice, count, flag, nonnegative, number, positive

__all__ = ["positive", "nonnegative", "number", "count", "flag", "choice", "positive_array",
           "real_array", "arithmetic_errors_as_value_errors"]


def real_array(name, value):
    """A float array (any shape) of finite real numbers."""
    return array(name, value)


def positive_array(name, value):
    """A float array (any shape) whose entries are finite and > 0."""
    a = array(name, value)
    if not np.all(a > 0.0):
        raise ValueError(f"{name}: every entry must be > 0, got {a.tolist()}")
    return a


def arithmetic_errors_as_value_errors(fn):
    """Public-edge wrapper: an overflow or division by zero caused by extreme arguments
    (Python floats raise OverflowError / ZeroDivisionError) becomes a ValueError that
    names the function's arguments, like every other bad input."""
    import functools
    import inspect

    names = ", ".join(inspect.signature(fn).parameters)

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except (OverflowError, ZeroDivisionError, FloatingPointError) as e:
            raise ValueError(f"{names}: out of the representable range in {fn.__name__} ({e})") from None
    return wrapper
