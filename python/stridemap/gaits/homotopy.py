"""The gait at a request reached from a built-in seed gait by continuation.

:func:`homotopy` moves the forward speed, the gait parameters and the model's physical
parameters linearly from those of the nearest seed gait of the model's traits (s = 0) to
those of the request (s = 1) and follows the fixed point along s by pseudo-arclength
continuation (:mod:`stridemap._arclength`), so that folds of the homotopy are passed.
:func:`~stridemap.find_gait` starts here; :func:`~stridemap.find_gaits` starts its
search from the gait it reaches.
"""
import numpy as np

from .. import _core
from . import arclength as _arclength

__all__ = ["homotopy"]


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


def homotopy(model, tr, P, v, td, tol, max_points):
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
    length = max(abs(v - seed.speed), np.max(np.abs(np.subtract(td, seed.gait_parameters)), initial=0.0),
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
