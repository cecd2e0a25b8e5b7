"""Finite differences for checking exact Jacobians against a reference map."""
import numpy as np


def five_point_jacobian(f, x, steps):
    """Jacobian of ``f`` at ``x`` by the fourth-order central stencil
    ``[8 (f(x+h) - f(x-h)) - (f(x+2h) - f(x-2h))] / (12 h)`` (Richardson extrapolation of
    two central differences), column j with step ``steps[j]``.

    Truncation error O(h^4 |f^(5)|); the rounding/integration noise ``delta`` of ``f``
    contributes about ``1.5 delta / h``.
    """
    x = np.asarray(x, dtype=float)
    cols = []
    for j, h in enumerate(np.broadcast_to(steps, x.shape)):
        e = np.zeros_like(x)
        e[j] = h
        d1 = np.asarray(f(x + e)) - np.asarray(f(x - e))
        d2 = np.asarray(f(x + 2 * e)) - np.asarray(f(x - 2 * e))
        cols.append((8.0 * d1 - d2) / (12.0 * h))
    return np.column_stack(cols)


def relative_steps(x, h):
    """Steps ``h * max(1, |x_j|)``: relative for large coordinates, absolute near zero."""
    return h * np.maximum(1.0, np.abs(np.asarray(x, dtype=float)))
