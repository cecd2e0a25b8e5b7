"""Parameter sweeps at scale: labelled results, Dask beyond one machine, resumable stores.

A sweep evaluates something at every point of a ``grid`` -- a dict of 1-D arrays, one
per swept quantity; the points are the Cartesian product, flattened in C order (the
last axis fastest) -- and returns an :class:`xarray.Dataset` with one dimension and
coordinate per swept quantity (units in ``attrs``), a ``status`` (0: done) and a
``message`` per point, and the quantities asked for.

- :func:`gaits` -- the passive (or closed-loop) gait of a model at every point;
- :func:`run` -- any per-point function returning a dict of arrays;
- ``sm.basin.sampling_estimate(..., client=, store=)`` -- sampled basins, chunked.

The points are cut into chunks of ``chunks`` consecutive points; a chunk is the unit of
work, of warm starts (the points of a chunk are solved in order, each from its
predecessor's solution) and of storage. Engines: in-process, chunks on a thread pool
(the C++ core releases the GIL), or with ``client=`` a :class:`dask.distributed.Client`
(a ``LocalCluster``, or a cluster by address), chunks as tasks, each carrying the
pickled computation, so that the scheduler reruns the chunk of a worker that dies even
when it was the only one. The result depends on ``chunks``, never on the engine.
Ctrl-C stops a sweep on any engine: the chunks not started are cancelled and the running
ones interrupted.

Every argument is checked before any point runs (``TypeError`` or ``ValueError`` naming
it), and so is the size of the result: a grid whose result cannot fit in memory is
refused with the estimate. A result's dtype is promoted over all points (an integer at
one point and a float at another give floats); points that return other names, or a
name with another shape, stop the sweep with a ``ValueError`` naming both points.

With ``store="atlas.zarr"`` the driver writes each chunk into the zarr store as it
completes (its data first, then its flag), so killing the driver loses at most the
chunks in flight; the same call again skips the chunks stored intact and recomputes the
others. A store has one writer at a time (:class:`StoreLockedError` names the writer
holding it; the lock of a killed writer is taken over). The store's attributes hold a
fingerprint of the grid, ``chunks`` and what runs -- a function by its code, the
constants and globals it reads and the helpers of its module it calls; a model, policy
and options by value -- and a store of another sweep is refused (``ValueError`` naming
what differs), never mixed. A damaged store (a chunk file missing or unreadable, an
array gone) is verified on every open: the next run recomputes the damaged chunks
(:class:`StoreRepairWarning` names them) and :func:`open_store` refuses to read them.
Layout and checks: ``stridemap/_sweep_store.py``; docs/sweeps.md.
"""
import inspect
import json
import math

import numpy as np

from . import _core
from . import _validate as check
from . import _sweep_engine as engine
from ._sweep_store import STATUS as _STATUS, StoreLockedError, StoreRepairWarning, read as _read_store
from .gait import fixed_point, passive_map, remove_trivial
from .gait_class import accepted_classes, format_class
from .gait_search import NoGaitError, _find_gait, find_gait, find_gaits
from .return_map import ReturnMap
from .traits import traits_of

__all__ = ["gaits", "run", "open_store", "STATUS", "UNITS", "StoreLockedError", "StoreRepairWarning"]

#: Status codes of a sweep point: 0 ok, 1 no_convergence, 2 stride_failed, 3
#: invalid_parameter, 4 error; for :func:`gaits` also 5 branch_lost (the continuation from
#: the neighbouring point lost the gait, no global search made here), 6 no_gait (a global
#: search at the point, :func:`~stridemap.find_gaits`, found no gait of the accepted
#: classes), 7 other_class (it found gaits of other classes only) and 8 no_branch
#: (``branches="all"``: a branch slot not in use).
STATUS = dict(_STATUS)

#: Width of the gait-class strings of :func:`gaits` (a class is its phase names joined).
CLASS_WIDTH = 256

#: Units of the quantities a sweep knows by name (``attrs["units"]`` of its variables).
UNITS = dict(
    forward_speed="m/s", touchdown="rad", touchdown_angle="rad", touchdown_anterior="rad",
    touchdown_posterior="rad", touchdown_back="rad", touchdown_front="rad", theta_td_p="rad",
    theta_td_a="rad", mass="kg", body_mass="kg", leg_mass="kg", inertia="kg m^2", body_inertia="kg m^2",
    leg_inertia="kg m^2", stiffness="N/m", damping="N s/m", leg_length="m", hip_to_com="m",
    hip_spacing="m", half_hip_spacing="m", leg_com="m", start_x="m", gravity="m/s^2",
    positioning_time="s", period="s", energy="J", spectral_radius="1", eigenvalues="1",
    rho="1", rho_sampled="1")


def _status_of(err):
    """The status code of an exception raised at one point."""
    if isinstance(err, NoGaitError):
        return 7 if err.search is not None and err.search.other_classes else 6
    if isinstance(err, _core.ConvergenceError):
        return 1
    if isinstance(err, _core.StrideError):
        return 2
    if isinstance(err, (ValueError, TypeError)):
        return 3
    return 4


def _message_of(err):
    return f"{type(err).__name__}: {err}"


_check_grid = engine.check_grid
#: The per-point dicts of a chunk as arrays (dtypes promoted; see stridemap._sweep_engine).
_stack = engine.stack


# --- kernels: what a chunk computes --------------------------------------------------------

class _FunctionKernel:
    """``fn(**point)`` at every point of a chunk; an exception is recorded, not raised.
    A value that is not a number, a bool, a string or an array of one of them fails its
    point (``TypeError``)."""

    def __init__(self, fn):
        self.fn = fn

    def __call__(self, points, n):
        out, status, message = [], np.zeros(n, np.int64), [""] * n
        for i in range(n):
            if engine.stop_requested():
                raise KeyboardInterrupt
            try:
                out.append(_result_row(self.fn(**{k: float(v[i]) for k, v in points.items()})))
            except (KeyboardInterrupt, SystemExit):
                raise
            except Exception as err:  # a failing point is recorded, never fatal
                out.append(None)
                status[i], message[i] = _status_of(err), _message_of(err)
        return _stack(out, status), status, message


def _result_row(r):
    """fn's result at one point as a dict of arrays, checked."""
    if not isinstance(r, dict):
        raise TypeError(f"fn: must return a dict of arrays, got {type(r).__name__}")
    row = {}
    for name, v in r.items():
        if not isinstance(name, str):
            raise TypeError(f"fn: result names must be strings, got {name!r} ({type(name).__name__})")
        try:
            a = np.asarray(v)
        except ValueError:   # ragged nested sequences
            a = np.empty(0, object)
        if engine.kind_of(a.dtype) is None:
            raise TypeError(f"fn: returned {name!r} = {check.show(v)}, which is not a number, a bool, a string or "
                            "an array of one of them")
        row[name] = a
    return row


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
                status[i], message[i] = _status_of(err), _message_of(err)
        return _stack(rows, status), status, message

    def _search(self, model, tr, p, td):
        """Every gait of the accepted classes at ``p`` (:func:`find_gaits`, on the sweep's
        map options) on the sweep's section, and the search."""
        opts = {k: v for k, v in self.options.items() if k in _MAP_OPTIONS}
        tol = self.options["tol"]
        opts.setdefault("rtol", 1e-10)
        opts.setdefault("atol", 1e-10)
        found = find_gaits(model, p["forward_speed"], td, phases=self.phases, tol=tol, **opts)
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
                status[i] = _status_of(err)
                notes.append(_message_of(err))
                live = {}
            message[i] = "; ".join(notes)
        data = _stack([_stack_branches(r) for r in rows], status)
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
            # the closed loop's neutral directions, its eigenvalues within 1e-6 of 1 (the
            # energy level and the family of symmetric gaits under (32)-(33), none under an
            # energy controller), and the section's eigenvalue 0 where the traits have one
            keep = w[np.abs(w - 1.0) >= 1e-6]
            keep = remove_trivial(keep, [t for t in tr.trivial(P.section_name)
                                         if t != 1.0 and len(keep) and np.min(np.abs(keep - t)) < 1e-6])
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



# --- labelling -----------------------------------------------------------------------------

def _dataset(grid, data, status, message, layout):
    """The labelled result: the flat arrays reshaped onto the grid's dimensions, with
    the dimensions, coordinates, attributes and renaming of ``layout`` (kept in the
    store, so that :func:`open_store` labels a store as its run did)."""
    import xarray as xr
    shape = tuple(len(v) for v in grid.values())
    gdims = tuple(grid)
    units = {**UNITS, **layout.get("units", {})}
    dims_of = layout.get("dims", {})
    coords = {name: (name, values, {"units": units[name]} if name in units else {})
              for name, values in grid.items()}
    for name, (dim, values) in layout.get("coords", {}).items():
        coords[name] = (dim, list(values))
    variables = {}
    for name, a in data.items():
        extra = tuple(dims_of.get(name) or (f"{name}_dim_{i}" for i in range(a.ndim - 1)))
        variables[name] = ((*gdims, *extra), a.reshape(shape + a.shape[1:]),
                           {"units": units[name]} if name in units else {})
    variables["status"] = (gdims, status.reshape(shape), {"codes": json.dumps(STATUS)})
    variables["message"] = (gdims, np.array(message, dtype=object).reshape(shape))
    ds = xr.Dataset(variables, coords=coords, attrs=dict(layout.get("attrs", {})))
    rename = layout.get("rename")
    return ds.rename(rename) if rename else ds


def _default_chunks(grid):
    """A line of the grid's last axis (the warm starts follow it), at most 64 points and
    at most an eighth of the points: the same on every machine, so that a default run
    gives the same values everywhere."""
    n = math.prod(len(v) for v in grid.values())
    return max(1, min(len(list(grid.values())[-1]), -(-n // 8), 64))


def _check_units(units):
    if units is None:
        return {}
    if not isinstance(units, dict) or not all(isinstance(k, str) and isinstance(v, str) for k, v in units.items()):
        raise TypeError(f"units: expected a dict name -> unit (strings), got {check.show(units)}")
    return dict(units)


# --- entry points --------------------------------------------------------------------------

def run(fn, grid, *, store=None, client=None, chunks=None, progress=True, threads=None, units=None):
    """``fn(**point)`` at every point of ``grid`` (a dict of 1-D arrays); ``fn`` returns a
    dict of arrays (numbers, bools or strings, or arrays of one shape per name).

    Returns an :class:`xarray.Dataset` with one dimension per grid entry, a variable per
    name that ``fn`` returns (its extra dimensions ``<name>_dim_<i>``; its dtype promoted
    over all points; NaN, 0, False or '' where the point failed), ``status`` (0 done,
    else a code of :data:`STATUS`) and ``message`` (the exception of a failed point).
    ``units`` (a dict name -> unit) adds to :data:`UNITS`. Engines, ``store``, ``chunks``
    and ``progress``: see the module's doc. ``fn`` must pickle (cloudpickle) with
    ``client=``; with ``store=`` its code, defaults, closure and the globals it reads
    (the helpers of its module recursively) are its fingerprint.
    """
    if not callable(fn):
        raise TypeError(f"fn: expected a function, got {check.show(fn)} ({type(fn).__name__})")
    grid = _check_grid(grid)
    store, chunks, progress, threads = engine.check_engine(store=store, client=client, chunks=chunks,
                                                           progress=progress, threads=threads)
    units = _check_units(units)
    chunks = _default_chunks(grid) if chunks is None else chunks
    layout = dict(attrs=dict(chunks=chunks, sweep=engine.describe("run", grid, chunks)), units=units)
    data, status, message = engine.execute(
        _FunctionKernel(fn), grid, chunks=chunks, store=store, client=client, progress=progress, threads=threads,
        kind="run", parts={"function": fn}, desc="sweep", what="fn", layout=layout)
    return _dataset(grid, data, status, message, layout)


#: find_gait's own options (the others go to ReturnMap).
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


def gaits(model, grid, *, policy=None, section=None, store=None, client=None, chunks=None, progress=True,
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
    its chunk, of the gait classes ``phases`` accepts (:mod:`stridemap.gait_class`; default:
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
    eigenvalues within 1e-6 of 1, its neutral directions, as in :func:`~stridemap.root_locus`),
    ``period`` (s), ``energy`` (J), ``gait_class`` (the gait's phase cycle, " > "-joined),
    ``status`` (:data:`STATUS`: 6 tells "no gait of the accepted classes here, a global
    search made" from 5 "the continuation lost the branch"), ``message`` (for 6 and 7, what
    the search tried).
    """
    cls, base = _model_factory(model)
    m0 = cls(**base)
    tr = traits_of(m0)
    section = tr.default_section if section is None else check.choice("section", section, tr.sections)
    gp = list(tr.gait_parameters)
    known = [*m0.parameter_names, "forward_speed", *gp, *(["touchdown"] if len(gp) == 1 else [])]
    grid = _check_grid(grid, known)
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
    chunks = _default_chunks(grid) if chunks is None else chunks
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
                  rename=alias)
    parts = {"model": cls.__module__ + "." + cls.__qualname__, "model parameters": base, "policy": policy,
             "section": section, "extra": extra, "solver options": sorted(options.items()),
             "phases": repr(phases), "branches": (branches, max_branches, search_every)}
    data, status, message = engine.execute(kernel, grid, chunks=chunks, store=store, client=client,
                                           progress=progress, threads=threads, kind="gaits", parts=parts,
                                           desc="gaits", what="gaits", declared=declared, layout=layout,
                                           kept=("branch_status",) if branches == "all" else ())
    return _dataset(grid, data, status, message, layout)


def _describe_policy(policy):
    """The policy for the attributes: its repr, or a function's qualified name (a repr
    with an address would differ between equal runs)."""
    if policy is None:
        return "passive"
    if hasattr(policy, "build"):
        return repr(policy)
    return f"{getattr(policy, '__module__', '')}.{getattr(policy, '__qualname__', type(policy).__name__)}"


def open_store(store):
    """The Dataset of a finished (or partly finished) sweep store, without computing,
    labelled as its run labelled it: chunks not yet stored have status -1 (NaN, 0,
    False or '' for their values). The store is verified first: ``ValueError`` naming
    the store and what is wrong for a path that is not a sweep store, a store whose
    metadata cannot be read, or stored chunks that are missing or unreadable (running
    the same sweep with the store recomputes them)."""
    grid, data, status, message, layout, _ = _read_store(store)
    data = {name: (np.array(a.tolist(), dtype=str).reshape(a.shape) if a.dtype == object else a)
            for name, a in data.items()}
    return _dataset(grid, data, status, message, layout)
