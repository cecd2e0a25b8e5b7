"""The closed-loop return map of a stride controller with a linear law on some of the map's
parameters: ``F(z) = P(z, r - K (z - z*))``, with its exact Jacobian and a parallel batch."""
import numpy as np

from .._util import validate as check
from .return_map import ReturnMap

__all__ = ["ClosedLoop", "as_closed_loop"]


class ClosedLoop:
    """The closed-loop return map ``F(z) = P(z, r - K (z - z*))`` of a stride controller
    with a linear law on some of the map's parameters (a :class:`~stridemap.StrideLqr`, or
    any object with ``P``, ``z_star``, ``K``, ``columns`` and ``r``).

    ``F`` and its exact Jacobian ``dF/dz = dP/dz - dP/dalpha[:, columns] K``
    (chain rule on the core's exact Jacobians), and :meth:`batch` for many states in
    parallel (each sample gets its own alpha).
    """

    def __init__(self, controller):
        for name in ("P", "z_star", "K", "columns", "r"):
            if not hasattr(controller, name):
                raise TypeError(f"controller: needs attribute {name!r} (e.g. a sm.StrideLqr)")
        if not isinstance(controller.P, ReturnMap):
            raise TypeError(f"controller: its P must be a stridemap ReturnMap, got {type(controller.P).__name__}")
        self.controller = controller
        self.P = controller.P
        self.dim = self.P.dim
        na = len(self.P.alpha_names)
        self.z_star = check.vector("controller.z_star", controller.z_star, self.dim)
        self.columns = [check.count("controller.columns", c, minimum=0, maximum=na - 1) for c in controller.columns]
        self.K = check.array("controller.K", controller.K, (len(self.columns), self.dim))
        self.r = check.vector("controller.r", controller.r, na)

    def alpha(self, z):
        """The map's parameters at the section state ``z`` (rows for a 2-D ``z``)."""
        z = check.array("z", z, finite=False)
        if z.ndim not in (1, 2) or z.shape[-1] != self.dim:
            raise ValueError(f"z: expected shape ({self.dim},) or (N, {self.dim}), got {z.shape}")
        a = np.broadcast_to(self.r, z.shape[:-1] + self.r.shape).copy()
        # einsum sums each row in the same order whatever the number of rows (a matrix
        # product may not), so batch rows are bitwise the single evaluations
        a[..., self.columns] -= np.einsum("...j,ij->...i", z - self.z_star, self.K)
        return a

    def __call__(self, z):
        z = check.vector("z", z, self.dim)
        return self.P(z, self.alpha(z))

    def jacobian(self, z):
        """``(F(z), dF/dz)`` from the exact state and parameter Jacobians."""
        z = check.vector("z", z, self.dim)
        z1, A, B = self.P.parameter_jacobian(z, self.alpha(z))
        return z1, A - B[:, self.columns] @ self.K

    def batch(self, Z, threads=None):
        """``(F(Z), status)`` for the rows of ``Z`` in parallel (status 0: completed)."""
        Z = check.array("Z", Z, (None, self.dim), finite=False)
        return self.P.batch(Z, self.alpha(Z), threads=threads)


def as_closed_loop(c):
    """``c`` itself if it is a :class:`ClosedLoop`, else the closed loop of the controller ``c``."""
    return c if isinstance(c, ClosedLoop) else ClosedLoop(c)
