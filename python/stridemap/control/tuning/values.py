"""The values an objective may return, checked (a finite real number, a gradient of the
right length), and the exceptions that make a trial point infeasible rather than fatal."""
import numpy as np

from ... import _core
from ..._util import validate as check

__all__ = ["TRIAL_FAILURES", "real", "grad", "value_and_gradient"]

#: A trial point whose objective raises one of these is infeasible, not a crash.
TRIAL_FAILURES = (_core.StrideError, _core.ConvergenceError)


def real(name, value, x):
    """An objective's value as a finite float: anything else is the objective's error."""
    v = check._scalar(value)
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer, np.floating)):
        kind = "an array" if isinstance(v, np.ndarray) else type(v).__name__
        raise TypeError(f"{name}: expected a real number, got {check.show(value)} ({kind}) at x = {np.asarray(x).tolist()}")
    v = float(v)
    if not np.isfinite(v):
        raise ValueError(f"{name}: returned {v} at x = {np.asarray(x).tolist()} (a non-finite value; a failed stride "
                         "should raise its StrideError, which makes the point infeasible)")
    return v


def grad(name, value, n, x):
    """A gradient as n finite floats."""
    try:
        g = check.vector(name, value, n)
    except (TypeError, ValueError) as e:
        raise type(e)(f"{e} at x = {np.asarray(x).tolist()}") from None
    return g


def value_and_gradient(name, out, n, x):
    """(value, gradient) from an objective that returns the pair."""
    if not isinstance(out, (tuple, list)) or len(out) != 2:
        raise TypeError(f"{name}: with gradient=True it must return (value, gradient), got "
                        f"{check.show(out)} at x = {np.asarray(x).tolist()}")
    return real(name, out[0], x), grad(f"{name} (its gradient)", out[1], n, x)


