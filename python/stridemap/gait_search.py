"""Every gait at a request: deflated Newton from a spread of starting guesses.

:func:`find_gaits` looks for all the distinct passive gaits of a model at a forward
speed and gait parameters (touchdown angles), where :func:`~stridemap.find_gait`
returns the one its continuation reaches. The equations are those of
:func:`~stridemap.find_gait`, ``F(z) = [P(z) - z; speed(z) - v; the gait parameters
that are section coordinates]`` (:mod:`stridemap._arclength`), solved by
Gauss-Newton from starting guesses spread over the free section coordinates of the
model's traits (for bounding: the touchdown pitch and pitch rate).

Deflation (Farrell, Birkisson & Funke, "Deflation techniques for finding distinct
solutions of nonlinear partial differential equations", SIAM J. Sci. Comput. 37,
2015): once gaits ``z_1 .. z_k`` are known, Newton's method is applied to
``G(z) = M(z) F(z)`` with the deflation operator

    M(z) = prod_i (1 / ||z - z_i||^p + shift),

which has the same roots as ``F`` except the known ones, where ``G`` stays away from
zero (for ``p >= 1``), so the iteration cannot converge to a known gait again. The
Newton step of ``G`` is the step of ``F`` scaled (the paper's Sherman-Morrison
form): ``dz_G = dz_F / (1 - grad(log M) . dz_F)``. From each starting guess the
search repeats until the deflated iteration fails, then moves to the next guess;
the number of attempts is bounded by ``max_attempts``.

A converged point is polished by undeflated Gauss-Newton, then kept if it is
farther than ``distinct`` (in the norm of ``z``) from every kept gait, and counted as
a duplicate otherwise; the gaits are sorted by their non-trivial spectral radius
(most stable first), then by their section state.
"""
import itertools
from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from . import _core
from . import _validate as check
from .gait import _describe, _request_equations, check_request, find_gait, passive_map

__all__ = ["find_gaits", "GaitSearch"]


@dataclass
class GaitSearch:
    """The result of :func:`find_gaits`: the distinct gaits found and what was tried."""

    gaits: list                    #: distinct :class:`~stridemap.Gait` s, by non-trivial spectral radius
    attempts: int                  #: deflated Newton solves started: len(gaits) + duplicates + sum(failures)
    converged: int                 #: solves that converged (new gaits, duplicates, and points that are no gait)
    duplicates: int                #: converged to a gait already found (within ``distinct``)
    failures: Counter              #: solves that gave no new gait, by reason (duplicates apart)
    starts: np.ndarray             #: the starting guesses, one row each, in the order tried
    spread: dict                   #: the free coordinates and their ranges
    forward_speed: float
    touchdown: tuple
    notes: list = field(default_factory=list)  #: e.g. why find_gait gave no base gait

    def __len__(self):
        return len(self.gaits)

    def __iter__(self):
        return iter(self.gaits)

    def __getitem__(self, i):
        return self.gaits[i]

    def __repr__(self):
        fails = ", ".join(f"{k}: {v}" for k, v in self.failures.most_common()) or "none"
        return (f"GaitSearch({len(self.gaits)} gaits at xd={self.forward_speed:g} m/s, touchdown={self.touchdown}; "
                f"{self.attempts} attempts from {len(self.starts)} starts, {self.converged} converged, "
                f"{self.duplicates} duplicates; failures: {fails})")


def _spread(tr, P, spread):
    if spread is None:
        spread = tr.free_coordinates
    if not isinstance(spread, dict) or not spread:
        raise TypeError(f"spread: expected a dict {{coordinate: (lo, hi)}}, got {spread!r}")
    out = {}
    for name, rng in spread.items():
        check.choice("spread", name, P.coordinates)
        lo, hi = check.vector(f"spread[{name!r}]", rng, 2)
        if not lo <= hi:
            raise ValueError(f"spread[{name!r}]: expected (lo, hi) with lo <= hi, got {rng!r}")
        out[name] = (float(lo), float(hi))
    return out


def _log_deflation_gradient(z, roots, power, shift):
    """grad log M(z) for M = prod (||z - z_i||^-p + shift), and M itself."""
    g = np.zeros_like(z)
    M = 1.0
    for r in roots:
        d = z - r
        nd = float(np.linalg.norm(d))
        if nd == 0.0:
            return None, np.inf
        m = nd ** -power + shift
        M *= m
        g += -power * nd ** (-power - 2) * d / m
    return g, M


def _deflated_solve(eq, z0, roots, *, power, shift, tol, max_iterations):
    """Deflated Gauss-Newton from z0; (z, residual) or (None, reason)."""
    z = np.array(z0, dtype=float)
    try:
        F, J, r = eq.residual(z)
    except (_core.StrideError, ValueError):
        return None, "stride failed at the start"
    for _ in range(max_iterations):
        if not (np.all(np.isfinite(F)) and np.all(np.isfinite(J))):
            return None, "non-finite residual"
        if np.max(np.abs(r)) <= tol and np.max(np.abs(F)) <= tol:
            return z, float(np.max(np.abs(r)))
        dz = np.linalg.lstsq(J, -F, rcond=None)[0]
        g, M = _log_deflation_gradient(z, roots, power, shift)
        if g is not None:
            denom = 1.0 - float(g @ dz)
            if abs(denom) < 1e-12:
                return None, "deflated step undefined"
            dz = dz / denom
        norm = np.linalg.norm(F)
        # backtracking: a step is taken when it decreases ||F|| or the deflated ||M F||
        for _ in range(8):
            zt = z + dz
            try:
                if not eq.in_domain(zt):
                    raise ValueError("left the section")
                Ft, Jt, rt = eq.residual(zt)
            except (_core.StrideError, ValueError):
                dz = dz / 2.0
                continue
            _, Mt = _log_deflation_gradient(zt, roots, power, shift)
            nt = np.linalg.norm(Ft)
            if nt < norm or (np.isfinite(Mt) and nt * Mt < norm * M):
                break
            dz = dz / 2.0
        else:
            return None, "no descent (stride failures or no decrease)"
        z, F, J, r = zt, Ft, Jt, rt
    return None, f"no convergence in {max_iterations} iterations"


def _polish(eq, z, residual, steps=3):
    """Up to ``steps`` undeflated Gauss-Newton steps; the best point and its residual."""
    best = (z, residual)
    for _ in range(steps):
        try:
            F, J, r = eq.residual(z)
            z = z + np.linalg.lstsq(J, -F, rcond=None)[0]
            res = float(np.max(np.abs(eq.residual(z)[2])))
        except (_core.StrideError, ValueError):
            break
        if not res < best[1]:
            break
        best = (z, res)
    return best


def find_gaits(model, forward_speed, touchdown, *, spread=None, samples=7, guesses=(), max_attempts=200, tol=1e-9,
               distinct=1e-5, power=2.0, shift=1.0, max_iterations=30, rtol=1e-12, atol=1e-12, **options):
    """Every distinct passive gait of ``model`` that deflated Newton finds at forward
    speed ``forward_speed`` (m/s) and gait parameters ``touchdown`` (as for
    :func:`~stridemap.find_gait`). Returns a :class:`GaitSearch`.

    Starting guesses: the rows of ``guesses`` (section states), the gait
    :func:`~stridemap.find_gait` reaches (if any), then a
    grid of ``samples`` values per free section coordinate over ``spread`` (a dict
    ``{coordinate: (lo, hi)}``, default ``model.traits.free_coordinates``: for the
    bounding model the touchdown pitch theta in (-0.3, 0.3) rad and pitch rate thetad
    in (-12, 12) rad/s), the other coordinates from the base gait or the nearest seed
    and made consistent with the section by the traits' ``complete``.
    At most ``max_attempts`` deflated solves of at most ``max_iterations`` Gauss-Newton
    steps each; deflation with ``power`` p and ``shift`` (module docstring). A gait is
    converged at ``max |P(z) - z| <= tol``; points closer than ``distinct`` to a kept
    gait are duplicates. The gaits are sorted by their non-trivial spectral radius
    (``Gait.nontrivial_spectral_radius``), most stable first, then by ``z``. The
    map integrates at ``rtol``/``atol``; ``options`` go to :class:`~stridemap.ReturnMap`.
    """
    tr, v, td = check_request(model, forward_speed, touchdown)
    samples = check.count("samples", samples)
    max_attempts = check.count("max_attempts", max_attempts)
    max_iterations = check.count("max_iterations", max_iterations)
    tol = check.positive("tol", tol)
    distinct = check.positive("distinct", distinct)
    power = check.number("power", power, minimum=1.0)
    shift = check.nonnegative("shift", shift)
    options = dict(options, rtol=rtol, atol=atol)
    P = passive_map(model, td, tr.default_section, **options)
    spread = _spread(tr, P, spread)
    guesses = check.array("guesses", guesses, (None, P.dim)) if len(guesses) else np.zeros((0, P.dim))
    eq = _request_equations(P, tr, v, td)
    notes = []
    try:
        base = find_gait(model, v, td, tol=tol, **options).z
        starts = [*guesses, base]
    except _core.ConvergenceError as err:
        notes.append(f"find_gait found no base gait: {err}")
        seed = min(tr.seeds, key=lambda s: abs(s.speed - v) + np.sum(np.abs(np.subtract(s.gait_parameters, td))))
        base = np.array(seed.z, dtype=float)
        if tr.forward_speed in P.coordinates:
            base[P.coordinates.index(tr.forward_speed)] = v
        for name, value in zip(tr.gait_parameters, td):
            if name in P.coordinates:
                base[P.coordinates.index(name)] = value
        starts = list(guesses)
    axes = [np.linspace(lo, hi, samples) if samples > 1 else np.array([0.5 * (lo + hi)])
            for lo, hi in spread.values()]
    idx = [P.coordinates.index(name) for name in spread]
    for values in itertools.product(*axes):
        z0 = base.copy()
        z0[idx] = values
        if tr.complete is not None:
            z0 = tr.complete(P, z0, td)
        starts.append(z0)
    roots, gaits = [], []
    attempts = converged = duplicates = 0
    failures = Counter()
    for z0 in starts:
        while attempts < max_attempts:
            attempts += 1
            z, why = _deflated_solve(eq, z0, roots, power=power, shift=shift, tol=tol,
                                     max_iterations=max_iterations)
            if z is None:
                failures[why] += 1
                break
            converged += 1
            z, why = _polish(eq, z, why)
            if any(np.linalg.norm(z - q) <= distinct for q in roots):
                duplicates += 1
                break
            try:
                gait = _describe(P, z, why)
            except (_core.ConvergenceError, _core.StrideError) as err:
                failures[f"converged to no gait ({err})"] += 1
                roots.append(z)  # deflate it all the same
                continue
            roots.append(z)
            gaits.append(gait)
        if attempts >= max_attempts:
            break
    gaits.sort(key=lambda g: (g.nontrivial_spectral_radius, tuple(g.z)))
    return GaitSearch(gaits=gaits, attempts=attempts, converged=converged, duplicates=duplicates,
                      failures=failures, starts=np.array(starts), spread=spread, forward_speed=v,
                      touchdown=td, notes=notes)
