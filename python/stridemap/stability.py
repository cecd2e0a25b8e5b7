"""Stability of fixed points and discrete-time LQR on linearised return maps."""
from dataclasses import dataclass

import numpy as np

from . import _core
from . import _validate as check

__all__ = ["stability", "dlqr", "Stability"]


@dataclass
class Stability:
    eigenvalues: np.ndarray   #: by decreasing modulus
    spectral_radius: float
    abs_determinant: float    #: |det A| (seed 003, eq. 17)


def _matrix(name, A):
    # Non-finite entries are left to the core, which names the matrix.
    return check.array(name, A, ndim=2, finite=False)


def stability(A):
    """Eigenvalues (by decreasing modulus), spectral radius and |det| of a square matrix."""
    r = _core.analyze_stability(_matrix("A", A))
    return Stability(np.array(r.eigenvalues), r.spectral_radius, r.abs_determinant)


def dlqr(A, B, Q, R):
    """Discrete-time LQR for z+ = A z + B u, cost sum z'Qz + u'Ru.

    Returns ``(K, P, closed_loop_eigenvalues)`` with ``u = -K z``. Raises ``ValueError``
    for inconsistent or indefinite inputs and :class:`~stridemap.ConvergenceError`
    when (A, B) is not stabilisable.
    """
    r = _core.dlqr(_matrix("A", A), _matrix("B", B), _matrix("Q", Q), _matrix("R", R))
    return np.array(r.K), np.array(r.P), np.array(r.closed_loop_eigenvalues)
