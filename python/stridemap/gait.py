"""Periodic gaits: fixed points of return maps.

:func:`fixed_point` is the general solver (Gauss-Newton with Levenberg-Marquardt
damping on the exact Jacobians, or NLopt SLSQP under bounds). :func:`find_gait`
finds the passive gait of a model at a requested forward speed and touchdown
angles, by pseudo-arclength continuation from a built-in seed gait when no guess is
given (through folds of the homotopy). Everything model-specific comes from the
model's traits (:mod:`stridemap.traits`).
"""
from dataclasses import dataclass

import numpy as np

from . import _core
from . import _validate as check
from . import _arclength
from .return_map import ReturnMap
from .stability import stability
from .traits import traits_of

__all__ = ["Gait", "find_gait", "fixed_point", "FixedPoint"]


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
    """A periodic gait (fixed point of the return map) with its linear stability."""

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

    def __repr__(self):
        ev = ", ".join(f"{e:.4g}" for e in self.eigenvalues)
        return (f"Gait({self.model.name}, xd={self.forward_speed:.4g} m/s, touchdown={tuple(round(a, 5) for a in self.touchdown)}, "
                f"period={self.period:.4g} s, eigenvalues=[{ev}])")


def remove_trivial(eigenvalues, trivial):
    """The eigenvalues left after removing, for each value in ``trivial``, the one
    closest to it."""
    w = list(np.asarray(eigenvalues, dtype=complex))
    for t in trivial:
        if not w:
            break
        w.pop(int(np.argmin([abs(x - t) for x in w])))
    return np.array(w)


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
                nontrivial_spectral_radius=float(np.max(np.abs(w))) if len(w) else 0.0, **extra)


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


def find_gait(model, forward_speed, touchdown, *, guess=None, section=None, tol=1e-8, max_points=400, **options):
    """The passive gait of ``model`` with forward speed ``forward_speed`` (m/s) and gait
    parameters ``touchdown`` (rad; the names are ``model.traits.gait_parameters``:
    ``(anterior, posterior)`` touchdown angles for the bounding model, a number for the
    SLIP, ``(back, front)`` for the pronk, ``(theta_td_p, theta_td_a)`` for the Minitaur).

    Passive gaits form a family in (z, gait parameters) with one fixed-point equation
    redundant by energy conservation; fixing the speed isolates a gait. Without
    ``guess`` (a section state or a :class:`Gait`), the gait is reached from the nearest
    built-in seed gait (traits: ``seeds``) by pseudo-arclength continuation of the
    homotopy that moves speed, gait parameters and model parameters linearly from the
    seed's to the request's (so folds of the homotopy are passed), at most
    ``max_points`` continuation points per seed. Raises
    :class:`~stridemap.ConvergenceError` naming how far it got when no gait is found.
    ``options`` go to :class:`ReturnMap` (integrator, rtol, ...).
    """
    tr, v, td = check_request(model, forward_speed, touchdown)
    tol = check.positive("tol", tol)
    max_points = check.count("max_points", max_points, minimum=2)
    target = tr.default_section if section is None else check.choice("section", section, tr.sections)
    P = passive_map(model, td, tr.default_section, **options)
    if guess is not None:
        z0 = check.array("guess", guess.z if isinstance(guess, Gait) else guess, ndim=1)
        if target != tr.default_section and z0.shape != (P.dim,):
            P_t = passive_map(model, td, target, **options)
            z, res = solve_request(P_t, check.vector("guess", z0, P_t.dim), v, td, tol)
            return _describe(P_t, z, res)
        z, res = solve_request(P, check.vector("guess", z0, P.dim), v, td, tol)
    else:
        z, res = _homotopy(model, tr, P, v, td, tol, max_points)
    gait = _describe(P, z, res)
    if target == tr.default_section:
        return gait
    P_t = passive_map(model, td, target, **options)
    z, res = solve_request(P_t, tr.to_section(gait, target), v, td, tol)
    return _describe(P_t, z, res)


def _seed_distance(model, tr, v, td):
    """Distance of a seed from the request: speed in 0.1 m/s, gait parameters in
    0.02 rad, model parameters in 5% units."""
    params = np.asarray(model.parameter_values)

    def distance(seed):
        q = np.asarray(seed.parameters)
        return (abs(seed.speed - v) / 0.1 + np.sum(np.abs(np.asarray(seed.gait_parameters) - td)) / 0.02
                + np.sum(_relative_change(q, params)) / 0.05)
    return distance


def _relative_change(a, b):
    """|b - a| relative to the larger of |a| and |b| (0 where both are 0)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    d = np.maximum(np.abs(a), np.abs(b))
    return np.divide(np.abs(b - a), d, out=np.zeros_like(d), where=d > 0)


def _homotopy(model, tr, P, v, td, tol, max_points):
    """Pseudo-arclength continuation in the homotopy parameter s from the nearest seed
    (s = 0) to the request (s = 1); the next seeds are tried if it fails."""
    if not tr.seeds:
        raise _core.ConvergenceError(f"find_gait: {model.name} has no built-in seed gaits; pass guess=")
    seeds = sorted(tr.seeds, key=_seed_distance(model, tr, v, td))
    reports = []
    # The path from a seed may have to leave in the direction of decreasing s first:
    # the bounding family of the 1.2 m/s seed in gamma_p ends (touchdown pitch 0-)
    # above the seed and folds back below it (near 0.2506 rad) onto the high-pitch
    # branch that carries the gaits at larger gamma_p.
    for seed in seeds[:2]:
        for direction in (1, -1):
            try:
                return _homotopy_from(tr, P, seed, v, td, tol, max_points, direction)
            except _core.ConvergenceError as err:
                reports.append(str(err))
    raise _core.ConvergenceError(
        f"no gait found near the request (forward_speed={v}, touchdown={td}): " + "; ".join(reports)
        + "; pass guess=")


def _homotopy_from(tr, P, seed, v, td, tol, max_points, direction):
    n, names = P.dim, P.alpha_names
    nphys = len(P.model.parameter_names)
    a_goal = P.alpha
    a_seed = a_goal.copy()
    a_seed[:nphys] = seed.parameters
    coords = {}
    for name, s_val, g_val in zip(tr.gait_parameters, seed.gait_parameters, td):
        if name in P.coordinates:
            coords[P.coordinates.index(name)] = (s_val, np.array([g_val - s_val]))
        else:
            a_seed[names.index(name)] = s_val
    # Scale of s: the size of the change in speed (m/s), angles (rad) and model
    # parameters (relative), so that a unit step is comparable in every direction.
    length = max(abs(v - seed.speed), np.max(np.abs(np.subtract(td, seed.gait_parameters))),
                 np.max(_relative_change(a_seed[:nphys], a_goal[:nphys])), 1e-3)
    scale = np.concatenate([np.ones(n), [1.0 / length]])
    eq = _arclength.GaitEquations(P, tr, alpha0=a_seed, D=(a_goal - a_seed)[:, None],
                                  speed=(seed.speed, np.array([v - seed.speed])), coordinates=coords,
                                  scale=scale)
    where = (f"from the seed gait (xd={seed.speed}, touchdown={seed.gait_parameters}), "
             f"leaving towards {'increasing' if direction > 0 else 'decreasing'} s,")
    path_tol = max(tol, 1e-7)
    e_s = np.zeros(n + 1)
    e_s[n] = 1.0
    u0 = np.concatenate([np.asarray(seed.z, dtype=float), [0.0]])
    u, r, J, _ = _arclength.correct(eq, u0, e_s, u0, path_tol, 20)
    if u is None:
        raise _core.ConvergenceError(f"the seed gait {where} is not a fixed point ({r})")
    t = _arclength.tangent(J, scale)
    if t[n] * direction < 0:
        t = -t
    h, h_min, h_max = min(0.02, length), 1e-5, 0.05
    h = max(h, h_min)
    points, why = 0, f"max_points = {max_points} reached"
    while points < max_points:
        points += 1
        u_pred = u + h * scale * t
        if u_pred[n] >= 1.0 and u[n] < 1.0:
            # land on s = 1: interpolate along the tangent, then correct at s = 1
            target = u + (1.0 - u[n]) / (scale[n] * t[n]) * scale * t if t[n] > 0 else u_pred
            target[n] = 1.0
            u1, r1, _, _ = _arclength.correct(eq, target, e_s, target, tol, 20)
            if u1 is not None:
                return u1[:n], r1
        u1, r1, J1, iterations = _arclength.correct(eq, u_pred, t, u_pred, path_tol, 8)
        if u1 is None:
            h /= 2.0
            if h < h_min:
                why = f"corrector failed at the minimum step: {r1}"
                break
            continue
        t = _arclength.tangent(J1, scale, t)
        u = u1
        if abs(u[n]) > 10.0:
            why = "the path left |s| <= 10"
            break
        h = min(1.5 * h, h_max) if iterations <= 3 else h
    raise _core.ConvergenceError(
        f"pseudo-arclength continuation {where} stopped at s = {u[n]:.3f} (s = 1 is the request; "
        f"forward_speed={eq.forward_speed(u[:n]):.6g}) after {points} points ({why})")
