"""Periodic gaits: fixed points of return maps.

:func:`fixed_point` is the general solver (Gauss-Newton with Levenberg-Marquardt
damping on the exact Jacobians, or NLopt SLSQP under bounds). :func:`find_gait`
finds the passive gait of a model at a requested forward speed and touchdown
angles, by continuation from a built-in seed gait when no guess is given.
"""
from dataclasses import dataclass, field

import numpy as np

from . import _core
from . import _validate as check
from .policies import FixedTouchdown
from .return_map import ReturnMap
from .stability import stability

__all__ = ["Gait", "find_gait", "fixed_point", "FixedPoint"]

#: Built-in seed gaits, refined by Newton at every use (continuation starts from the
#: nearest). Bounding (Table I): passive fixed points with gamma_a = 0.20 and pitch
#: theta = -0.023 rad at anterior touchdown, gamma_p solved for, found with this
#: library from a fixed point located on the independent scipy implementation
#: (tests/reference); and one low-pitch gait (gamma_a = 0.165, theta = -0.0063 rad)
#: reached from the 1.2 m/s seed by pseudo-arclength continuation in gamma_a
#: (:func:`stridemap.continuation.continue_family`), where the symmetric policy
#: (32)-(33) stabilises, and its neighbour at 1.24 m/s, gamma_a = 0.172, where the
#: combined controller of section IV-B rejects the 0.08 m/s disturbance (notebook 01). Rows: (xd, gamma_a, gamma_p, z). SLIP
#: (defaults): apex height 1 m, gamma = 0.3, xd from the scipy implementation.
_BOUNDING_SEEDS = (
    (0.9, 0.20, 0.17430135864948643, (0.3229089450552478, -0.023, 0.9, -0.09507088207167336, -2.373281863073845)),
    (1.0, 0.20, 0.20631700925641652, (0.32290894497887995, -0.023, 1.0, -0.07532334062631292, -2.9954858354743408)),
    (1.1, 0.20, 0.23488617850156576, (0.3229089449780193, -0.023, 1.1, -0.06007401485924972, -3.7558668338077683)),
    (1.2, 0.20, 0.26002687687946846, (0.3229089450775241, -0.023, 1.2, -0.04815599393093451, -4.685398080863915)),
    (1.3, 0.20, 0.2796448023480489, (0.32290894496767103, -0.023, 1.3, -0.0384772598132482, -5.8639830646345)),
    (1.35, 0.20, 0.2842506004731097, (0.32290894504565487, -0.023, 1.35, -0.03391507223124146, -6.65279434023752)),
    (1.2, 0.165, 0.26, (0.3203568696697252, -0.006317943673201115, 1.2, -0.008450241351349754, -7.334586685190416)),
    (1.24, 0.172, 0.26, (0.32082668100506423, -0.009394086578502239, 1.24, -0.012165292353225434, -7.57532049600108)),
)
_SEEDS = {
    "Bounding": [dict(parameters=(20.865, 1.39, 0.276, 0.323, 7040.0, 9.81), speed=v,
                      touchdown=(ga, gp), z=z) for v, ga, gp, z in _BOUNDING_SEEDS],
    "SLIP": [dict(parameters=(80.0, 20000.0, 1.0, 9.81), speed=2.9907541507601008,
                  touchdown=(0.30,), z=(1.0, 2.9907541507601008))],
}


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
    touchdown: tuple              #: touchdown angles (anterior, posterior) or (gamma,), rad
    liftoff: tuple                #: liftoff angles, same order, rad
    forward_speed: float          #: xd at the section, m/s
    period: float                 #: stride period, s
    energy: float                 #: total energy, J
    jacobian: np.ndarray          #: DP at the fixed point
    eigenvalues: np.ndarray       #: of DP, by decreasing modulus
    spectral_radius: float
    abs_det: float                #: |det DP|
    phases: list                  #: phase sequence of the stride
    events: list                  #: events of the stride
    stance_sweep: tuple = ()      #: bounding: change of each leg's angle relative to the torso in stance, rad
    symmetry_residual: float = float("nan")  #: bounding: max |G z_plo - z| (seed 003, eq. 16)
    residual: float = float("nan")           #: max |P(z) - z| at the solution

    def __repr__(self):
        ev = ", ".join(f"{e:.4g}" for e in self.eigenvalues)
        return (f"Gait({self.model.name}, xd={self.forward_speed:.4g} m/s, touchdown={tuple(round(a, 5) for a in self.touchdown)}, "
                f"period={self.period:.4g} s, eigenvalues=[{ev}])")


def _describe(P, z, residual):
    model = P.model
    z1, A = P.jacobian(z)
    st = P.evaluate(z)
    s = stability(A)
    pol = P.policy
    common = dict(model=model, return_map=P, z=np.array(z), period=st.period, energy=P.energy(z),
                  jacobian=A, eigenvalues=s.eigenvalues, spectral_radius=s.spectral_radius,
                  abs_det=s.abs_determinant, phases=st.phases, events=st.events, residual=residual)
    if model.name == "SLIP":
        lo = [e for e in st.events if e["guard"] == "liftoff"][0]
        x, p = lo["x"], lo["p"]
        gamma_lo = float(np.arctan2(p[model.internal_index("toe_x")] - x[0], x[1]))
        return Gait(touchdown=(pol.angle,), liftoff=(gamma_lo,), forward_speed=float(z[1]), **common)
    ev = {e["guard"]: e for e in st.events}
    if "liftoff_anterior" not in ev or "liftoff_posterior" not in ev:
        raise _core.ConvergenceError(f"the gait's stride has no liftoff of both legs (phases {st.phases})")
    lo_a, lo_p = ev["liftoff_anterior"], ev["liftoff_posterior"]
    ga_lo = _core.Bounding.leg_angle("anterior", lo_a["x"], lo_a["p"])
    gp_lo = _core.Bounding.leg_angle("posterior", lo_p["x"], lo_p["p"])
    ga_td, gp_td = pol.anterior, pol.posterior
    td_p = ev.get("touchdown_posterior")
    theta_td_a = z[1] if P.section_name == "anterior_touchdown" else np.nan
    theta_td_p = td_p["x"][2] if td_p is not None else np.nan
    sweep = ((ga_lo - lo_a["x"][2]) - (ga_td - theta_td_a), (gp_lo - lo_p["x"][2]) - (gp_td - theta_td_p))
    sym = np.nan
    if P.section_name == "anterior_touchdown":
        G = np.array([1.0, -1.0, 1.0, -1.0, 1.0])
        sym = float(np.max(np.abs(G * lo_p["x"][1:] - z)))
    speed = float(z[2])
    return Gait(touchdown=(ga_td, gp_td), liftoff=(ga_lo, gp_lo), forward_speed=speed,
                stance_sweep=sweep, symmetry_residual=sym, **common)


def _map_for(model, touchdown, section, options):
    if model.name == "SLIP":
        pol = FixedTouchdown(angle=touchdown[0])
    else:
        pol = FixedTouchdown(anterior=touchdown[0], posterior=touchdown[1])
    return ReturnMap(model, pol, section, **options)


def find_gait(model, forward_speed, touchdown, *, guess=None, section=None, tol=1e-8, **options):
    """The passive gait of ``model`` with forward speed ``forward_speed`` (m/s) and fixed
    touchdown angles ``touchdown`` (rad; ``(anterior, posterior)`` for the bounding model,
    a number for the SLIP).

    Passive gaits form a family in (z, touchdown angles) with one fixed-point equation
    redundant by energy conservation; fixing the speed isolates a gait. Without
    ``guess`` (a section state or a :class:`Gait`), the gait is reached by continuation
    from a built-in seed gait in speed, angles and model parameters. Raises
    :class:`~stridemap.ConvergenceError` when no gait is found near the request.
    ``options`` go to :class:`ReturnMap` (integrator, rtol, ...).
    """
    if not isinstance(model, _core.HybridSystem):
        raise TypeError(f"model: expected a stridemap model, got {type(model).__name__}")
    if model.name not in _SEEDS:
        raise TypeError(f"model: find_gait does not support {model.name}")
    nt = 1 if model.name == "SLIP" else 2
    td = check.vector("touchdown", np.atleast_1d(touchdown) if np.ndim(touchdown) == 0 else touchdown, nt)
    if np.any(np.abs(td) >= np.pi / 2):
        raise ValueError(f"touchdown: angles must be within (-pi/2, pi/2), got {td}")
    v = check.finite("forward_speed", forward_speed)
    tol = check.positive("tol", tol)
    sections = ["apex"] if model.name == "SLIP" else ["anterior_touchdown", "apex"]
    if section is not None:
        check.choice("section", section, sections)
    seed = _nearest_seed(model, v, td)
    speed_index = 1 if model.name == "SLIP" else 2
    target_section = section or ("apex" if model.name == "SLIP" else "anterior_touchdown")
    base_section = "apex" if model.name == "SLIP" else "anterior_touchdown"
    P = _map_for(model, td, base_section, options)
    fix = {P.coordinates[speed_index]: v}

    if guess is not None:
        z0 = check.array("guess", guess.z if isinstance(guess, Gait) else guess, ndim=1)
        if target_section != base_section and z0.shape != (P.dim,):
            P_t = _map_for(model, td, target_section, options)
            fp = fixed_point(P_t, z0, fix={P_t.coordinates[2 if model.name != "SLIP" else 1]: v}, tol=tol)
            return _describe(P_t, fp.z, fp.residual)
        fp = fixed_point(P, z0, fix=fix, tol=tol)
    else:
        fp = _continuation(model, P, seed, v, td, speed_index, tol)
    gait = _describe(P, fp.z, fp.residual)
    if target_section == base_section:
        return gait
    return _to_apex(gait, model, td, v, options, tol)


def _nearest_seed(model, v, td):
    """The built-in seed closest to the request (speed in 0.1 m/s, angles in 0.02 rad,
    parameters in 5% units)."""
    params = np.asarray(model.parameter_values)

    def distance(seed):
        return (abs(seed["speed"] - v) / 0.1 + np.sum(np.abs(np.asarray(seed["touchdown"]) - td)) / 0.02
                + np.sum(np.abs(params - seed["parameters"]) / np.abs(seed["parameters"])) / 0.05)
    return min(_SEEDS[model.name], key=distance)


def _continuation(model, P, seed, v, td, speed_index, tol):
    """Natural-parameter continuation from the seed gait to (v, td, model parameters)."""
    a_seed = np.array(P.alpha)
    nphys = len(model.parameter_names)
    a_seed[:nphys] = seed["parameters"]
    a_seed[nphys:] = seed["touchdown"]
    a_goal = np.array(P.alpha)
    v0, z = seed["speed"], np.array(seed["z"], dtype=float)
    s, ds = 0.0, 1.0
    # Step length: at most 0.05 m/s of speed, 0.01 rad of angle, 5% of a parameter.
    scale = max(abs(v - v0) / 0.05, np.max(np.abs(a_goal[nphys:] - a_seed[nphys:])) / 0.01,
                np.max(np.abs(a_goal[:nphys] - a_seed[:nphys]) / np.abs(a_seed[:nphys])) / 0.05, 1.0)
    ds = 1.0 / np.ceil(scale)
    z_prev, s_prev = None, None
    last_error = None
    while s < 1.0:
        s_new = min(1.0, s + ds)
        alpha = a_seed + s_new * (a_goal - a_seed)
        speed = v0 + s_new * (v - v0)
        guess = z if z_prev is None else z + (z - z_prev) * (s_new - s) / (s - s_prev)
        try:
            fp = fixed_point(P, guess, fix={P.coordinates[speed_index]: speed}, alpha=alpha, tol=tol)
        except (_core.ConvergenceError, _core.StrideError, ValueError) as err:
            last_error = err
            ds /= 2.0
            if ds < 1e-4:
                raise _core.ConvergenceError(
                    f"no gait found near the request (forward_speed={v}, touchdown={tuple(float(a) for a in td)}): "
                    f"continuation from the built-in seed gait (xd={v0}, touchdown={seed['touchdown']}) "
                    f"stopped at {s:.3f} of the way ({last_error}); pass guess=") from None
            continue
        z_prev, s_prev, z, s = z, s, fp.z, s_new
        ds = min(2.0 * ds, 1.0 - s) if s < 1.0 else ds
    return fp


def _to_apex(gait, model, td, v, options, tol):
    """Re-expresses a bounding gait on the apex section (top of the flight after both stances)."""
    lo_p = [e for e in gait.events if e["guard"] == "liftoff_posterior"][0]["x"]
    g = dict(zip(model.parameter_names, model.parameter_values))["gravity"]
    y, th, xd, yd, thd = lo_p[1:]
    if yd <= 0:
        raise _core.ConvergenceError("the gait has no flight apex after the posterior stance")
    t = yd / g
    z0 = np.array([y + yd * t - 0.5 * g * t * t, th + thd * t, xd, thd])
    P = _map_for(model, td, "apex", options)
    fp = fixed_point(P, z0, fix={"xd": v}, tol=tol)
    return _describe(P, fp.z, fp.residual)
