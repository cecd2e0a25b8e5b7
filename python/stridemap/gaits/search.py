"""The gaits at a request: :func:`find_gait` (one gait) and :func:`find_gaits` (every
gait that deflated Newton finds from a spread of starting guesses).

A request is a model, a forward speed and gait parameters (touchdown angles). The
equations are ``F(z) = [P(z) - z; speed(z) - v; the gait parameters that are section
coordinates]`` (:mod:`stridemap._arclength`). :func:`find_gait` reaches a gait from the
nearest built-in seed gait by continuation (:mod:`stridemap.gaits.homotopy`) and then makes the
search of :func:`find_gaits` from there, so that it neither gives up where the search
would find a gait nor keeps quiet about the other gaits of the request. The search solves
``F`` by Gauss-Newton from starting guesses spread over the free section coordinates of
the model's traits (for bounding: the touchdown pitch and pitch rate). Both accept only
the gait classes named by ``phases=`` (:mod:`stridemap.gaits.gait_class`; by default the
model's nominal gait).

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
import warnings
from collections import Counter
from dataclasses import dataclass, field, replace

import numpy as np

from .. import _core
from .._util import validate as check
from .._util.progress import check_progress, progress as progress_bar
from .gait import Gait, MultipleGaitsWarning, _describe, _request_equations, check_request, passive_map, solve_request
from .gait_class import accepted_classes, class_accepted, format_class
from .deflation import _deflated_solve, _polish
from .homotopy import homotopy

__all__ = ["find_gait", "find_gaits", "GaitSearch", "NoGaitError"]


class NoGaitError(_core.ConvergenceError):
    """:func:`find_gait` found no gait of the accepted classes at a request. ``search`` is
    the :class:`GaitSearch` it made (``None`` with ``search=False``): its ``other_classes``
    holds the gaits of other classes it found."""

    def __init__(self, message, search=None):
        super().__init__(message)
        self.search = search


@dataclass
class GaitSearch:
    """The result of :func:`find_gaits`: the distinct gaits found and what was tried."""

    gaits: list                    #: distinct :class:`~stridemap.Gait` s of the accepted classes, by non-trivial spectral radius
    attempts: int                  #: deflated Newton solves started: len(gaits) + duplicates + sum(failures)
    converged: int                 #: solves that converged (new gaits, duplicates, and points that are no gait)
    duplicates: int                #: converged to a gait already found (within ``distinct``)
    failures: Counter              #: solves that gave no new gait, by reason (duplicates apart)
    starts: np.ndarray             #: the starting guesses, one row each, in the order tried
    spread: dict                   #: the free coordinates and their ranges
    forward_speed: float
    touchdown: tuple
    notes: list = field(default_factory=list)  #: e.g. why the continuation gave no base gait
    #: distinct gaits found whose class ``phases`` does not accept (deflated all the same)
    other_classes: list = field(default_factory=list)
    #: the accepted gait classes (``None``: any), see :mod:`stridemap.gaits.gait_class`
    classes: object = None

    def __len__(self):
        return len(self.gaits)

    def __iter__(self):
        return iter(self.gaits)

    def __getitem__(self, i):
        return self.gaits[i]

    def __repr__(self):
        fails = ", ".join(f"{k}: {v}" for k, v in self.failures.most_common()) or "none"
        others = ""
        if self.other_classes:
            counts = Counter(format_class(g.gait_class) for g in self.other_classes)
            others = "; not of the accepted classes: " + ", ".join(f"{n} of {c}" for c, n in counts.items())
        return (f"GaitSearch({len(self.gaits)} gaits at xd={self.forward_speed:g} m/s, touchdown={self.touchdown}; "
                f"{self.attempts} attempts from {len(self.starts)} starts, {self.converged} converged, "
                f"{self.duplicates} duplicates; failures: {fails}{others})")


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


def _starts(P, tr, td, guesses, base, template, spread, samples):
    """The starting guesses, made as they are asked for: the rows of ``guesses``, ``base``
    (if not None), then the grid of ``samples`` values per free coordinate of ``spread``
    with the other coordinates from ``template``, completed by the traits."""
    yield from guesses
    if base is not None:
        yield base
    axes = [np.linspace(lo, hi, samples) if samples > 1 else np.array([0.5 * (lo + hi)])
            for lo, hi in spread.values()]
    idx = [P.coordinates.index(name) for name in spread]
    for values in itertools.product(*axes):
        z0 = np.array(template, dtype=float)
        z0[idx] = values
        if tr.complete is not None:
            z0 = tr.complete(P, z0, td)
        yield z0


def _template(P, tr, v, td, base):
    """The coordinates of the grid's starts that the spread does not set: the base gait's,
    else the nearest seed's moved to the request (zeros for a model without seeds)."""
    if base is not None:
        return np.array(base, dtype=float)
    if not tr.seeds:
        return np.zeros(P.dim)
    seed = min(tr.seeds, key=lambda s: abs(s.speed - v) + np.sum(np.abs(np.subtract(s.gait_parameters, td))))
    z = np.array(seed.z, dtype=float)
    if tr.forward_speed in P.coordinates:
        z[P.coordinates.index(tr.forward_speed)] = v
    for name, value in zip(tr.gait_parameters, td):
        if name in P.coordinates:
            z[P.coordinates.index(name)] = value
    return z


def _search(P, tr, v, td, accepted, *, base, guesses, spread, samples, max_attempts, tol, distinct, power, shift,
            max_iterations, notes, progress=False):
    """The deflated search of :func:`find_gaits` on the passive map ``P`` (``progress``:
    a bar of the starting guesses tried)."""
    base = None if base is None else np.array(base, dtype=float)
    guesses = list(guesses)
    starts = _starts(P, tr, td, guesses, base, _template(P, tr, v, td, base), spread, samples)
    n_starts = len(guesses) + (base is not None) + samples ** len(spread)
    eq = _request_equations(P, tr, v, td)
    starts_tried, roots, gaits, others = [], [], [], []
    attempts = converged = duplicates = 0
    failures = Counter()
    with progress_bar(progress, total=n_starts, desc="find_gaits", unit="start") as bar:
        for z0 in starts:
            if attempts >= max_attempts:
                break
            starts_tried.append(np.array(z0, dtype=float))
            attempts, converged, duplicates = _from_start(
                eq, P, z0, roots, gaits, others, failures, accepted, attempts, converged, duplicates,
                max_attempts=max_attempts, power=power, shift=shift, tol=tol, max_iterations=max_iterations,
                distinct=distinct)
            bar.update(1)
            bar.set_postfix_str(f"{len(gaits)} gaits, {attempts} solves")
    gaits.sort(key=_order)
    others.sort(key=_order)
    return GaitSearch(gaits=gaits, attempts=attempts, converged=converged, duplicates=duplicates,
                      failures=failures, starts=np.array(starts_tried).reshape(-1, P.dim), spread=spread,
                      forward_speed=v, touchdown=td, notes=notes, other_classes=others, classes=accepted)


def _from_start(eq, P, z0, roots, gaits, others, failures, accepted, attempts, converged, duplicates, *,
                max_attempts, power, shift, tol, max_iterations, distinct):
    """The deflated solves from one start, until one fails or gives a known gait: the
    new gaits appended to ``gaits`` / ``others`` (and ``roots``), the failures counted;
    returns (attempts, converged, duplicates)."""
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
        (gaits if class_accepted(gait.gait_class, accepted) else others).append(replace(gait, found_by="search"))
    return attempts, converged, duplicates


def _order(gait):
    """Most stable first (non-trivial spectral radius), then by section state."""
    return gait.nontrivial_spectral_radius, tuple(gait.z)


def _search_options(samples, max_attempts, tol, distinct, power, shift, max_iterations):
    return dict(samples=check.count("samples", samples), max_attempts=check.count("max_attempts", max_attempts),
                tol=check.positive("tol", tol), distinct=check.positive("distinct", distinct),
                power=check.number("power", power, minimum=1.0), shift=check.nonnegative("shift", shift),
                max_iterations=check.count("max_iterations", max_iterations))


def find_gaits(model, forward_speed, touchdown, *, phases="nominal", spread=None, samples=7, guesses=(),
               max_attempts=200, tol=1e-9, distinct=1e-5, power=2.0, shift=1.0, max_iterations=30, rtol=1e-12,
               atol=1e-12, progress=None, **options):
    """Every distinct passive gait of ``model`` that deflated Newton finds at forward
    speed ``forward_speed`` (m/s) and gait parameters ``touchdown`` (as for
    :func:`find_gait`), of the gait classes ``phases`` accepts (:mod:`stridemap.gaits.gait_class`;
    default: the model's nominal gait). Returns a :class:`GaitSearch`; the gaits of other
    classes found on the way are in its ``other_classes``.

    Starting guesses: the rows of ``guesses`` (section states), the gait the continuation
    of :func:`find_gait` reaches (if any), then a grid of ``samples`` values per free
    section coordinate over ``spread`` (a dict ``{coordinate: (lo, hi)}``, default
    ``model.traits.free_coordinates``: for the bounding model the touchdown pitch theta in
    (-0.3, 0.3) rad and pitch rate thetad in (-12, 12) rad/s), the other coordinates from
    the base gait or the nearest seed and made consistent with the section by the traits'
    ``complete``; the guesses are made as they are tried. At most ``max_attempts``
    deflated solves of at most ``max_iterations`` Gauss-Newton steps each; deflation with
    ``power`` p and ``shift`` (module docstring). A gait is converged at
    ``max |P(z) - z| <= tol``; points closer than ``distinct`` to a kept gait are
    duplicates. The gaits are sorted by their non-trivial spectral radius
    (``Gait.nontrivial_spectral_radius``), most stable first, then by ``z``. The map
    integrates at ``rtol``/``atol``; ``options`` go to :class:`~stridemap.ReturnMap`.

    Parameters
    ----------
    model, forward_speed, touchdown, phases
        As for :func:`find_gait` (speed in m/s, gait parameters in rad).
    spread : dict, optional
        ``{coordinate: (lo, hi)}`` of the grid of guesses (units of the coordinate).
    samples, max_attempts, max_iterations : int
        Grid values per free coordinate, deflated solves, Gauss-Newton steps per solve.
    guesses : array_like, shape (k, dim)
        Extra starting section states, tried first.
    tol, distinct, power, shift, rtol, atol, **options : float
        Convergence (max-norm of P(z) - z) and duplicate distance in section units, the
        deflation's exponent and shift, the map's tolerances and options.
    progress : bool or None, optional
        A bar of the starting guesses tried (after the continuation to the base gait);
        None shows it in a terminal or a notebook only (docs/progress.md).

    Returns
    -------
    GaitSearch
        The gaits (most stable first) with the attempts, starts, duplicates, failures by
        reason and ``other_classes``.
    """
    tr, v, td = check_request(model, forward_speed, touchdown)
    accepted = accepted_classes(model, phases)
    search = _search_options(samples, max_attempts, tol, distinct, power, shift, max_iterations)
    progress = check_progress(progress)
    options = dict(options, rtol=rtol, atol=atol)
    P = passive_map(model, td, tr.default_section, **options)
    spread = _spread(tr, P, spread)
    guesses = check.array("guesses", guesses, (None, P.dim)) if len(guesses) else np.zeros((0, P.dim))
    notes = []
    try:
        base, _ = homotopy(model, tr, P, v, td, search["tol"], 400)
    except _core.ConvergenceError as err:
        notes.append(f"the continuation from the seed gaits found no base gait: {err}")
        base = None
    return _search(P, tr, v, td, accepted, base=base, guesses=guesses, spread=spread, notes=notes, progress=progress,
                   **search)


def find_gait(model, forward_speed, touchdown, *, guess=None, section=None, tol=1e-8, max_points=400,
              phases="nominal", search=True, **options):
    """The passive gait of ``model`` with forward speed ``forward_speed`` (m/s) and gait
    parameters ``touchdown`` (rad; the names are ``model.traits.gait_parameters``:
    ``(anterior, posterior)`` touchdown angles for the bounding model, a number for the
    SLIP, ``(back, front)`` for the pronk, ``(theta_td_p, theta_td_a)`` for the Minitaur),
    of a gait class that ``phases`` accepts (:mod:`stridemap.gaits.gait_class`; default: the
    model's nominal gait, e.g. the bound of seed 003 without double stance).

    Passive gaits form a family in (z, gait parameters) with one fixed-point equation
    redundant by energy conservation; fixing the speed isolates a gait. Without
    ``guess`` (a section state or a :class:`Gait`), the gait is reached from the nearest
    built-in seed gait (traits: ``seeds``) by pseudo-arclength continuation of the
    homotopy that moves speed, gait parameters and model parameters linearly from the
    seed's to the request's (so folds of the homotopy are passed), at most
    ``max_points`` continuation points per seed (:mod:`stridemap.gaits.homotopy`). With
    ``search`` (the default), the search of :func:`find_gaits` is then made at the
    request: where the continuation fails or reaches a gait of another class, the most
    stable gait the search finds is returned; where several gaits answer the request,
    the one the continuation reached is returned, ``Gait.alternatives`` counts the
    others and a :class:`~stridemap.gaits.gait.MultipleGaitsWarning` names
    :func:`find_gaits`. ``search=False`` (continuation only, ``alternatives = None``)
    is quicker. With ``guess``, the gait nearest the guess is returned (no search).

    Raises :class:`~stridemap.ConvergenceError` saying what the continuation and the
    search found when no gait of the accepted classes is found. ``options`` go to
    :class:`ReturnMap` (integrator, rtol, ...).

    Parameters
    ----------
    model, forward_speed, touchdown
        A model with traits (:mod:`stridemap.traits`), the speed (m/s) and the gait
        parameters (rad, named by ``model.traits.gait_parameters``).
    guess : array_like or Gait, optional
        A section state (SI units of the section's coordinates) to start from.
    section, tol, max_points, phases, search, **options
        The section of the gait's map; the fixed-point tolerance (max-norm of P(z) - z,
        section units); continuation points per seed; the accepted gait classes; the
        search of :func:`find_gaits`; options of :class:`ReturnMap`.

    Returns
    -------
    Gait
        The gait, with its map, eigenvalues, period, events and class.

    Raises
    ------
    ConvergenceError
        No gait of the accepted classes (:class:`~stridemap.NoGaitError`).

    Examples
    --------
    >>> import warnings, stridemap as sm
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore", sm.MultipleGaitsWarning)
    ...     g = sm.find_gait(sm.models.Bounding(), forward_speed=1.2, touchdown=(0.165, 0.26))
    >>> round(float(g.forward_speed), 6), g.alternatives
    (1.2, 1)
    """
    return _find_gait(model, forward_speed, touchdown, guess=guess, section=section, tol=tol, max_points=max_points,
                      phases=phases, search=search, warn=True, **options)


def _find_gait(model, forward_speed, touchdown, *, guess, section, tol, max_points, phases, search, warn,
               **options):
    """:func:`find_gait`; ``warn=False`` keeps the :class:`MultipleGaitsWarning` back (the
    sweeps, whose threads must not touch the warning filters)."""
    tr, v, td = check_request(model, forward_speed, touchdown)
    tol = check.positive("tol", tol)
    max_points = check.count("max_points", max_points, minimum=2)
    target = tr.default_section if section is None else check.choice("section", section, tr.sections)
    accepted = accepted_classes(model, phases)
    search = check.flag("search", search)
    P = passive_map(model, td, tr.default_section, **options)
    request = f"forward_speed={v:g}, touchdown={td}"
    if guess is not None:
        z0 = check.array("guess", guess.z if isinstance(guess, Gait) else guess, ndim=1)
        if target != tr.default_section and z0.shape != (P.dim,):
            P_t = passive_map(model, td, target, **options)
            z, res = solve_request(P_t, check.vector("guess", z0, P_t.dim), v, td, tol)
            return _accept(_describe(P_t, z, res), accepted, "guess", request)
        z, res = solve_request(P, check.vector("guess", z0, P.dim), v, td, tol)
        gait = _accept(_describe(P, z, res), accepted, "guess", request)
    else:
        gait, rejected, notes = None, None, []
        try:
            z, res = homotopy(model, tr, P, v, td, tol, max_points)
            gait = replace(_describe(P, z, res), found_by="continuation")
            if not class_accepted(gait.gait_class, accepted):
                notes.append(f"the continuation reached a gait of class {format_class(gait.gait_class)} "
                             f"(z = {np.array2string(gait.z, precision=4)})")
                gait, rejected = None, gait
        except _core.ConvergenceError as err:
            notes.append(str(err))
        if search:
            found = _search(P, tr, v, td, accepted, base=None if gait is None else gait.z, guesses=(),
                            spread=_spread(tr, P, None), notes=notes,
                            **_search_options(7, 200, tol, 1e-5, 2.0, 1.0, 30))
            if rejected is not None and not any(np.linalg.norm(g.z - rejected.z) <= 1e-5
                                                for g in found.other_classes):
                found.other_classes.append(rejected)
            if gait is None and found.gaits:
                gait = found.gaits[0]
            if gait is not None:
                others = [g for g in found.gaits if np.linalg.norm(g.z - gait.z) > 1e-5]
                gait = replace(gait, alternatives=len(others))
                if others and warn:
                    warnings.warn(MultipleGaitsWarning(
                        f"{len(others) + 1} gaits answer find_gait({model.name}, {request}); this one was found by "
                        f"{gait.found_by} (z = {np.array2string(gait.z, precision=4)}, non-trivial spectral radius "
                        f"{gait.nontrivial_spectral_radius:.4g}); sm.find_gaits lists them all"), stacklevel=3)
            else:
                raise NoGaitError(_no_gait_message(request, accepted, notes, found), found)
        elif gait is None:
            raise NoGaitError(_no_gait_message(request, accepted, notes, None))
    if target == tr.default_section:
        return gait
    P_t = passive_map(model, td, target, **options)
    z, res = solve_request(P_t, tr.to_section(gait, target), v, td, tol)
    return replace(_describe(P_t, z, res), found_by=gait.found_by, alternatives=gait.alternatives)


def _accept(gait, accepted, found_by, request):
    if not class_accepted(gait.gait_class, accepted):
        raise _core.ConvergenceError(
            f"find_gait({request}): the gait near the guess is of class {format_class(gait.gait_class)}, which "
            f"phases= does not accept ({_classes_text(accepted)}); pass phases=None to accept any class")
    return replace(gait, found_by=found_by)


def _classes_text(accepted):
    return "any class" if accepted is None else "; ".join(sorted(format_class(c) for c in accepted))


def _no_gait_message(request, accepted, notes, found):
    text = f"no gait of the accepted classes ({_classes_text(accepted)}) at the request ({request}): "
    text += "; ".join(notes) if notes else "the continuation found none"
    if found is None:
        return text + "; no search made (search=False); pass guess= or search=True"
    text += f"; the search made {found.attempts} attempts from {len(found.starts)} starts"
    if found.other_classes:
        text += (f" and found {len(found.other_classes)} gaits of other classes ("
                 + ", ".join(format_class(g.gait_class) for g in found.other_classes)
                 + "): pass phases=None to accept them")
    else:
        text += " and found no gait"
    return text + "; pass guess="
