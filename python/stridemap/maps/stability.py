"""Stability of fixed points and discrete-time LQR on linearised return maps."""
from dataclasses import dataclass

import numpy as np

from .. import _core
from .._util import validate as check
from .traits import traits_of

__all__ = ["stability", "dlqr", "Stability", "remove_trivial", "trivial_mask", "closed_loop_nontrivial"]


def trivial_mask(eigenvalues, trivial):
    """A boolean mask of ``eigenvalues``, False at the trivial ones: for each value in
    ``trivial`` in turn, the eigenvalue closest to it among those not yet removed (the
    first of equals). This is the one place the package removes structural eigenvalues
    (a conserved energy's 1, a section's 0: ``model.traits.trivial``)."""
    w = np.asarray(eigenvalues, dtype=complex)
    keep = np.ones(len(w), bool)
    for t in trivial:
        if not keep.any():
            break
        keep[int(np.argmin(np.where(keep, np.abs(w - t), np.inf)))] = False
    return keep


def remove_trivial(eigenvalues, trivial):
    """The eigenvalues left after removing, for each value in ``trivial``, the one
    closest to it (:func:`trivial_mask`), in their order."""
    w = np.asarray(eigenvalues, dtype=complex)
    return w[trivial_mask(w, trivial)]


@dataclass
class Stability:
    eigenvalues: np.ndarray   #: by decreasing modulus
    spectral_radius: float
    abs_determinant: float    #: |det A| (seed 003, eq. 17)
    nontrivial: np.ndarray = None       #: the eigenvalues without the trivial ones
    nontrivial_spectral_radius: float = float("nan")  #: their largest modulus


def closed_loop_nontrivial(eigenvalues, trivial, tol=1e-6):
    """The eigenvalues of a closed-loop stride map without its neutral directions: every
    eigenvalue within ``tol`` of 1 (the energy level, and a family of gaits that the
    controller leaves neutral, as the symmetric touchdown law of seed 003 does; an energy
    controller leaves none), and for each other value of the passive map's ``trivial``
    (a section's 0) the eigenvalue closest to it if it is within ``tol``."""
    w = np.asarray(eigenvalues, dtype=complex)
    keep = w[np.abs(w - 1.0) >= tol]
    return remove_trivial(keep, [t for t in trivial if t != 1.0 and len(keep) and np.min(np.abs(keep - t)) < tol])


def _matrix(name, A):
    # Non-finite entries are left to the core, which names the matrix.
    return check.array(name, A, ndim=2, finite=False)


def stability(A, trivial=()):
    """Eigenvalues (by decreasing modulus), spectral radius and |det| of a square matrix,
    and the eigenvalues left after removing, for each value in ``trivial``, the one
    closest to it. ``A`` may be a :class:`~stridemap.Gait`: its ``DP``, with the trivial
    eigenvalues of its model's traits on its section (``model.traits``).

    Parameters
    ----------
    A : array_like, shape (n, n), or Gait
        The matrix (a return map's Jacobian DP), or a gait.
    trivial : sequence of float
        Eigenvalues to remove (e.g. 1 for the energy direction of a conservative map).

    Returns
    -------
    Stability
        ``eigenvalues``, ``spectral_radius``, ``abs_determinant``, the ``nontrivial``
        eigenvalues and their spectral radius.

    Raises
    ------
    ValueError
        ``A`` not square or not finite, naming it.

    Examples
    --------
    >>> import numpy as np, stridemap as sm
    >>> s = sm.stability(np.diag([0.5, -2.0, 1.0]), trivial=[1.0])
    >>> float(s.spectral_radius), s.nontrivial.tolist()
    (2.0, [(-2+0j), (0.5+0j)])
    """
    if hasattr(A, "return_map") and hasattr(A, "jacobian"):
        trivial = traits_of(A.model).trivial(A.return_map.section_name)
        A = A.jacobian
    trivial = check.array("trivial", trivial, ndim=1) if len(trivial) else np.zeros(0)
    r = _core.analyze_stability(_matrix("A", A))
    w = remove_trivial(r.eigenvalues, trivial)
    return Stability(np.array(r.eigenvalues), r.spectral_radius, r.abs_determinant, w,
                     float(np.max(np.abs(w))) if len(w) else 0.0)


def dlqr(A, B, Q, R):
    """Discrete-time LQR for z+ = A z + B u, cost sum z'Qz + u'Ru.

    Returns ``(K, P, closed_loop_eigenvalues)`` with ``u = -K z``. Raises ``ValueError``
    for inconsistent or indefinite inputs and :class:`~stridemap.ConvergenceError`
    when (A, B) is not stabilisable.

    Parameters
    ----------
    A : array_like, shape (n, n)
        State matrix.
    B : array_like, shape (n, m)
        Input matrix.
    Q : array_like, shape (n, n)
        State weight, positive semidefinite.
    R : array_like, shape (m, m)
        Input weight, positive definite.

    Returns
    -------
    K : ndarray, shape (m, n)
        The gain of u = -K z.
    P : ndarray, shape (n, n)
        The solution of the discrete algebraic Riccati equation.
    closed_loop_eigenvalues : ndarray, shape (n,)
        The eigenvalues of A - B K.

    Raises
    ------
    ValueError
        Inconsistent shapes or indefinite weights, naming the argument.
    ConvergenceError
        (A, B) is not stabilisable.

    Examples
    --------
    >>> import numpy as np, stridemap as sm
    >>> K, P, eig = sm.dlqr(np.array([[1.1]]), np.array([[1.0]]), np.eye(1), np.eye(1))
    >>> bool(abs(eig[0]) < 1)
    True
    """
    r = _core.dlqr(_matrix("A", A), _matrix("B", B), _matrix("Q", Q), _matrix("R", R))
    return np.array(r.K), np.array(r.P), np.array(r.closed_loop_eigenvalues)
