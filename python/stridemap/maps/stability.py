"""Stability of fixed points and discrete-time LQR on linearised return maps."""
from dataclasses import dataclass

import numpy as np

from .. import _core
from .._util import validate as check
from .traits import traits_of

__all__ = ["stability", "dlqr", "Stability"]


@dataclass
class Stability:
    eigenvalues: np.ndarray   #: by decreasing modulus
    spectral_radius: float
    abs_determinant: float    #: |det A| (seed 003, eq. 17)
    nontrivial: np.ndarray = None       #: the eigenvalues without the trivial ones
    nontrivial_spectral_radius: float = float("nan")  #: their largest modulus


def _matrix(name, A):
    # Non-finite entries are left to the core, which names the matrix.
    return check.array(name, A, ndim=2, finite=False)


def stability(A, trivial=()):
    """Eigenvalues (by decreasing modulus), spectral radius and |det| of a square matrix,
    and the eigenvalues left after removing, for each value in ``trivial``, the one
    closest to it. ``A`` may be a :class:`~stridemap.Gait`: its ``DP``, with the trivial
    eigenvalues of its model's traits on its section (``model.traits``)."""
    if hasattr(A, "return_map") and hasattr(A, "jacobian"):
        trivial = traits_of(A.model).trivial(A.return_map.section_name)
        A = A.jacobian
    trivial = check.array("trivial", trivial, ndim=1) if len(trivial) else np.zeros(0)
    r = _core.analyze_stability(_matrix("A", A))
    w = list(np.array(r.eigenvalues, dtype=complex))
    for t in trivial:
        if w:
            w.pop(int(np.argmin([abs(x - t) for x in w])))
    w = np.array(w)
    return Stability(np.array(r.eigenvalues), r.spectral_radius, r.abs_determinant, w,
                     float(np.max(np.abs(w))) if len(w) else 0.0)


def dlqr(A, B, Q, R):
    """Discrete-time LQR for z+ = A z + B u, cost sum z'Qz + u'Ru.

    Returns ``(K, P, closed_loop_eigenvalues)`` with ``u = -K z``. Raises ``ValueError``
    for inconsistent or indefinite inputs and :class:`~stridemap.ConvergenceError`
    when (A, B) is not stabilisable.
    """
    r = _core.dlqr(_matrix("A", A), _matrix("B", B), _matrix("Q", Q), _matrix("R", R))
    return np.array(r.K), np.array(r.P), np.array(r.closed_loop_eigenvalues)
