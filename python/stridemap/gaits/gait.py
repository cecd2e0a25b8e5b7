"""Periodic gaits: fixed points of return maps.

:func:`fixed_point` is the general solver (Gauss-Newton with Levenberg-Marquardt
damping on the exact Jacobians, or NLopt SLSQP under bounds). :class:`Gait` is a
passive gait with its stability and class; the requests (:func:`check_request`,
:func:`solve_request`) are those of :func:`~stridemap.find_gait` and
:func:`~stridemap.find_gaits` (:mod:`stridemap.gaits.search`). Everything
model-specific comes from the model's traits (:mod:`stridemap.maps.traits`).
"""
from dataclasses import dataclass

import numpy as np

from .. import _core
from .._util import validate as check
from . import arclength as _arclength
from .gait_class import format_class, gait_class
from ..maps.return_map import ReturnMap
from ..maps.stability import remove_trivial, stability
from ..maps.traits import traits_of

__all__ = ["Gait", "fixed_point", "FixedPoint", "MultipleGaitsWarning"]


class MultipleGaitsWarning(UserWarning):
    """:func:`~stridemap.find_gait` returned one of several gaits that answer a request
    (:func:`~stridemap.find_gaits` lists them all)."""


@dataclass
class FixedPoint:
    """Result of :func:`fixed_point`."""

    z: np.ndarray
    alpha: dict
    residual: float
    iterations: int
    jacobian: np.ndarray
    parameter_jacobian: np.ndarray
    period: float


def _fixes(P, fix):
    eqs = []
    if fix is not None and not isinstance(fix, dict):
        raise TypeError(f"fix: expected a dict {{name: value}}, got {fix!r}")
    for name, value in (fix or {}).items():
        check.choice("fix", name, [*P.coordinates, *P.alpha_names])
        value = check.finite(f"fix[{name!r}]", value)
        if name in P.coordinates:
            eqs.append(_core.fix_coordinate(P.coordinates.index(name), float(value)))
        elif name in P.alpha_names:
            eqs.append(_core.fix_parameter(P.alpha_names.index(name), float(value)))
        else:
            raise ValueError(f"fix: unknown name {name!r} (coordinates {P.coordinates}, parameters {P.alpha_names})")
    return eqs


def fixed_point(P, z0, *, fix=None, free=(), alpha=None, bounds=None, tol=1e-8, max_iterations=50):
    """Solves z = P(z, alpha) for z and the parameters named in ``free``.

    ``fix`` adds equations ``{name: value}`` on section coordinates or parameters
    (e.g. ``{"xd": 1.2}`` fixes the forward speed). With ``bounds=(lower, upper)`` on
    ``[z, alpha_free]`` the search runs NLopt SLSQP instead. Raises
    :class:`~stridemap.ConvergenceError` when no fixed point is found.

    Parameters
    ----------
    P : ReturnMap
        The map.
    z0 : array_like, shape (P.dim,)
        Starting section state (SI units of ``P.coordinates``).
    fix : dict, optional
        ``{name: value}``: a section coordinate or a map parameter held at a value (its
        SI unit).
    free : sequence of str
        Map parameters (``P.alpha_names``) solved for with z.
    alpha : array_like, optional
        The map's parameters; default ``P.alpha``.
    bounds : tuple of array_like, optional
        ``(lower, upper)`` on ``[z, alpha_free]``; selects NLopt SLSQP.
    tol : float
        Tolerance on the residual, max-norm in section units.
    max_iterations : int
        Newton (or SLSQP) iterations.

    Returns
    -------
    FixedPoint
        ``z``, ``alpha`` (a dict by name), ``residual``, ``iterations``, the Jacobians
        at the fixed point and the ``period`` (s).

    Raises
    ------
    ConvergenceError
        No fixed point was found.
    TypeError, ValueError
        A bad argument, naming it.

    Examples
    --------
    >>> import stridemap as sm
    >>> P = sm.ReturnMap(sm.models.SLIP(), sm.policies.FixedTouchdown(0.3))
    >>> fp = sm.fixed_point(P, [1.0, 3.0], fix={"xd": 3.0})
    >>> round(float(fp.z[1]), 6)
    3.0
    """
    if not isinstance(P, ReturnMap):
        raise TypeError(f"P: expected a stridemap ReturnMap, got {type(P).__name__}")
    z0 = check.vector("z0", z0, P.dim)
    if isinstance(free, str) or not isinstance(free, (list, tuple)):
        raise TypeError(f"free: expected a list of parameter names, got {free!r}")
    idx = [P.alpha_names.index(check.choice("free", name, P.alpha_names)) for name in free]
    a0 = P.alpha if alpha is None else check.vector("alpha", alpha, len(P.alpha_names))
    opt = _core.FixedPointOptions()
    opt.tolerance = check.positive("tol", tol)
    opt.max_iterations = check.count("max_iterations", max_iterations)
    eqs = _fixes(P, fix)
    if bounds is None:
        r = _core.solve_fixed_point(P._map, z0, a0, idx, eqs, opt)
    else:
        n = P.dim + len(idx)
        if not isinstance(bounds, (list, tuple)) or len(bounds) != 2:
            raise TypeError(f"bounds: expected (lower, upper), got {bounds!r}")
        lo = check.vector("lower", bounds[0], n, finite=False)
        hi = check.vector("upper", bounds[1], n, finite=False)
        if np.any(np.isnan(lo)) or np.any(np.isnan(hi)) or np.any(lo > hi):
            raise ValueError(f"lower: bounds=(lower, upper) needs lower <= upper, got {lo} and {hi}")
        r = _core.solve_fixed_point_bounded(P._map, z0, a0, idx, eqs, lo, hi, opt)
    s = r.stride
    return FixedPoint(z=np.array(r.z), alpha=dict(zip(P.alpha_names, np.array(r.alpha))),
                      residual=r.residual, iterations=r.iterations, jacobian=np.array(s.jacobian),
                      parameter_jacobian=np.array(s.parameter_jacobian), period=s.period)


@dataclass
class Gait:
    """A periodic gait (fixed point of the return map) with its linear stability.

    Made by :func:`find_gait`, :func:`find_gaits` and the families of
    :func:`continue_family`; not constructed directly.

    Attributes
    ----------
    model : stridemap model
        The model.
    return_map : ReturnMap
        The passive map whose fixed point the gait is.
    z : ndarray
        The section state of the gait (SI units of ``return_map.coordinates``).
    eigenvalues : ndarray
        The eigenvalues of the exact Jacobian DP at ``z``.
    """

    model: object
    return_map: ReturnMap
    z: np.ndarray                 #: fixed point on the section
    touchdown: tuple              #: the gait parameters (touchdown angles, rad), in the order of the model's traits
    forward_speed: float          #: forward speed at the section (traits: forward_speed), m/s
    period: float                 #: stride period, s
    energy: float                 #: total energy, J
    jacobian: np.ndarray          #: DP at the fixed point
    eigenvalues: np.ndarray       #: of DP, by decreasing modulus
    spectral_radius: float
    abs_det: float                #: |det DP|
    phases: list                  #: phase sequence of the stride
    events: list                  #: events of the stride
    liftoff: tuple = ()           #: liftoff angles, same order as touchdown, rad (where the model reports them)
    stance_sweep: tuple = ()      #: bounding: change of each leg's angle relative to the torso in stance, rad
    symmetry_residual: float = float("nan")  #: max |G x - z| for the model's symmetry map (bounding: seed 003, eq. 16)
    residual: float = float("nan")           #: max |P(z) - z| at the solution
    nontrivial_eigenvalues: np.ndarray = None  #: eigenvalues without the traits' trivial ones
    nontrivial_spectral_radius: float = float("nan")  #: their largest modulus
    gait_class: tuple = ()        #: the cycle of phases of the stride (:func:`stridemap.gaits.gait_class.gait_class`)
    #: how many other gaits of the accepted classes answer the request (``None``: not searched)
    alternatives: object = None
    found_by: str = ""            #: "guess", "continuation" or "search" (:func:`~stridemap.find_gait`)

    def __repr__(self):
        ev = ", ".join(f"{e:.4g}" for e in self.eigenvalues)
        others = "" if not self.alternatives else f", {self.alternatives} other gaits at this request"
        return (f"Gait({self.model.name}, xd={self.forward_speed:.4g} m/s, touchdown={tuple(round(a, 5) for a in self.touchdown)}, "
                f"period={self.period:.4g} s, eigenvalues=[{ev}], class {format_class(self.gait_class)}{others})")


def gait_parameter_values(P, z):
    """The values of the traits' gait parameters on the map ``P`` at ``z``."""
    tr = traits_of(P.model)
    names, alpha = P.alpha_names, P.alpha
    return tuple(float(z[P.coordinates.index(n)]) if n in P.coordinates else float(alpha[names.index(n)])
                 for n in tr.gait_parameters)


def forward_speed(P, z):
    """The forward speed (m/s) of the section state ``z`` of ``P``, read as the traits say."""
    return _arclength.GaitEquations(P, traits_of(P.model), alpha0=P.alpha, D=np.zeros((len(P.alpha), 0)),
                                    speed=None, coordinates={}, scale=np.ones(P.dim)).forward_speed(z)


def _describe(P, z, residual):
    tr = traits_of(P.model)
    z1, A = P.jacobian(z)
    st = P.evaluate(z)
    s = stability(A)
    extra = dict(tr.describe(P, z, st))
    if tr.symmetry is not None:
        G, guard, section, states = tr.symmetry
        ev = [e for e in st.events if e["guard"] == guard]
        if P.section_name == section and ev:
            extra["symmetry_residual"] = float(np.max(np.abs(np.asarray(G) * ev[0]["x"][states] - z)))
    w = remove_trivial(s.eigenvalues, tr.trivial(P.section_name))
    return Gait(model=P.model, return_map=P, z=np.array(z), touchdown=gait_parameter_values(P, z),
                forward_speed=forward_speed(P, z), period=st.period, energy=P.energy(z), jacobian=A,
                eigenvalues=s.eigenvalues, spectral_radius=s.spectral_radius, abs_det=s.abs_determinant,
                phases=st.phases, events=st.events, residual=residual, nontrivial_eigenvalues=w,
                nontrivial_spectral_radius=float(np.max(np.abs(w))) if len(w) else 0.0,
                gait_class=gait_class(st.phases), **extra)


def passive_map(model, touchdown, section=None, **options):
    """The return map of ``model`` under its passive policy with gait parameters
    ``touchdown`` (traits: ``policy``, ``gait_parameters``) on ``section``."""
    tr = traits_of(model)
    return ReturnMap(model, tr.policy(tuple(float(a) for a in touchdown)), section or tr.default_section,
                     **options)


def check_request(model, forward_speed, touchdown):
    """(traits, speed, gait parameters) of a request, checked against the model's traits:
    ``ValueError`` naming the argument for a value out of range."""
    tr = traits_of(model)
    n = len(tr.gait_parameters)
    td = np.atleast_1d(touchdown) if np.ndim(touchdown) == 0 else touchdown
    td = check.vector("touchdown", td, n)
    lo, hi = tr.gait_parameter_range
    if np.any(td <= lo) or np.any(td >= hi):
        raise ValueError(f"touchdown: {', '.join(tr.gait_parameters)} must be within ({lo:.6g}, {hi:.6g}), got {td}")
    v = check.finite("forward_speed", forward_speed)
    vlo, vhi = tr.speed_range
    if not vlo < v < vhi:
        raise ValueError(f"forward_speed: must be within ({vlo:g}, {vhi:g}) m/s for {model.name}, got {v:g}")
    return tr, v, tuple(float(a) for a in td)


def _request_equations(P, tr, v, td):
    """Equations of the gait at speed v with gait parameters td on P (no extra unknowns)."""
    coords = {P.coordinates.index(n): (val, np.zeros(0)) for n, val in zip(tr.gait_parameters, td)
              if n in P.coordinates}
    return _arclength.GaitEquations(P, tr, alpha0=P.alpha, D=np.zeros((len(P.alpha), 0)),
                                    speed=(v, np.zeros(0)), coordinates=coords, scale=np.ones(P.dim))


def solve_request(P, z0, v, td, tol, max_iterations=50):
    """The fixed point of ``P`` near ``z0`` at forward speed ``v`` with gait parameters
    ``td``: (z, residual). Where the speed is a section coordinate, the core's damped
    Gauss-Newton (:func:`fixed_point`); else Gauss-Newton on the traits' equations."""
    tr = traits_of(P.model)
    if tr.forward_speed in P.coordinates:
        fix = {tr.forward_speed: v}
        fix.update({n: val for n, val in zip(tr.gait_parameters, td) if n in P.coordinates})
        fp = fixed_point(P, z0, fix=fix, tol=tol, max_iterations=max_iterations)
        return fp.z, fp.residual
    eq = _request_equations(P, tr, v, td)
    u, res, _, _ = _arclength.correct(eq, np.asarray(z0, dtype=float), None, None, tol, max_iterations)
    if u is None:
        raise _core.ConvergenceError(f"no fixed point near the guess: {res}")
    return u, res
