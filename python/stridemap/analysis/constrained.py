"""Constrained equations of motion and minimum-norm torques (seed 001, section 2, App. A).

For ``A(x) xdd = C u + g(x) + E^T f`` with the constraints ``e(x) = 0``, ``E = de/dx``
and ``h + E xdd = 0`` (``h = Edot xdot``, (A4)-(A5)):

- :func:`accelerations` -- ``(xdd, f)`` of (A11) and (A10) for given torques ``u``;
- :func:`projector` -- ``P`` of (A13), :func:`complement_basis` -- ``E_p`` of (A6);
- :func:`reduced_equation` -- ``Q C u = Q (A xdd - g)``, ``Q = E_p P`` ((3), (A12));
- :func:`minimum_norm_torque` -- the ``u`` of (26) subject to (3), from the KKT system (27);
- :func:`floor_conditions` -- (b.1) unilateral floor force and (b.2) friction cone.

Shapes: ``A`` (n, n) symmetric positive definite, ``C`` (n, k), ``u`` (k,), ``g`` (n,),
``E`` (m, n) of full row rank (m may be 0: ``E`` of shape (0, n), or empty), ``h`` (m,);
vectors are 1-D and matrices 2-D (a column (k, 1) is not a vector (k,)). Bad input raises ``ValueError``
naming the argument: wrong shapes, non-finite entries, ``A`` not SPD, a rank-deficient
``E``, an ``xdd`` violating ``h + E xdd = 0``, or a ``QC`` without full row rank (then (27)
is singular). The C++ implementation is ``cpp/include/stridemap/dynamics/constrained_dynamics.hpp``.
"""
import numpy as np

from .._core import constrained as _constrained
from .._util import validate as check

CONSTRAINT_TOLERANCE = _constrained.CONSTRAINT_TOLERANCE  #: relative tolerance of h + E xdd = 0
RANK_TOLERANCE = _constrained.RANK_TOLERANCE  #: relative singular-value threshold of the rank tests
FloorCheck = _constrained.FloorCheck
ReducedEquation = _constrained.ReducedEquation

__all__ = [
    "accelerations", "projector", "complement_basis", "reduced_equation", "ReducedEquation",
    "minimum_norm_torque", "floor_conditions", "FloorCheck", "RANK_TOLERANCE", "CONSTRAINT_TOLERANCE",
]


def _shape(shape):
    return "(" + ", ".join(str(d) for d in shape) + ("," if len(shape) == 1 else "") + ")"


def _matrix(name, value, rows=None, cols=None, *, why="", labels=("n", "k")):
    """A real 2-D float array of ``rows`` x ``cols`` (None: any), checked here so that a
    wrong shape is named (the C++ functions check finiteness, symmetry, definiteness and
    rank, and name the argument too)."""
    a = check.array(name, value, finite=False)
    want = f"({labels[0] if rows is None else rows}, {labels[1] if cols is None else cols})"
    if a.ndim != 2 or (rows is not None and a.shape[0] != rows) or (cols is not None and a.shape[1] != cols):
        raise ValueError(f"{name}: expected a matrix of shape {want}{why}, got shape {_shape(a.shape)}")
    return a


def _mass_matrix(A):
    a = check.array("A", A, finite=False)
    if a.ndim != 2 or a.shape[0] != a.shape[1] or a.shape[0] == 0:
        raise ValueError(f"A: expected a square n x n mass matrix (n >= 1), got shape {_shape(a.shape)}")
    return a


def _constraints(E, n):
    """E (m, n); an empty E (``[]``, shape (0,) or (0, n)) is m = 0, no constraint."""
    a = check.array("E", E, finite=False)
    if a.size == 0 and a.ndim <= 2 and (a.ndim < 2 or a.shape[1] in (0, n)):
        return np.zeros((0, n))
    return _matrix("E", a, None, n, why=" (one column per coordinate of A)", labels=("m", "n"))


def _vector(name, value, n, why):
    a = check.array(name, value, finite=False)
    if a.size == 0 and n == 0:
        return np.zeros(0)
    if a.shape != (n,):
        raise ValueError(f"{name}: expected shape ({n},) ({why}), got shape {_shape(a.shape)}")
    return a


def _system(A, C, E, *, actuated=True):
    """A, C and E checked against each other: (A, C, E, n, k, m); no C when not ``actuated``."""
    A = _mass_matrix(A)
    n = A.shape[0]
    if actuated:
        C = _matrix("C", C, n, None, why=" (one row per coordinate of A)")
    E = _constraints(E, n)
    return A, C, E, n, (C.shape[1] if actuated else None), E.shape[0]


def accelerations(A, C, u, g, E, h):
    A, C, E, n, k, m = _system(A, C, E)
    u = _vector("u", u, k, "one torque per column of C")
    g = _vector("g", g, n, "one generalised force per coordinate")
    h = _vector("h", h, m, "one entry per constraint, a row of E")
    return _constrained.accelerations(A, C, u, g, E, h)


def projector(A, E):
    A, _, E, *_ = _system(A, None, E, actuated=False)
    return _constrained.projector(A, E)


def complement_basis(E):
    a = check.array("E", E, finite=False)
    if a.ndim != 2 or a.shape[1] == 0:
        raise ValueError(f"E: expected a matrix of shape (m, n) with n >= 1, got shape {_shape(a.shape)}")
    return _constrained.complement_basis(a)


def reduced_equation(A, C, g, E, xdd, E_p=None):
    A, C, E, n, k, m = _system(A, C, E)
    g = _vector("g", g, n, "one generalised force per coordinate")
    xdd = _vector("xdd", xdd, n, "one acceleration per coordinate")
    if E_p is not None:
        E_p = _matrix("E_p", E_p, n - m, n, why=" (n - m rows completing E)")
    return _constrained.reduced_equation(A, C, g, E, xdd, E_p)


def minimum_norm_torque(A, C, g, E, h, xdd):
    A, C, E, n, k, m = _system(A, C, E)
    g = _vector("g", g, n, "one generalised force per coordinate")
    h = _vector("h", h, m, "one entry per constraint, a row of E")
    xdd = _vector("xdd", xdd, n, "one acceleration per coordinate")
    return _constrained.minimum_norm_torque(A, C, g, E, h, xdd)


def _indices(name, value, what):
    if isinstance(value, (str, bytes)) or not hasattr(value, "__iter__"):
        raise TypeError(f"{name}: expected {what}, got {value!r}")
    return list(value)


def floor_conditions(f, normal, tangential, mu):
    f = check.array("f", f, finite=False)
    if f.ndim != 1:
        raise ValueError(f"f: expected a vector of constraint forces, shape (m,), got shape {_shape(f.shape)}")
    normal = [check.count("normal", i, minimum=0) for i in _indices("normal", normal, "a list of indices into f")]
    contacts = _indices("tangential", tangential, "one list of indices per contact")
    if len(contacts) != len(normal):
        raise ValueError(f"tangential: expected one list of indices per contact, {len(normal)} (one per entry of "
                         f"normal), got {len(contacts)}")
    tang = []
    for c, t in enumerate(contacts):
        t = [check.count("tangential", i, minimum=0)
             for i in _indices("tangential", t, f"a list of indices into f for contact {c}")]
        if len(t) > 2:
            raise ValueError(f"tangential: contact {c} has {len(t)} tangential components {t}, at most two")
        tang.append(t)
    seen = {}
    for name, indices in [("normal", normal)] + [("tangential", t) for t in tang]:
        for i in indices:
            if i >= len(f):
                raise ValueError(f"{name}: index {i} outside f (length {len(f)})")
            if i in seen:
                raise ValueError(f"{name}: index {i} of f is used twice (already in {seen[i]})")
            seen[i] = name
    mu = check.nonnegative("mu", mu)
    out = _constrained.floor_conditions(f, normal, tang, mu)
    if not (np.all(np.isfinite(out.tangential_force)) and np.all(np.isfinite(out.friction_margin))):
        # |f_t| = sqrt(sum f_t^2) or mu f_n overflows (entries beyond ~1e154): the cone test
        # would compare infinities
        raise ValueError(f"f, mu: the friction cone (b.2) overflows in floating point for these forces "
                         f"(max |f| = {float(np.max(np.abs(f))):g} N, mu = {mu:g}); rescale the forces")
    return out


for _f in (accelerations, projector, complement_basis, reduced_equation, minimum_norm_torque, floor_conditions):
    _f.__doc__ = getattr(_constrained, _f.__name__).__doc__
del _f
