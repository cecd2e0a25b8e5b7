"""Quadratic domain constraints ``g(z) >= margin`` that a basin estimate must hold on its
whole set (a stride's domain, which a smooth Taylor model does not see)."""
from dataclasses import dataclass

import numpy as np

from ..._util import validate as check
from ..._util.quadratic import quadratic_form
from .taylor import positive_per_coordinate

__all__ = ["QuadraticConstraint", "quadratic_constraint"]


# --- domain constraints ---------------------------------------------------------------------

@dataclass
class QuadraticConstraint:
    """``g(dx) = g0 + grad' dx + 1/2 dx' hess dx >= margin``: a quadratic model of a
    scalar condition on the section state that the stride needs (its domain), for
    :func:`sos_estimate` (``constraints=``)."""

    name: str
    g0: float
    grad: np.ndarray
    hess: np.ndarray
    margin: float = 0.0
    fun: object = None            #: the exact g(z), for checks

    def __call__(self, dx):
        dx = np.asarray(dx, float)
        return (self.g0 + dx @ self.grad + 0.5 * quadratic_form(dx, self.hess)
                - self.margin)


def quadratic_constraint(fun, z_star, *, name="g", margin=0.0, scale=None, step=1e-3):
    """Second-order Taylor model of the scalar ``fun(z)`` at ``z_star`` by central
    differences of its values (steps ``step * scale``, scale as in
    :func:`taylor_model`) as a :class:`QuadraticConstraint` ``fun >= margin``."""
    if not callable(fun):
        raise TypeError(f"fun: expected a callable z -> float, got {fun!r}")
    z = check.array("z_star", z_star, ndim=1)
    n = len(z)
    if n == 0:
        raise ValueError("z_star: expected at least one coordinate")
    if not isinstance(name, str):
        raise TypeError(f"name: expected a string, got {name!r}")
    margin = check.finite("margin", margin)
    scale = np.maximum(0.05, 0.05 * np.abs(z)) if scale is None else positive_per_coordinate("scale", scale, n)
    h = check.positive("step", step) * scale

    def value(x):
        return check.finite("fun(z)", fun(x))
    f0 = value(z)
    grad = np.empty(n)
    hess = np.empty((n, n))
    E = np.diag(h)
    for i in range(n):
        fp, fm = value(z + E[i]), value(z - E[i])
        grad[i] = (fp - fm) / (2 * h[i])
        hess[i, i] = (fp - 2 * f0 + fm) / h[i] ** 2
        for j in range(i):
            hess[i, j] = hess[j, i] = (value(z + E[i] + E[j]) - value(z + E[i] - E[j])
                                       - value(z - E[i] + E[j]) + value(z - E[i] - E[j])) / (4 * h[i] * h[j])
    return QuadraticConstraint(name=name, g0=f0, grad=grad, hess=hess, margin=margin, fun=fun)
