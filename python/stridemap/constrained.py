"""Constrained equations of motion and minimum-norm torques (seed 001, section 2, App. A).

For ``A(x) xdd = C u + g(x) + E^T f`` with the constraints ``e(x) = 0``, ``E = de/dx``
and ``h + E xdd = 0`` (``h = Edot xdot``, (A4)-(A5)):

- :func:`accelerations` -- ``(xdd, f)`` of (A11) and (A10) for given torques ``u``;
- :func:`projector` -- ``P`` of (A13), :func:`complement_basis` -- ``E_p`` of (A6);
- :func:`reduced_equation` -- ``Q C u = Q (A xdd - g)``, ``Q = E_p P`` ((3), (A12));
- :func:`minimum_norm_torque` -- the ``u`` of (26) subject to (3), from the KKT system (27);
- :func:`floor_conditions` -- (b.1) unilateral floor force and (b.2) friction cone.

Shapes: ``A`` (n, n) symmetric positive definite, ``C`` (n, k), ``u`` (k,), ``g`` (n,),
``E`` (m, n) of full row rank (m may be 0), ``h`` (m,). Bad input raises ``ValueError``
naming the argument: wrong shapes, non-finite entries, ``A`` not SPD, a rank-deficient
``E``, an ``xdd`` violating ``h + E xdd = 0``, or a ``QC`` without full row rank (then (27)
is singular). The C++ implementation is ``cpp/include/stridemap/dynamics/constrained_dynamics.hpp``.
"""
from ._core import constrained as _constrained
from . import _validate as check

CONSTRAINT_TOLERANCE = _constrained.CONSTRAINT_TOLERANCE  #: relative tolerance of h + E xdd = 0
RANK_TOLERANCE = _constrained.RANK_TOLERANCE  #: relative singular-value threshold of the rank tests
FloorCheck = _constrained.FloorCheck
ReducedEquation = _constrained.ReducedEquation

__all__ = [
    "accelerations", "projector", "complement_basis", "reduced_equation", "ReducedEquation",
    "minimum_norm_torque", "floor_conditions", "FloorCheck", "RANK_TOLERANCE", "CONSTRAINT_TOLERANCE",
]


def _real(**arrays):
    """Each argument as a real float array (no bools, complex values or strings). Shapes
    and finiteness are checked by the C++ functions, which name the argument."""
    return [check.array(name, value, finite=False) for name, value in arrays.items()]


def accelerations(A, C, u, g, E, h):
    return _constrained.accelerations(*_real(A=A, C=C, u=u, g=g, E=E, h=h))


def projector(A, E):
    return _constrained.projector(*_real(A=A, E=E))


def complement_basis(E):
    return _constrained.complement_basis(*_real(E=E))


def reduced_equation(A, C, g, E, xdd, E_p=None):
    args = _real(A=A, C=C, g=g, E=E, xdd=xdd)
    return _constrained.reduced_equation(*args, None if E_p is None else _real(E_p=E_p)[0])


def minimum_norm_torque(A, C, g, E, h, xdd):
    return _constrained.minimum_norm_torque(*_real(A=A, C=C, g=g, E=E, h=h, xdd=xdd))


def floor_conditions(f, normal, tangential, mu):
    (f,) = _real(f=f)
    if isinstance(normal, (str, bytes)) or not hasattr(normal, "__iter__"):
        raise TypeError(f"normal: expected a list of indices into f, got {normal!r}")
    if isinstance(tangential, (str, bytes)) or not hasattr(tangential, "__iter__"):
        raise TypeError(f"tangential: expected one list of indices per contact, got {tangential!r}")
    normal = [check.count("normal", i, minimum=0) for i in normal]
    tang = []
    for c in tangential:
        if isinstance(c, (str, bytes)) or not hasattr(c, "__iter__"):
            raise TypeError(f"tangential: expected one list of indices per contact, got {tangential!r}")
        tang.append([check.count("tangential", i, minimum=0) for i in c])
    return _constrained.floor_conditions(f, normal, tang, check.nonnegative("mu", mu))


for _f in (accelerations, projector, complement_basis, reduced_equation, minimum_norm_torque, floor_conditions):
    _f.__doc__ = getattr(_constrained, _f.__name__).__doc__
del _f
