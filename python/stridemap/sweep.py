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
(a ``LocalCluster``, or a cluster by address), chunks as tasks; the scheduler reruns the
chunk of a worker that dies. The result depends on ``chunks``, never on the engine.

With ``store="atlas.zarr"`` the driver writes each chunk into the zarr store as it
completes (its data first, then its flag in the ``done`` array), so killing the driver
loses at most the chunks in flight; the same call again skips the chunks already there.
The store's attributes hold a fingerprint of the grid and the options; a store made from
another grid or other options is refused (``ValueError``), never mixed. Read a finished
store back with :func:`open_store`.

Zarr: the format-3 API of zarr-python 3 (``zarr>=3,<4``; ``zarr.open_group``,
``Group.create_array``), the one pip resolves on Python >= 3.11. The store holds the
points flattened (dimension ``point``, zarr chunks of ``chunks`` points, so that every
task writes whole zarr chunks and nothing is read back before it is written), the
messages as fixed-width UTF-32 strings, and the grid as 1-D arrays.
"""
import hashlib
import json
import math
import os
import pickle
import time
from concurrent.futures import ThreadPoolExecutor, as_completed

import numpy as np

from . import _core
from . import _validate as check
from .gait import fixed_point, passive_map, remove_trivial
from .gait_class import accepted_classes, format_class
from .gait_search import NoGaitError, _find_gait, find_gait, find_gaits
from .return_map import ReturnMap
from .traits import traits_of

__all__ = ["gaits", "run", "open_store", "STATUS", "UNITS"]

#: Status codes of a sweep point. For :func:`gaits`: 5, the continuation from the
#: neighbouring point lost the gait (no global search made here); 6, a global search at
#: the point (:func:`~stridemap.find_gaits`) found no gait of the accepted classes; 7, it
#: found gaits of other classes only; 8 (``branches="all"``), a branch slot not in use.
STATUS = {0: "ok", 1: "no_convergence", 2: "stride_failed", 3: "invalid_parameter", 4: "error",
          5: "branch_lost", 6: "no_gait", 7: "other_class", 8: "no_branch"}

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


# --- the grid ------------------------------------------------------------------------------

def _check_grid(grid, known=None):
    """The grid as an ordered dict of 1-D float arrays; ``ValueError`` naming the entry
    for an empty axis, a non-finite value or (with ``known``) an unknown name."""
    if not isinstance(grid, dict):
        raise TypeError(f"grid: expected a dict {{name: 1-D array}}, got {type(grid).__name__}")
    if not grid:
        raise ValueError("grid: empty (no swept quantity)")
    out = {}
    for name, values in grid.items():
        if not isinstance(name, str):
            raise TypeError(f"grid: names must be strings, got {name!r}")
        if known is not None and name not in known:
            raise ValueError(f"grid: unknown name {name!r} (known: {', '.join(known)})")
        try:
            a = np.asarray(values, dtype=float)
        except (TypeError, ValueError):
            raise TypeError(f"grid[{name!r}]: expected a 1-D array of numbers") from None
        a = np.atleast_1d(a) if a.ndim == 0 else a
        if a.ndim != 1:
            raise ValueError(f"grid[{name!r}]: expected a 1-D array, got shape {a.shape}")
        if a.size == 0:
            raise ValueError(f"grid[{name!r}]: empty")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"grid[{name!r}]: non-finite values {a[~np.isfinite(a)].tolist()}")
        out[name] = a
    return out


def _points(grid, start, stop):
    """The grid points with flat (C-order) indices in [start, stop) as a dict of arrays."""
    shape = tuple(len(v) for v in grid.values())
    idx = np.unravel_index(np.arange(start, stop), shape)
    return {name: values[i] for (name, values), i in zip(grid.items(), idx)}


# --- kernels: what a chunk computes --------------------------------------------------------

class _FunctionKernel:
    """``fn(**point)`` at every point of a chunk; an exception is recorded, not raised."""

    def __init__(self, fn):
        self.fn = fn

    def __call__(self, points, n):
        out, status, message = [], np.zeros(n, np.int64), [""] * n
        for i in range(n):
            try:
                r = self.fn(**{k: float(v[i]) for k, v in points.items()})
                if not isinstance(r, dict):
                    raise TypeError(f"fn: must return a dict of arrays, got {type(r).__name__}")
                out.append({k: np.asarray(v) for k, v in r.items()})
            except (KeyboardInterrupt, SystemExit):
                raise
            except Exception as err:  # a failing point is recorded, never fatal
                out.append(None)
                status[i], message[i] = _status_of(err), _message_of(err)
        return _stack(out, status), status, message


def _stack(rows, status):
    """The per-point dicts stacked into arrays with a leading point axis (NaN, 0 or
    False where a point failed); {} when no point succeeded."""
    good = [r for r in rows if r is not None]
    if not good:
        return {}
    out = {}
    for name, ref in good[0].items():
        fill = np.full(ref.shape, _fill(ref.dtype), dtype=ref.dtype)
        out[name] = np.stack([np.asarray(r[name], dtype=ref.dtype) if r is not None and name in r else fill
                              for r in rows])
    return out


def _fill(dtype):
    """The value of a failed point: NaN for floating and complex arrays, else 0 (False)."""
    dtype = np.dtype(dtype)
    if dtype.kind in "US":
        return dtype.type("")
    if np.issubdtype(dtype, np.complexfloating):
        return complex(np.nan, 0.0)
    if np.issubdtype(dtype, np.floating):
        return np.nan
    return dtype.type(0)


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
                    g = _find_gait(model, p["forward_speed"], td, guess=None, section=self.section, max_points=400,
                                   phases=self.phases, search=True, warn=False, **self.options)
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
        opts = dict(self.options)
        tol = opts.pop("tol")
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
        per_point = []
        for i in range(n):
            good = [r for r in rows[i] if r is not None]
            if not good:
                per_point.append(None)
                continue
            stacked = _stack(rows[i], bstatus[i])
            per_point.append(stacked)
        data = _stack(per_point, status)
        if data:
            data["branch_status"] = bstatus
        return data, status, message

    def _row(self, g, tr):
        row = dict(z=np.array(g.z), eigenvalues=np.asarray(g.eigenvalues, complex),
                   spectral_radius=np.float64(g.nontrivial_spectral_radius), period=np.float64(g.period),
                   energy=np.float64(g.energy),
                   gait_class=np.array(format_class(g.gait_class), dtype=f"<U{CLASS_WIDTH}"))
        if self.policy is not None:
            pol = self.policy(g) if callable(self.policy) and not hasattr(self.policy, "build") else self.policy
            opts = {k: v for k, v in self.options.items() if k != "tol"}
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


def _run_chunk(kernel, grid, k, start, stop):
    """One chunk: (k, data, status, message, seconds). Module-level, so that Dask
    pickles it by reference."""
    t0 = time.perf_counter()
    data, status, message = kernel(_points(grid, start, stop), stop - start)
    return k, data, status, message, time.perf_counter() - t0


# --- the store -----------------------------------------------------------------------------

def _zarr():
    import zarr
    if int(zarr.__version__.split(".")[0]) < 3:
        raise ImportError(f"stridemap.sweep needs zarr >= 3 (the format-3 API), found {zarr.__version__}")
    return zarr


class _Store:
    """A zarr group with the flattened grid, one array per variable (zarr chunks of
    ``chunks`` points), ``status``, ``message`` and ``done`` (one flag per chunk)."""

    def __init__(self, path, fingerprint, description, grid, n, chunks, nchunks):
        zarr = _zarr()
        self.path, self.n, self.chunks = os.fspath(path), n, chunks
        exists = os.path.exists(self.path)
        self.group = zarr.open_group(self.path, mode="a")
        attrs = dict(self.group.attrs)
        if exists and "stridemap_fingerprint" in attrs:
            if attrs["stridemap_fingerprint"] != fingerprint:
                raise ValueError(
                    f"store: {self.path!r} holds a sweep of another grid or other options "
                    f"(its sweep: {attrs.get('stridemap_sweep')}; this one: {description}); "
                    "use another store or delete it")
        elif exists and len(list(self.group.keys())):
            raise ValueError(f"store: {self.path!r} is not a stridemap sweep store (no fingerprint)")
        else:
            self.group.attrs.update(stridemap_fingerprint=fingerprint, stridemap_sweep=description,
                                    stridemap_grid=list(grid))
            for name, values in grid.items():
                self.group.create_array(f"grid_{name}", data=values)
            self.group.create_array("status", shape=(n,), chunks=(chunks,), dtype="int64", fill_value=-1)
            self.group.create_array("message", shape=(n,), chunks=(chunks,), dtype=str, fill_value="")
            self.group.create_array("done", shape=(nchunks,), chunks=(nchunks,), dtype="bool", fill_value=False)

    def done(self):
        return np.asarray(self.group["done"][:], bool)

    def variables(self):
        return [k for k in self.group.array_keys()
                if k not in ("status", "message", "done") and not k.startswith("grid_")]

    def read(self, name, start, stop):
        return np.asarray(self.group[name][start:stop])

    def write(self, k, start, stop, data, status, message):
        for name, a in data.items():
            if name not in self.group:
                self.group.create_array(name, shape=(self.n, *a.shape[1:]), dtype=a.dtype,
                                        chunks=(self.chunks, *a.shape[1:]),
                                        fill_value=_fill(a.dtype))
            self.group[name][start:stop] = a
        self.group["status"][start:stop] = status
        self.group["message"][start:stop] = np.array(list(message), dtype=str)
        # the flag last: a chunk counts as stored only once all its data is
        d = self.group["done"]
        flags = np.asarray(d[:], bool)
        flags[k] = True
        d[:] = flags


def _fingerprint(kind, grid, chunks, *parts):
    """A hash of everything that determines a sweep's values, and a short description."""
    h = hashlib.sha256()
    h.update(kind.encode())
    h.update(str(chunks).encode())
    for name, values in grid.items():
        h.update(name.encode())
        h.update(np.ascontiguousarray(values, dtype="<f8").tobytes())
    for p in parts:
        h.update(_pickled(p))
    desc = f"{kind}, chunks={chunks}, grid " + ", ".join(f"{k}[{len(v)}]" for k, v in grid.items())
    return h.hexdigest(), desc


def _pickled(obj):
    try:
        import cloudpickle
        return cloudpickle.dumps(obj, protocol=4)
    except ImportError:  # pragma: no cover - cloudpickle comes with dask
        return pickle.dumps(obj, protocol=4)


# --- the engine ----------------------------------------------------------------------------

def _progress_bar(total_chunks, total_points, progress, desc):
    if not progress:
        return None
    from tqdm.auto import tqdm
    return tqdm(total=total_points, desc=desc, unit="point", dynamic_ncols=True)


def _execute(kernel, grid, *, chunks, store, client, progress, threads, fingerprint, desc):
    """Runs ``kernel`` over the chunks of ``grid``: (data dict of flat arrays, status,
    message, evaluated chunk indices)."""
    n = math.prod(len(v) for v in grid.values())
    chunks = check.count("chunks", chunks)
    nchunks = -(-n // chunks)
    bounds = [(k, k * chunks, min(n, (k + 1) * chunks)) for k in range(nchunks)]
    st = _Store(store, *fingerprint, grid, n, chunks, nchunks) if store is not None else None
    data, status, message = {}, np.full(n, -1, np.int64), [""] * n

    def take(k, start, stop, d, s, m):
        for name, a in d.items():
            if name not in data and (name in grid or name in ("status", "message", "done")
                                     or name.startswith("grid_")):
                raise ValueError(f"the per-point result names {name!r}, which is a grid name or a name "
                                 "the sweep keeps for itself (status, message, done, grid_*): rename it")
            if name not in data:
                data[name] = np.full((n, *a.shape[1:]), _fill(a.dtype), dtype=a.dtype)
            data[name][start:stop] = a
        status[start:stop] = s
        message[start:stop] = list(m)

    todo = bounds
    if st is not None:
        flags = st.done()
        if flags.any():
            stored = {v: st.read(v, 0, n) for v in st.variables()}
            st_status, st_message = st.read("status", 0, n), st.read("message", 0, n)
            for k, start, stop in bounds:
                if flags[k]:
                    take(k, start, stop, {v: a[start:stop] for v, a in stored.items()}, st_status[start:stop],
                         [str(x) for x in st_message[start:stop]])
        todo = [b for b in bounds if not flags[b[0]]]
    bar = _progress_bar(nchunks, n, progress, desc)
    if bar is not None:
        bar.update(n - sum(b[2] - b[1] for b in todo))
        bar.set_postfix_str(f"chunks {nchunks - len(todo)}/{nchunks}")
    done_chunks = nchunks - len(todo)
    evaluated = []
    by_k = {k: (start, stop) for k, start, stop in bounds}

    def finished(result):
        nonlocal done_chunks
        k, d, s, m, _ = result
        start, stop = by_k[k]
        take(k, start, stop, d, s, m)
        evaluated.append(k)
        if st is not None:
            # a variable a chunk lacks (all its points failed) reads as the arrays' fill
            # value, NaN (0 for integers), as in memory
            st.write(k, start, stop, d, s, m)
        done_chunks += 1
        if bar is not None:
            bar.update(stop - start)
            bar.set_postfix_str(f"chunks {done_chunks}/{nchunks}")

    try:
        if client is not None:
            _run_dask(client, kernel, grid, todo, finished, fingerprint[0])
        elif todo:
            workers = (os.cpu_count() or 1) if threads is None else check.count("threads", threads)
            if workers == 1 or len(todo) == 1:
                for k, start, stop in todo:
                    finished(_run_chunk(kernel, grid, k, start, stop))
            else:
                with ThreadPoolExecutor(max_workers=min(workers, len(todo))) as pool:
                    futures = [pool.submit(_run_chunk, kernel, grid, k, start, stop) for k, start, stop in todo]
                    try:
                        for f in as_completed(futures):
                            finished(f.result())
                    except BaseException:
                        for f in futures:
                            f.cancel()
                        raise
    finally:
        if bar is not None:
            bar.close()
    return data, status, message, evaluated


def _run_dask(client, kernel, grid, todo, finished, fingerprint):
    from dask.distributed import Client, as_completed as dask_completed
    if not isinstance(client, Client):
        raise TypeError(f"client: expected a dask.distributed.Client, got {type(client).__name__}")
    if not todo:
        return
    # one copy of the kernel and the grid per worker, not one per task
    kernel_f, grid_f = client.scatter([kernel, grid], broadcast=True, hash=False)
    futures = [client.submit(_run_chunk, kernel_f, grid_f, k, start, stop, pure=False,
                             key=f"stridemap-chunk-{fingerprint[:12]}-{k}-{os.getpid()}-{time.time_ns()}")
               for k, start, stop in todo]
    try:
        for f in dask_completed(futures):
            finished(f.result())
            f.release()
    except BaseException:
        client.cancel(futures)
        raise


def _dataset(grid, data, status, message, dims_of, attrs, units=None):
    """The labelled result: the flat arrays reshaped onto the grid's dimensions."""
    import xarray as xr
    shape = tuple(len(v) for v in grid.values())
    gdims = tuple(grid)
    units = {**UNITS, **(units or {})}
    coords = {name: (name, values, {"units": units[name]} if name in units else {})
              for name, values in grid.items()}
    variables = {}
    for name, a in data.items():
        extra = dims_of.get(name) or tuple(f"{name}_dim_{i}" for i in range(a.ndim - 1))
        variables[name] = ((*gdims, *extra), a.reshape(shape + a.shape[1:]),
                           {"units": units[name]} if name in units else {})
    variables["status"] = (gdims, status.reshape(shape), {"codes": json.dumps(STATUS)})
    variables["message"] = (gdims, np.array(message, dtype=object).reshape(shape))
    return xr.Dataset(variables, coords=coords, attrs=attrs)


def _default_chunks(grid):
    """A line of the grid's last axis (the warm starts follow it), at most 64 points and
    at most an eighth of the points: the same on every machine, so that a default run
    gives the same values everywhere."""
    n = math.prod(len(v) for v in grid.values())
    return max(1, min(len(list(grid.values())[-1]), -(-n // 8), 64))


# --- entry points --------------------------------------------------------------------------

def run(fn, grid, *, store=None, client=None, chunks=None, progress=True, threads=None, units=None):
    """``fn(**point)`` at every point of ``grid`` (a dict of 1-D arrays); ``fn`` returns a
    dict of arrays (numbers, or arrays of one shape per name).

    Returns an :class:`xarray.Dataset` with one dimension per grid entry, a variable per
    name that ``fn`` returns (its extra dimensions ``<name>_dim_<i>``; NaN where the point
    failed), ``status`` (0 done, else a code of :data:`STATUS`) and ``message`` (the
    exception of a failed point). ``units`` (a dict name -> unit) adds to :data:`UNITS`.
    Engines, ``store``, ``chunks`` and ``progress``: see the module's doc. ``fn`` must
    pickle (cloudpickle) with ``client=``.
    """
    if not callable(fn):
        raise TypeError(f"fn: expected a function, got {type(fn).__name__}")
    grid = _check_grid(grid)
    n = math.prod(len(v) for v in grid.values())
    chunks = _default_chunks(grid) if chunks is None else check.count("chunks", chunks)
    fp = _fingerprint("run", grid, chunks, fn)
    data, status, message, _ = _execute(_FunctionKernel(fn), grid, chunks=chunks, store=store, client=client,
                                        progress=progress, threads=threads, fingerprint=fp, desc="sweep")
    return _dataset(grid, data, status, message, {}, dict(chunks=chunks, sweep=fp[1]), units)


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
    options = dict(options, tol=tol)
    n = math.prod(len(v) for v in grid.values())
    chunks = _default_chunks(grid) if chunks is None else check.count("chunks", chunks)
    fp = _fingerprint("gaits", grid, chunks, cls.__module__ + "." + cls.__qualname__, base, policy, section,
                      extra, sorted(options.items()), repr(phases), branches, max_branches, search_every)
    kernel = _GaitKernel(model, policy, section, extra, options, ("forward_speed", *gp), phases, branches,
                         max_branches, search_every)
    data, status, message, _ = _execute(kernel, grid, chunks=chunks, store=store, client=client,
                                        progress=progress, threads=threads, fingerprint=fp, desc="gaits")
    P0 = passive_map(m0, [grid[name][0] for name in gp], section)
    lead = (n,) if branches == "one" else (n, max_branches)
    if not data:   # no gait anywhere: the variables of the shape they would have
        data = dict(z=np.full((*lead, P0.dim), np.nan), eigenvalues=np.full((*lead, P0.dim), np.nan + 0j),
                    spectral_radius=np.full(lead, np.nan), period=np.full(lead, np.nan),
                    energy=np.full(lead, np.nan), gait_class=np.full(lead, "", dtype=f"<U{CLASS_WIDTH}"))
        if branches == "all":
            data["branch_status"] = np.full(lead, 8, np.int64)
    b = ("branch",) if branches == "all" else ()
    dims = dict(z=(*b, "coordinate"), eigenvalues=(*b, "mode"))
    if branches == "all":
        dims.update({name: b for name in ("spectral_radius", "period", "energy", "gait_class", "branch_status")})
    ds = _dataset(grid, data, status, message, dims,
                  dict(model=cls.__name__, section=section, chunks=chunks, sweep=fp[1],
                       policy=_describe_policy(policy),
                       spectral_radius="of the non-trivial eigenvalues"))
    ds = ds.assign_coords(coordinate=("coordinate", list(P0.coordinates)))
    if alias:
        ds = ds.rename(alias)
    return ds


def _describe_policy(policy):
    """The policy for the attributes: its repr, or a function's qualified name (a repr
    with an address would differ between equal runs)."""
    if policy is None:
        return "passive"
    if hasattr(policy, "build"):
        return repr(policy)
    return f"{getattr(policy, '__module__', '')}.{getattr(policy, '__qualname__', type(policy).__name__)}"


def open_store(store):
    """The Dataset of a finished (or partly finished) sweep store, without computing:
    chunks not yet stored have status -1."""
    zarr = _zarr()
    import xarray as xr
    g = zarr.open_group(os.fspath(store), mode="r")
    attrs = dict(g.attrs)
    if "stridemap_fingerprint" not in attrs:
        raise ValueError(f"store: {store!r} is not a stridemap sweep store")
    grid = {name: np.asarray(g[f"grid_{name}"][:]) for name in attrs["stridemap_grid"]}
    shape = tuple(len(v) for v in grid.values())
    gdims = tuple(grid)
    variables = {}
    for name in g.array_keys():
        if name in ("done",) or name.startswith("grid_"):
            continue
        a = np.asarray(g[name][:])
        if name == "message":
            a = a.astype(object)
        extra = tuple(f"{name}_dim_{i}" for i in range(a.ndim - 1))
        variables[name] = ((*gdims, *extra), a.reshape(shape + a.shape[1:]))
    return xr.Dataset(variables, coords={k: (k, v) for k, v in grid.items()},
                      attrs=dict(sweep=attrs["stridemap_sweep"]))


# --- sampled basins (sm.basin.sampling_estimate with client= / store= / chunks=) ------------

class _BasinKernel:
    """The closed loop iterated from the samples of one chunk; chunk k draws its own
    samples from the generator seeded (seed, k), so that a chunk is the same on any
    engine and in any order."""

    def __init__(self, F, S, rho_max, distribution, tol, max_strides, seed, chunks, threads):
        self.F, self.S, self.rho_max, self.distribution = F, S, rho_max, distribution
        self.tol, self.max_strides, self.seed, self.chunks, self.threads = tol, max_strides, seed, chunks, threads

    def __call__(self, points, n):
        from .basin import iterate, sample_ellipsoid
        k = int(points["sample"][0]) // self.chunks
        rng = np.random.default_rng([self.seed, k])
        dx0 = sample_ellipsoid(self.S, self.rho_max, n, rng, distribution=self.distribution)
        conv, status, strides, _ = iterate(self.F, self.F.z_star + dx0, S=self.S, tol=self.tol,
                                           max_strides=self.max_strides, threads=self.threads)
        data = dict(dx0=dx0, converged=np.asarray(conv, bool), stride_status=np.asarray(status, np.int64),
                    strides=np.asarray(strides, np.int64))
        return data, np.zeros(n, np.int64), [""] * n


def basin_sampling(F, S, rho_max, *, samples, distribution, tol, max_strides, seed, threads, progress,
                   client, store, chunks):
    """The chunked form of :func:`stridemap.basin.sampling_estimate` (called by it when
    ``client``, ``store`` or ``chunks`` is given): ``chunks`` samples per task (default
    10000, at most ``samples``)."""
    from .basin import SamplingEstimate
    chunks = min(samples, 10000) if chunks is None else check.count("chunks", chunks)
    grid = {"sample": np.arange(samples, dtype=float)}
    fp = _fingerprint("basin", grid, chunks, F, S, rho_max, distribution, tol, max_strides, seed)
    # in-process: one chunk at a time, each over all cores (the batch); on Dask one
    # thread per task (the workers' threads are the parallelism)
    kernel = _BasinKernel(F, S, rho_max, distribution, tol, max_strides, seed, chunks,
                          1 if client is not None else threads)
    data, status, message, _ = _execute(kernel, grid, chunks=chunks, store=store, client=client,
                                        progress=progress, threads=1, fingerprint=fp, desc="basin samples")
    dx0, conv = data["dx0"], data["converged"]
    v = np.einsum("...i,ij,...j->...", dx0, S, dx0)
    rho = float(np.min(v[~conv])) if np.any(~conv) else float(np.max(v))
    return SamplingEstimate(dx0=dx0, converged=conv, status=data["stride_status"], strides=data["strides"],
                            S=S, rho=rho, rho_sampled=float(np.max(v)))
