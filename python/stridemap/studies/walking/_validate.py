"""Argument checks of the walking modules: the package's shared checks
(:mod:`stridemap._util.validate`) and the wrapper that turns arithmetic overflow into a
ValueError naming the arguments."""
import numpy as np

from ..._util.validate import array, choice, count, flag, nonnegative, number, positive, show

__all__ = ["positive", "nonnegative", "number", "count", "flag", "choice", "show", "positive_array",
           "real_array", "roll_angle", "arithmetic_errors_as_value_errors"]


def real_array(name, value):
    """A float array (any shape) of finite real numbers."""
    return array(name, value)


def positive_array(name, value):
    """A float array (any shape) whose entries are finite and > 0."""
    a = array(name, value)
    if not np.all(a > 0.0):
        raise ValueError(f"{name}: every entry must be > 0, got {a.tolist()}")
    return a


def roll_angle(name, value):
    """A roll angle limit of the supporting legs (rad) in (0, pi/2): at pi/2 the legs lie
    flat on the floor (the default fall angle of the support phase), so a larger limit is
    no roll the legs can reach; it is most likely an angle in degrees."""
    v = number(name, value, minimum=0.0, exclusive=True)
    if not v < 0.5 * np.pi:
        hint = f" (in degrees? {v:g} deg is np.radians({v:g}) = {np.radians(v):.4g} rad)" if v < 90.0 else ""
        raise ValueError(f"{name}: a roll angle in rad, must be < pi/2 (the legs lie flat there), got {v:g}{hint}")
    return v


def _overflowed(value):
    """Whether a numeric result (a float, a float array, or a tuple of them) is not finite."""
    if isinstance(value, (tuple, list)):
        return any(_overflowed(v) for v in value)
    if isinstance(value, (float, np.floating, np.ndarray)) and np.asarray(value).dtype.kind == "f":
        return not np.all(np.isfinite(value))
    return False


def arithmetic_errors_as_value_errors(fn):
    """Public-edge wrapper: an overflow or division by zero caused by extreme arguments
    (Python floats raise OverflowError / ZeroDivisionError, numpy returns inf or nan)
    becomes a ValueError that names the function's arguments, like every other bad input."""
    import functools
    import inspect

    signature = inspect.signature(fn)
    names = ", ".join(signature.parameters)

    def given(args, kwargs):
        try:
            bound = signature.bind(*args, **kwargs)
        except TypeError:
            return ""
        return " (" + ", ".join(f"{k}={show(v, 40)}" for k, v in bound.arguments.items()) + ")"

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        try:
            with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
                out = fn(*args, **kwargs)
        except (OverflowError, ZeroDivisionError, FloatingPointError) as e:
            raise ValueError(f"{names}: out of the representable range in {fn.__name__} ({e})"
                             f"{given(args, kwargs)}") from None
        if _overflowed(out):
            raise ValueError(f"{names}: the result of {fn.__name__} is not finite for these arguments"
                             f"{given(args, kwargs)} (out of the representable range)")
        return out
    return wrapper
