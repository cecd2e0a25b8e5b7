"""``sweep.gaits``: the gaits of a model over a grid of requests (forward speed, touchdown
angles, physical parameters), continued from point to point along each chunk, with a
global search where continuation loses the gait."""
import inspect

import numpy as np

from .. import _core
from .._util import engine
from .._util import validate as check
from ..gaits.gait import fixed_point, passive_map
from ..gaits.gait_class import accepted_classes, format_class
from ..gaits.search import _find_gait, find_gait, find_gaits
from ..maps.return_map import ReturnMap
from ..maps.stability import closed_loop_nontrivial
from ..maps.traits import traits_of
from .common import CLASS_WIDTH, dataset, default_chunks, message_of, status_of

__all__ = ["gaits"]


def _model_factory(model):
    """(class, base parameters) of a model class or instance."""
    if isinstance(model, type) and issubclass(model, _core.HybridSystem):
        return model, {}
    if isinstance(model, _core.HybridSystem):
        return type(model), dict(zip(model.parameter_names, model.parameter_values))
    raise TypeError(f"model: expected a stridemap model class (e.g. sm.models.Bounding), got {model!r}")


class _GaitKernel:
    """The gaits at every point of a chunk, each from its predecessors' (warm start: the
    secant through the last two gaits of its branch along the grid line, or the last gait).

    ``branches="one"``: one gait per point; where the warm start fails or reaches a gait of
    a class that ``phases`` does not accept, and at the first point, :func:`find_gait` with
    its search. ``branches="all"``: every gait :func:`find_gaits` finds at the chunk's first
    point is a branch, continued along the chunk; a global search every ``search_every``
    points (and wherever a branch is lost) starts new branches for the gaits that no branch
    reached, up to ``max_branches``."""

    def __init__(self, model, policy, section, extra, options, request, phases="nominal", branches="one",
                 max_branches=4, search_every=1):
        self.cls, self.base = _model_factory(model)
        self.instance = model if isinstance(model, _core.HybridSystem) else None
        self.request = tuple(request)   # forward_speed and the gait parameters: not model parameters
        self.policy, self.section, self.extra, self.options = policy, section, extra, options
        self.phases, self.branches = phases, branches
        self.max_branches, self.search_every = max_branches, search_every

    def model_at(self, params):
        """The model at a point: the instance given where no model parameter is swept,
        else the class with the swept parameters over the base ones (the constructor's
        defaults for anything else, e.g. the Minitaur's leg and terrain)."""
        if not params and self.instance is not None:
            return self.instance
        return self.cls(**{**self.base, **params})

    def _at(self, points, i):
        p = {k: float(v[i]) for k, v in points.items()}
        model = self.model_at({k: v for k, v in p.items() if k not in self.request})
        tr = traits_of(model)
        return p, model, tr, tuple(p[name] for name in tr.gait_parameters)

    def _continued(self, model, p, td, last):
        """The gait at ``p`` from the warm start of ``last``, or None."""
        try:
            return find_gait(model, p["forward_speed"], td, guess=_predict(last, p), section=self.section,
                             phases=self.phases, **self.options)
        except (_core.StrideError, _core.ConvergenceError):
            return None

    def __call__(self, points, n):
        if self.branches == "all":
            return self._all_branches(points, n)
        rows, status, message = [], np.zeros(n, np.int64), [""] * n
        previous, last = None, []   # the last gait; the last two (point, z) for the predictor
        for i in range(n):
            try:
                p, model, tr, td = self._at(points, i)
                g = None
                if previous is not None and type(previous.model) is type(model):
                    g = self._continued(model, p, td, last)
                if g is None:
                    opts = dict(self.options)
                    opts.setdefault("max_points", 400)
                    g = _find_gait(model, p["forward_speed"], td, guess=None, section=self.section,
                                   phases=self.phases, search=True, warn=False, **opts)
                previous = g
                last = [*last[-1:], (p, np.array(g.z))]
                rows.append(self._row(g, tr))
            except (KeyboardInterrupt, SystemExit):
                raise
            except Exception as err:  # a failing point is recorded, never fatal
                rows.append(None)
                status[i], message[i] = status_of(err), message_of(err)
        return engine.stack(rows, status), status, message

    def _search(self, model, tr, p, td):
        """Every gait of the accepted classes at ``p`` (:func:`find_gaits`, on the sweep's
        map options) on the sweep's section, and the search."""
        opts = {k: v for k, v in self.options.items() if k in _MAP_OPTIONS}
        tol = self.options["tol"]
        opts.setdefault("rtol", 1e-10)
        opts.setdefault("atol", 1e-10)
        found = find_gaits(model, p["forward_speed"], td, phases=self.phases, tol=tol, progress=False, **opts)
        gaits = []
        for g in found.gaits:
            if self.section != tr.default_section:
                g = find_gait(model, p["forward_speed"], td, guess=g.z, section=self.section, phases=self.phases,
                              **self.options)
            gaits.append(g)
        return gaits, found

    def _all_branches(self, points, n):
        B = self.max_branches
        rows = [[None] * B for _ in range(n)]
        bstatus = np.full((n, B), 8, np.int64)
        status, message = np.zeros(n, np.int64), [""] * n
        live = {}      # slot -> the last two (point, z) of the branch
        used = 0       # slots started so far in this chunk (a slot is never reused)
        for i in range(n):
            notes = []
            try:
                p, model, tr, td = self._at(points, i)
                here = {}
                for b in sorted(live):
                    g = self._continued(model, p, td, live[b])
                    same = g is not None and any(_same_gait(g, h) for h in here.values())
                    if g is None or same:
                        bstatus[i, b] = 5
                        notes.append(f"branch {b}: " + ("merged into another branch" if same else
                                                        "the continuation from the previous point failed"))
                        del live[b]
                        continue
                    here[b] = g
                    live[b] = [*live[b][-1:], (p, np.array(g.z))]
                lost = any(bstatus[i, b] == 5 for b in range(B))
                searched = None
                if i == 0 or not live or lost or (self.search_every and i % self.search_every == 0):
                    gaits, searched = self._search(model, tr, p, td)
                    for g in gaits:
                        if any(_same_gait(g, h) for h in here.values()):
                            continue
                        if used >= B:
                            notes.append(f"more than max_branches = {B} branches: a gait at z = "
                                         f"{np.array2string(np.asarray(g.z), precision=4)} is not kept")
                            continue
                        b, used = used, used + 1
                        here[b] = g
                        live[b] = [(p, np.array(g.z))]
                for b, g in here.items():
                    rows[i][b] = self._row(g, tr)
                    bstatus[i, b] = 0
                if not here:
                    if searched is not None:
                        status[i] = 7 if searched.other_classes else 6
                        notes.append(f"no gait of the accepted classes: {searched!r}")
                    else:
                        status[i] = 5
            except (KeyboardInterrupt, SystemExit):
                raise
            except Exception as err:  # a failing point is recorded, never fatal
                status[i] = status_of(err)
                notes.append(message_of(err))
                live = {}
            message[i] = "; ".join(notes)
        data = engine.stack([_stack_branches(r) for r in rows], status)
        data["branch_status"] = bstatus   # kept at the failed points too (execute's kept)
        return data, status, message

    def _row(self, g, tr):
        row = dict(z=np.array(g.z), eigenvalues=np.asarray(g.eigenvalues, complex),
                   spectral_radius=np.float64(g.nontrivial_spectral_radius), period=np.float64(g.period),
                   energy=np.float64(g.energy),
                   gait_class=np.array(format_class(g.gait_class), dtype=f"<U{CLASS_WIDTH}"))
        if self.policy is not None:
            pol = self.policy(g) if callable(self.policy) and not hasattr(self.policy, "build") else self.policy
            opts = {k: v for k, v in self.options.items() if k in _MAP_OPTIONS}
            P = ReturnMap(g.model, pol, g.return_map.section_name, **opts)
            fix = {tr.forward_speed: g.forward_speed} if tr.forward_speed in P.coordinates else None
            fp = fixed_point(P, g.z, fix=fix, tol=self.options.get("tol", 1e-8))
            _, A = P.jacobian(fp.z)
            w = np.linalg.eigvals(A)
            w = w[np.argsort(-np.abs(w), kind="stable")]
            keep = closed_loop_nontrivial(w, tr.trivial(P.section_name))
            row.update(z=np.array(fp.z), eigenvalues=w.astype(complex),
                       spectral_radius=np.float64(np.max(np.abs(keep)) if len(keep) else 0.0),
                       period=np.float64(P.evaluate(fp.z).period), energy=np.float64(P.energy(fp.z)))
        if self.extra is not None:
            more = self.extra(g)
            if not isinstance(more, dict):
                raise TypeError(f"extra: must return a dict of arrays, got {type(more).__name__}")
            clash = set(more) & set(row)
            if clash:
                raise ValueError(f"extra: names {sorted(clash)} clash with the sweep's variables")
            row.update({k: np.asarray(v) for k, v in more.items()})
        return row


def _stack_branches(rows):
    """The rows of one point's branch slots stacked along a leading branch axis (NaN, or
    "" for strings, in the slots without a gait); None when no slot has one."""
    good = [r for r in rows if r is not None]
    if not good:
        return None
    out = {}
    for name, ref in good[0].items():
        ref = np.asarray(ref)
        fill = "" if ref.dtype.kind in "US" else np.nan
        out[name] = np.stack([np.asarray(r[name]) if r is not None else np.full(ref.shape, fill, dtype=ref.dtype)
                              for r in rows])
    return out


def _same_gait(a, b, distinct=1e-5):
    """Whether two gaits at one point are the same (their section states within ``distinct``)."""
    return np.shape(a.z) == np.shape(b.z) and float(np.linalg.norm(np.subtract(a.z, b.z))) <= distinct


def _predict(last, p):
    """The warm start at point ``p``: the secant through the last two gaits of the chunk
    where they and ``p`` lie on one line of the grid (the same single quantity changing),
    else the last gait."""
    (p1, z1) = last[-1]
    if len(last) == 2:
        p0, z0 = last[0]
        moved = [k for k in p if p0[k] != p1[k]]
        if len(moved) == 1 and all(p[k] == p1[k] for k in p if k != moved[0]):
            k = moved[0]
            return z1 + (z1 - z0) * (p[k] - p1[k]) / (p1[k] - p0[k])
    return z1


_SEARCH_OPTIONS = ("max_points",)
#: ReturnMap's options (its keyword-only arguments).
_MAP_OPTIONS = tuple(p.name for p in inspect.signature(ReturnMap.__init__).parameters.values()
                     if p.kind is inspect.Parameter.KEYWORD_ONLY)


def _gait_options(options):
    """The options of find_gait (ReturnMap's and its own), checked by name and, for
    the search's, by value (the map's are checked by building the map)."""
    for name in options:
        if name not in _MAP_OPTIONS and name not in _SEARCH_OPTIONS:
            raise TypeError(f"gaits: unexpected keyword argument {name!r} (the solver options are "
                            f"{', '.join(_MAP_OPTIONS + _SEARCH_OPTIONS)})")
    if "max_points" in options:
        check.count("max_points", options["max_points"], minimum=2)
    return {k: v for k, v in options.items() if k in _MAP_OPTIONS}


def gaits(model, grid, *, policy=None, section=None, store=None, client=None, chunks=None, progress=None,
          threads=None, extra=None, tol=1e-8, phases="nominal", branches="one", max_branches=4, search_every=1,
          **options):
    """The gait of ``model`` at every point of ``grid``.

    ``model`` is a model class (``sm.models.Bounding``) or an instance (its parameters
    the defaults of the swept ones). ``grid`` holds 1-D arrays of model parameters
    (``"stiffness"``, ``"inertia"``, ...), ``"forward_speed"`` (m/s) and the gait
    parameters of the model's traits (``"touchdown_anterior"``, ``"touchdown_posterior"``
    for the bounding model; ``"touchdown"`` for a model with one, the SLIP); the
    forward speed and the gait parameters are required.

    Passive gaits by :func:`~stridemap.find_gait` (``tol`` and ``options`` such as
    ``integrator=``, ``rtol=`` go to it), each point warm-started from the previous one of
    its chunk, of the gait classes ``phases`` accepts (:mod:`stridemap.gaits.gait_class`; default:
    the model's nominal gait; ``None``: any). With ``policy`` -- a stride policy, or a
    function ``policy(gait)`` returning one (``lambda g: sm.policies.SymmetricTouchdown(g,
    c=0.3)``) -- the closed-loop fixed point from the passive gait at the same speed.
    ``extra(gait)`` may return a dict of more per-point quantities (of the passive gait).

    ``branches="one"``: one gait per point (where the warm start fails, or reaches a gait of
    another class, :func:`~stridemap.find_gait` with its search; at a request with several
    gaits, the one its continuation reaches). ``branches="all"``: every gait, along a
    dimension ``branch`` of ``max_branches`` slots: the gaits that :func:`~stridemap.find_gaits`
    finds at a chunk's first point are its branches, each continued along the chunk by its
    warm starts; a global search every ``search_every`` points of a chunk (1: at every point,
    the default; 0: only at the first point and where a branch is lost) starts a new branch
    for every gait that no branch reached. A branch's slot keeps its gait along the chunk
    (the slots of different chunks are not related); ``branch_status`` tells, per point and
    slot, 0 (a gait), 5 (this branch's continuation was lost here, or merged into another),
    8 (slot not in use).

    Variables: ``z`` (dimension ``coordinate``, the section coordinates), ``eigenvalues``
    (complex, dimension ``mode``, by decreasing modulus), ``spectral_radius`` (of the
    non-trivial eigenvalues: the traits' trivial ones removed; for a closed loop the
    eigenvalues within 1e-6 of 1, its neutral directions, as in :func:`~stridemap.studies.bounding.root_locus`),
    ``period`` (s), ``energy`` (J), ``gait_class`` (the gait's phase cycle, " > "-joined),
    ``status`` (:data:`STATUS`: 6 tells "no gait of the accepted classes here, a global
    search made" from 5 "the continuation lost the branch"), ``message`` (for 6 and 7, what
    the search tried).

    Parameters
    ----------
    model : stridemap model class or instance
        The model.
    grid : dict of array_like
        ``forward_speed`` (m/s), the gait parameters (rad) and any model parameters (SI).
    policy : policy or callable, optional
        A stride policy, or ``policy(gait)`` returning one: closed-loop fixed points.
    section : str, optional
        The section; default the model's.
    store, client, chunks, threads
        As for :func:`run`.
    progress : bool or None, optional
        A bar of the grid points done, updated as each chunk completes (on Dask too);
        None shows it in a terminal or a notebook only (docs/progress.md).
    extra : callable, optional
        ``extra(gait) -> dict`` of more quantities per point.
    tol : float
        Fixed-point tolerance (section units).
    phases : "nominal", None or sequence
        The accepted gait classes.
    branches : {"one", "all"}
        One gait per point, or every gait along ``branch``.
    max_branches, search_every : int
        Branch slots, and points between global searches.
    **options
        Options of :func:`~stridemap.find_gait` and the map.

    Returns
    -------
    xarray.Dataset
        The variables above, with ``status`` and ``message`` per point.

    Raises
    ------
    TypeError, ValueError
        A bad argument, naming it, before any point runs.
    """
    cls, base = _model_factory(model)
    m0 = cls(**base)
    tr = traits_of(m0)
    section = tr.default_section if section is None else check.choice("section", section, tr.sections)
    gp = list(tr.gait_parameters)
    known = [*m0.parameter_names, "forward_speed", *gp, *(["touchdown"] if len(gp) == 1 else [])]
    grid = engine.check_grid(grid, known)
    if len(gp) == 1 and "touchdown" in grid:
        if gp[0] in grid:
            raise ValueError(f"grid: give either 'touchdown' or {gp[0]!r}, not both")
        grid = {(gp[0] if k == "touchdown" else k): v for k, v in grid.items()}
        alias = {gp[0]: "touchdown"}
    else:
        alias = {}
    missing = [name for name in ["forward_speed", *gp] if name not in grid]
    if missing:
        raise ValueError(f"grid: missing {', '.join(map(repr, missing))} (the gait request needs the forward "
                         "speed and every gait parameter; a 1-element array fixes one)")
    if policy is not None and not callable(policy) and not hasattr(policy, "build"):
        raise TypeError(f"policy: expected a stride policy or a function gait -> policy, got {policy!r}")
    if extra is not None and not callable(extra):
        raise TypeError(f"extra: expected a function gait -> dict, got {type(extra).__name__}")
    tol = check.positive("tol", tol)
    accepted_classes(m0, phases)   # checks the phase names
    check.choice("branches", branches, ("one", "all"))
    max_branches = check.count("max_branches", max_branches)
    search_every = check.count("search_every", search_every, minimum=0)
    map_options = _gait_options(options)
    store, chunks, progress, threads = engine.check_engine(store=store, client=client, chunks=chunks,
                                                           progress=progress, threads=threads)
    # the map of the first point with the solver's options: a bad option is refused here,
    # before any point runs, and the map names the section's coordinates
    P0 = passive_map(m0, [grid[name][0] for name in gp], section, **map_options)
    options = dict(options, tol=tol)
    chunks = default_chunks(grid) if chunks is None else chunks
    kernel = _GaitKernel(model, policy, section, extra, options, ("forward_speed", *gp), phases, branches,
                         max_branches, search_every)
    lead = (max_branches,) if branches == "all" else ()
    declared = dict(z=("float64", (*lead, P0.dim)), eigenvalues=("complex128", (*lead, P0.dim)),
                    spectral_radius=("float64", lead), period=("float64", lead), energy=("float64", lead),
                    gait_class=("str", lead))
    b = ["branch"] if branches == "all" else []
    dims = dict(z=[*b, "coordinate"], eigenvalues=[*b, "mode"])
    if branches == "all":
        declared["branch_status"] = ("int64", lead)
        dims.update({name: list(b) for name in ("spectral_radius", "period", "energy", "gait_class", "branch_status")})
    layout = dict(dims=dims,
                  coords=dict(coordinate=["coordinate", list(P0.coordinates)]),
                  attrs=dict(model=cls.__name__, section=section, chunks=chunks,
                             sweep=engine.describe("gaits", grid, chunks), policy=_describe_policy(policy),
                             spectral_radius="of the non-trivial eigenvalues", branches=branches),
                  rename=alias,
                  units={name: unit for name, unit in m0.parameter_units().items() if unit})
    parts = {"model": cls.__module__ + "." + cls.__qualname__, "model parameters": base, "policy": policy,
             "section": section, "extra": extra, "solver options": sorted(options.items()),
             "phases": repr(phases), "branches": (branches, max_branches, search_every)}
    data, status, message = engine.execute(kernel, grid, chunks=chunks, store=store, client=client,
                                           progress=progress, threads=threads, kind="gaits", parts=parts,
                                           desc="gaits", what="gaits", declared=declared, layout=layout,
                                           kept=("branch_status",) if branches == "all" else ())
    return dataset(grid, data, status, message, layout)


def _describe_policy(policy):
    """The policy for the attributes: its repr, or a function's qualified name (a repr
    with an address would differ between equal runs)."""
    if policy is None:
        return "passive"
    if hasattr(policy, "build"):
        return repr(policy)
    return f"{getattr(policy, '__module__', '')}.{getattr(policy, '__qualname__', type(policy).__name__)}"
