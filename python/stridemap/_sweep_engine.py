"""The engine of :mod:`stridemap.sweep`: a grid cut into chunks, each chunk run by a
kernel in-process, on a thread pool or on Dask, the results merged into flat arrays
(one entry per point) and, with a store, written chunk by chunk.

A kernel is a picklable callable ``kernel(points, n) -> (data, status, message)``:
``points`` a dict of the chunk's coordinates (1-D arrays of ``n``), ``data`` a dict of
arrays with a leading point axis (:func:`stack` builds it from per-point dicts),
``status`` the per-point codes (0: done) and ``message`` the per-point texts.

Results: every successful point returns the same names, each with one shape; the
dtype of a name is promoted over all points (bool < integer < floating < complex;
strings among themselves), whatever the order in which the chunks complete. Points
without a result (failed, or a name whose dtype widened after them) hold the fill
value: NaN for floating and complex arrays, 0 or False for integers and bools, ''
for strings. A point that disagrees with the others (other names, another shape, a
string where the others are numbers) stops the sweep with a ``ValueError`` naming both
points: its result cannot be stored without mixing meanings.

Memory: the result of every point is held in memory, so the engine refuses a grid
whose result cannot fit before it allocates anything (16 bytes a point for the status
and message, plus what the entry point knows of its variables), and again when the
first results show their size.

Interrupting (Ctrl-C): the in-process engines stop at once; the thread pool cancels the
chunks not started and asks the running ones to stop (between points, and inside the C++
core through its interrupter, polled every 20 ms), without waiting for them.

Dask: the kernel is pickled once (cloudpickle) and sent with every task, never scattered,
so a task survives the loss of every worker that held it; a task whose workers keep dying
(``distributed.scheduler.allowed-failures``) fails its chunk's points with status 4
without storing them (a later run retries them), and the sweep goes on.
"""
import hashlib
import math
import os
import queue
import threading
import time
import uuid

import numpy as np

from . import _core
from . import _fingerprint
from . import _sweep_store as storage
from . import _validate as check

__all__ = ["check_grid", "check_engine", "points", "stack", "execute", "memory_limit", "stop_requested"]


# --- arguments ------------------------------------------------------------------------------

def check_grid(grid, known=None):
    """The grid as an ordered dict of 1-D float arrays. ``TypeError`` for a grid that
    is not a dict or values that are not real numbers (bools, complex numbers, strings);
    ``ValueError`` naming the entry for an empty axis, a non-finite value, a name the
    store cannot hold or (with ``known``) an unknown name."""
    if not isinstance(grid, dict):
        raise TypeError(f"grid: expected a dict {{name: 1-D array}}, got {type(grid).__name__}")
    if not grid:
        raise ValueError("grid: empty (no swept quantity)")
    out = {}
    for name, values in grid.items():
        storage.check_name("grid: the name", name)
        if known is not None and name not in known:
            raise ValueError(f"grid: unknown name {name!r} (known: {', '.join(known)})")
        where = f"grid[{name!r}]"
        if isinstance(values, (str, bytes, dict, set)) or values is None:
            raise TypeError(f"{where}: expected a 1-D array of real numbers, got {check.show(values)}")
        try:
            a = np.asarray(values)
        except (TypeError, ValueError):
            raise TypeError(f"{where}: expected a 1-D array of real numbers") from None
        if a.dtype.kind == "O":
            try:
                a = np.array([check.number(where, v, finite=False) for v in a.ravel()], float).reshape(a.shape)
            except TypeError:
                raise TypeError(f"{where}: expected a 1-D array of real numbers, got {check.show(values)}") from None
        elif a.dtype.kind not in "fiu":
            kind = {"b": "bool", "c": "complex", "U": "str", "S": "bytes"}.get(a.dtype.kind, str(a.dtype))
            raise TypeError(f"{where}: expected real numbers, got {kind} values {check.show(values)}")
        a = np.atleast_1d(a.astype(float))
        if a.ndim != 1:
            raise ValueError(f"{where}: expected a 1-D array, got shape {a.shape}")
        if a.size == 0:
            raise ValueError(f"{where}: empty")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"{where}: non-finite values {a[~np.isfinite(a)].tolist()}")
        out[name] = a
    return out


def check_engine(*, store, client, chunks, progress, threads):
    """The engine's arguments, checked before any work: (store path or None, chunks,
    progress, threads)."""
    path = None if store is None else storage.check_path(store)
    if client is not None:
        from dask.distributed import Client
        if not isinstance(client, Client):
            raise TypeError(f"client: expected a dask.distributed.Client, got {client!r} ({type(client).__name__})")
    chunks = None if chunks is None else check.count("chunks", chunks)
    progress = check.flag("progress", progress)
    threads = None if threads is None else check.count("threads", threads, maximum=4096)
    return path, chunks, progress, threads


# --- points ---------------------------------------------------------------------------------

def points(grid, start, stop):
    """The grid points with flat (C-order) indices in [start, stop) as a dict of arrays."""
    shape = tuple(len(v) for v in grid.values())
    idx = np.unravel_index(np.arange(start, stop), shape)
    return {name: values[i] for (name, values), i in zip(grid.items(), idx)}


def _label(pts, i):
    return ", ".join(f"{name}={float(v[i])!r}" for name, v in pts.items())


class _Disagree(ValueError):
    """Two points of a chunk whose results disagree; ``text`` names them as {a} and {b}."""

    def __init__(self, text, a, b):
        super().__init__(text)
        self.text, self.a, self.b = text, a, b


#: dtype kinds a result may have: numbers and bools, strings
_NUMERIC, _STRING = "biufc", "UT"


_KINDS = {}


def kind_of(dtype):
    """'str' for strings, else the numpy name ('float64', 'bool', ...); None for
    anything else (objects, bytes, dates)."""
    try:
        return _KINDS[dtype]
    except (KeyError, TypeError):
        pass
    d = np.dtype(dtype)
    kind = "str" if d.kind in _STRING else d.name if d.kind in _NUMERIC else None
    try:
        _KINDS[dtype] = kind
    except TypeError:  # pragma: no cover - an unhashable dtype-like
        pass
    return kind


def promote(a, b):
    """The dtype that holds both (kinds from :func:`kind_of`), or None if none does."""
    if a == b:
        return a
    if "str" in (a, b):
        return None
    return np.result_type(a, b).name


def _memory_dtype(kind):
    return object if kind == "str" else np.dtype(kind)


def stack(rows, status):
    """The per-point dicts of a chunk stacked into arrays with a leading point axis
    (fill values where a point failed); {} when no point succeeded. ``_Disagree`` for
    points with other names or shapes, or values no dtype holds together."""
    good = [(i, r) for i, r in enumerate(rows) if r is not None]
    if not good:
        return {}
    i0, r0 = good[0]
    for i, r in good[1:]:
        if set(r) != set(r0):
            raise _Disagree(f"returned the names {sorted(r)} at {{b}} but {sorted(r0)} at {{a}}: every point must "
                            "return the same names", i0, i)
    out = {}
    for name in r0:
        values = [(i, np.asarray(r[name])) for i, r in good]
        shape, kind = values[0][1].shape, kind_of(values[0][1].dtype)
        for i, a in values[1:]:
            if a.shape != shape:
                raise _Disagree(f"{name!r} has shape {a.shape} at {{b}} but {shape} at {{a}}: a name must have one "
                                "shape at every point", i0, i)
            k = promote(kind, kind_of(a.dtype))
            if k is None:
                raise _Disagree(f"{name!r} is {kind_of(a.dtype) or a.dtype} at {{b}} but {kind} at {{a}}: no dtype "
                                "holds both", i0, i)
            kind = k
        arr = np.full((len(rows), *shape), storage.fill_value(kind), dtype=_memory_dtype(kind))
        for i, a in values:
            arr[i] = a
        out[name] = arr
    return out


# --- memory ---------------------------------------------------------------------------------

def memory_limit():
    """Bytes this process may hold: the machine's memory, or the address-space limit
    (RLIMIT_AS) where that is lower."""
    limit = 2 ** 63
    try:
        limit = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):  # pragma: no cover - not POSIX
        pass
    try:
        import resource
        soft = resource.getrlimit(resource.RLIMIT_AS)[0]
        if soft != resource.RLIM_INFINITY and soft > 0:
            limit = min(limit, soft)
    except (ImportError, ValueError, OSError):  # pragma: no cover
        pass
    return limit


def _size(b):
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if b < 1024 or unit == "PiB":
            return f"{b:.3g} {unit}"
        b /= 1024
    return f"{b:.3g} EiB"  # pragma: no cover


#: Bytes a point costs whatever it computes (status int64 and message reference), and a chunk.
POINT_BYTES, CHUNK_BYTES = 16, 128


def check_memory(grid, n, nchunks, bytes_per_point, what="grid"):
    need = n * (POINT_BYTES + bytes_per_point) + nchunks * CHUNK_BYTES
    limit = memory_limit()
    if need > limit:
        axes = " x ".join(f"{k}[{len(v)}]" for k, v in grid.items())
        raise ValueError(f"{what}: {n:,} points ({axes}) need about {_size(need)} for their results, more than "
                         f"this machine's memory ({_size(limit)}); sweep fewer points, or split the grid into "
                         "several sweeps")


def _bytes_per_point(schema):
    return sum((64 if kind == "str" else np.dtype(kind).itemsize) * math.prod(shape)
               for kind, shape, _ in schema.values())


# --- merging ----------------------------------------------------------------------------------

class Results:
    """The flat results of a sweep as its chunks arrive (see the module's doc)."""

    def __init__(self, grid, n, chunks, declared, what, kept=()):
        self.grid, self.n, self.chunks, self.what = grid, n, chunks, what
        self.kept = frozenset(kept)   # names whose values stand at failed points too
        self.status = np.full(n, -1, np.int64)
        self.message = [""] * n
        self.schema, self.data = {}, {}   # name -> (kind, shape, flat index of a point that has it)
        self.names, self.first = None, None   # the names of the successful points, and one of them
        for name, (kind, shape) in (declared or {}).items():
            self._allocate(name, kind, tuple(shape), None)

    def label(self, i):
        if i is None:
            return "a stored point"
        return "point " + _label(points(self.grid, i, i + 1), 0)

    def _allocate(self, name, kind, shape, where):
        trial = {**self.schema, name: (kind, shape, where)}
        check_memory(self.grid, self.n, -(-self.n // self.chunks), _bytes_per_point(trial), what=self.what)
        self.schema[name] = (kind, shape, where)
        self.data[name] = np.full((self.n, *shape), storage.fill_value(kind), dtype=_memory_dtype(kind))

    def _check_names(self, d):
        for name in d:
            if name in self.schema:   # checked when it first came
                continue
            storage.check_name(f"{self.what}: the result name", name)
            if name in self.grid or name in storage.RESERVED or name.startswith(storage.GRID_PREFIX):
                raise ValueError(f"{self.what}: the result name {name!r} is a grid name or a name the sweep keeps "
                                 f"for itself ({', '.join(storage.RESERVED)}, {storage.GRID_PREFIX}*): rename it")

    def take(self, k, start, stop, d, s, m):
        """Merges chunk k; returns the names created or widened."""
        s = np.asarray(s, np.int64)
        ok = s == 0
        self._check_names(d)
        if ok.any():
            here = start + int(np.argmax(ok))
            if self.names is None:
                self.names, self.first = set(d), here
            elif set(d) != self.names:
                raise ValueError(f"{self.what}: returned the names {sorted(d)} at {self.label(here)} but "
                                 f"{sorted(self.names)} at {self.label(self.first)}: every point must return the "
                                 "same names")
        else:
            here = None
        changed = []
        for name, a in d.items():
            # strings are held as objects (stack), numbers by their dtype
            kind, shape = "str" if a.dtype == object else kind_of(a.dtype), tuple(a.shape[1:])
            if name not in self.schema:
                self._allocate(name, kind, shape, here)
                changed.append(name)
            else:
                old, oshape, where = self.schema[name]
                if shape != oshape:
                    raise ValueError(f"{self.what}: {name!r} has shape {shape} at {self.label(here)} but {oshape} at "
                                     f"{self.label(where)}: a name must have one shape at every point")
                new = promote(old, kind)
                if new is None:
                    raise ValueError(f"{self.what}: {name!r} is {kind} at {self.label(here)} but {old} at "
                                     f"{self.label(where)}: no dtype holds both")
                if where is None and here is not None:
                    self.schema[name] = (old, oshape, here)
                if new != old:
                    self.data[name] = self.data[name].astype(_memory_dtype(new))
                    if name not in self.kept:
                        self.data[name][self.status != 0] = storage.fill_value(new)
                    self.schema[name] = (new, oshape, self.schema[name][2])
                    changed.append(name)
            block = self.data[name][start:stop]
            block[...] = a
            if not ok.all() and name not in self.kept:
                block[~ok] = storage.fill_value(self.schema[name][0])
        for name in self.schema:
            if name not in d:
                self.data[name][start:stop] = storage.fill_value(self.schema[name][0])
        self.status[start:stop] = s
        self.message[start:stop] = list(m)
        return changed

    def load(self, store):
        """The chunks a store holds intact."""
        stored = np.repeat(store.done, self.chunks)[:self.n]
        if not stored.any():
            return
        st = np.asarray(store.loaded["status"], np.int64)
        self.status[stored] = st[stored]
        msg = store.loaded["message"]
        for i in np.flatnonzero(stored):
            self.message[i] = msg[i]
        ok = stored & (self.status == 0)
        where = int(np.argmax(ok)) if ok.any() else None
        for name, spec in store.variables.items():
            kind, shape = spec["dtype"], tuple(spec["shape"])
            if name in self.schema and self.schema[name][1] != shape:
                raise ValueError(f"store: {store.path!r}: its variable {name!r} has shape {shape}, this sweep's "
                                 f"{self.schema[name][1]}")
            if name not in self.schema:
                self._allocate(name, kind, shape, where)
            elif promote(self.schema[name][0], kind) != self.schema[name][0]:
                self.data[name] = self.data[name].astype(_memory_dtype(promote(self.schema[name][0], kind)))
                self.schema[name] = (promote(self.schema[name][0], kind), shape, where)
            a = store.loaded[name]
            if kind == "str":
                a = np.array([str(x) for x in np.asarray(a).ravel().tolist()], dtype=object).reshape(np.shape(a))
            self.data[name][stored] = a[stored]
        if where is not None:
            self.names, self.first = set(store.variables), where

    def finish(self):
        """(data, status, message), strings as fixed-width numpy strings."""
        data = {name: (np.array(a.tolist(), dtype=str).reshape(a.shape) if self.schema[name][0] == "str" else a)
                for name, a in self.data.items()}
        return data, self.status, self.message


# --- fingerprints -----------------------------------------------------------------------------

def describe(kind, grid, chunks):
    return f"{kind}, chunks={chunks}, grid " + ", ".join(f"{k}[{len(v)}]" for k, v in grid.items())


def fingerprint(kind, grid, chunks, parts):
    """(digest, {part: digest}, description): the digests of the kind, the grid, the
    chunks and every named part of a sweep (functions by their code: _fingerprint)."""
    out = dict(kind=hashlib.sha256(kind.encode()).hexdigest(), grid=storage.grid_digest(grid),
               chunks=hashlib.sha256(str(chunks).encode()).hexdigest())
    for name, obj in parts.items():
        out[name] = _fingerprint.digest(obj)
    combined = hashlib.sha256("".join(f"{k}={v};" for k, v in out.items()).encode()).hexdigest()
    return combined, out, describe(kind, grid, chunks)


# --- running chunks ----------------------------------------------------------------------------

_STOP = set()        # the idents of the pool's threads asked to stop
_STOP_LOCK = threading.Lock()


def stop_requested():
    """True in a sweep thread asked to stop: kernels check it between points."""
    return threading.get_ident() in _STOP


def run_chunk(kernel, pts, k, n):
    """One chunk: (k, data, status, message). A disagreement between points names them."""
    try:
        data, status, message = kernel(pts, n)
    except _Disagree as err:
        raise ValueError("the per-point results disagree: " + err.text.format(
            a="point " + _label(pts, err.a), b="point " + _label(pts, err.b))) from None
    return k, data, status, message


def _serial(kernel, grid, todo, bounds, finished):
    for k in todo:
        start, stop = bounds(k)
        finished(*run_chunk(kernel, points(grid, start, stop), k, stop - start))


def _interrupt_thread(ident):
    with _STOP_LOCK:
        _STOP.add(ident)
    ask = getattr(_core, "_interrupt_thread", None)
    if ask is not None:
        ask(ident)


def _release_thread(ident):
    with _STOP_LOCK:
        _STOP.discard(ident)
    clear = getattr(_core, "_clear_thread_interrupt", None)
    if clear is not None:
        clear(ident)


def _threads(kernel, grid, todo, bounds, finished, workers):
    """The chunks on ``workers`` daemon threads; the calling thread merges. Ctrl-C (or
    an error while merging) cancels the chunks not started and interrupts the running
    ones, and returns without waiting for them (they write nothing)."""
    lock = threading.Lock()
    pending = iter(todo)
    running = set()
    cancel = threading.Event()
    results = queue.SimpleQueue()

    def work():
        ident = threading.get_ident()
        try:
            while not cancel.is_set():
                with lock:
                    k = next(pending, None)
                    if k is None:
                        return
                    running.add(ident)
                try:
                    start, stop = bounds(k)
                    results.put((run_chunk(kernel, points(grid, start, stop), k, stop - start), None))
                except BaseException as err:  # noqa: B902 - handed to the calling thread
                    results.put((None, err))
                finally:
                    with lock:
                        running.discard(ident)
        finally:
            _release_thread(ident)
            results.put(None)

    pool = [threading.Thread(target=work, name=f"stridemap-sweep-{i}", daemon=True) for i in range(workers)]
    alive = 0
    try:
        for t in pool:   # inside the try: an interrupt while they start stops those started
            t.start()
            alive += 1
        while alive:
            try:
                item = results.get(timeout=0.05)
            except queue.Empty:
                continue
            if item is None:
                alive -= 1
                continue
            result, err = item
            if err is not None:
                raise err
            finished(*result)
    except BaseException:
        cancel.set()
        with lock:
            for ident in running:
                _interrupt_thread(ident)
        raise


#: How long (s) a Dask sweep waits for a worker when its cluster has none (the only one died
#: and its nanny did not bring one back) before it fails the chunks left: without it the
#: scheduler would hold them forever.
NO_WORKER_TIMEOUT = 60.0
#: How often (s) a Dask sweep checks that its cluster still has workers.
_DASK_POLL = 1.0

#: Kernels unpickled on a Dask worker, by their digest (a few sweeps at a time).
_KERNELS = {}


def _dask_chunk(payload, key, pts, k, n):
    """A chunk on a Dask worker: the kernel from its pickle (cached by digest)."""
    kernel = _KERNELS.get(key)
    if kernel is None:
        import cloudpickle
        kernel = cloudpickle.loads(payload)
        if len(_KERNELS) >= 8:
            _KERNELS.pop(next(iter(_KERNELS)))
        _KERNELS[key] = kernel
    return run_chunk(kernel, pts, k, n)


def _dask(client, kernel, grid, todo, bounds, finished, failed, what):
    import cloudpickle
    from dask.distributed import wait
    from distributed.scheduler import KilledWorker
    try:
        payload = cloudpickle.dumps(kernel)
    except Exception as err:
        raise TypeError(f"{what}: cannot be sent to the Dask workers (it does not pickle: {type(err).__name__}: "
                        f"{err})") from None
    key = hashlib.sha256(payload).hexdigest()
    run = uuid.uuid4().hex[:12]
    # a bounded window of tasks in flight: the scheduler holds a few per thread, not all
    window = max(64, 4 * sum(client.nthreads().values() or [1]))
    pending = iter(todo)
    of = {}

    def submit():
        k = next(pending, None)
        if k is None:
            return None
        start, stop = bounds(k)
        f = client.submit(_dask_chunk, payload, key, points(grid, start, stop), k, stop - start, pure=False,
                          key=f"stridemap-chunk-{run}-{k}")
        of[f.key] = k
        return f

    futures = set()
    try:
        for _ in range(window):
            f = submit()
            if f is None:
                break
            futures.add(f)
        idle_since = None
        while futures:
            try:
                done = wait(list(futures), timeout=_DASK_POLL, return_when="FIRST_COMPLETED").done
            except TimeoutError:
                done = ()
            if not done:
                # No chunk finished within the poll: a cluster that has had no worker for
                # NO_WORKER_TIMEOUT (the only one died and none came back) fails what is left.
                if client.nthreads():
                    idle_since = None
                    continue
                idle_since = idle_since or time.monotonic()
                if time.monotonic() - idle_since < NO_WORKER_TIMEOUT:
                    continue
                client.cancel(list(futures))
                text = (f"no Dask worker for {NO_WORKER_TIMEOUT:g} s (the cluster lost its workers and none "
                        "came back); not stored, a later run retries it")
                for f in futures:
                    failed(of.pop(f.key), text)
                futures.clear()
                for k in pending:
                    failed(k, text)
                break
            idle_since = None
            for f in done:
                futures.discard(f)
                k = of.pop(f.key)
                try:
                    result = f.result()
                except KilledWorker as err:
                    failed(k, f"KilledWorker: the workers running this chunk died ({err}); not stored, a later "
                              "run retries it")
                else:
                    finished(*result)
                f.release()
                nxt = submit()
                if nxt is not None:
                    futures.add(nxt)
    except BaseException:
        client.cancel(list(futures))
        raise


# --- the sweep ----------------------------------------------------------------------------------

def execute(kernel, grid, *, chunks, store, client, progress, threads, kind, parts, desc, what="fn",
            declared=None, bytes_per_point=0, layout=None, kept=()):
    """Runs ``kernel`` over the chunks of ``grid``: (data dict of flat arrays, status,
    message). ``parts`` (label -> object) with ``kind``, the grid and ``chunks`` make
    the store's fingerprint; ``declared`` (name -> (kind, shape)) fixes variables
    before any point runs; ``layout`` is kept in the store for labelling; the names in
    ``kept`` keep the kernel's values at failed points too (where others hold their fill
    value: a per-slot status that explains the failure)."""
    n = math.prod(len(v) for v in grid.values())
    nchunks = -(-n // chunks)
    check_memory(grid, n, nchunks, bytes_per_point + _bytes_per_point(
        {k: (kd, tuple(s), None) for k, (kd, s) in (declared or {}).items()}))
    results = Results(grid, n, chunks, declared, what, kept)
    st = None
    if store is not None:
        st = storage.Store(store, fingerprint(kind, grid, chunks, parts), grid, n, chunks, layout or {})
    bar = None
    try:
        if st is not None:
            results.load(st)
            for name in results.schema:   # declared variables a new store does not have yet
                if name not in st.variables:
                    st.define(name, results.schema[name][0], results.schema[name][1], results.data[name])
        todo = [k for k in range(nchunks) if st is None or not st.done[k]]

        def bounds(k):
            return k * chunks, min(n, (k + 1) * chunks)

        if progress:
            from tqdm.auto import tqdm
            bar = tqdm(total=n, desc=desc, unit="point", dynamic_ncols=True)
            bar.update(n - sum(b - a for a, b in map(bounds, todo)))
            bar.set_postfix_str(f"chunks {nchunks - len(todo)}/{nchunks}")
        count = [nchunks - len(todo)]

        def finished(k, d, s, m, store_it=True):
            start, stop = bounds(k)
            changed = results.take(k, start, stop, d, s, m)
            if st is not None and store_it:
                for name in changed:
                    st.define(name, results.schema[name][0], results.schema[name][1], results.data[name])
                st.write(k, start, stop, {name: results.data[name][start:stop] for name in results.schema},
                         results.status[start:stop], results.message[start:stop])
            count[0] += 1
            if bar is not None:
                bar.update(stop - start)
                bar.set_postfix_str(f"chunks {count[0]}/{nchunks}")

        def failed(k, text):
            start, stop = bounds(k)
            finished(k, {}, np.full(stop - start, 4, np.int64), [text] * (stop - start), store_it=False)

        if client is not None:
            _dask(client, kernel, grid, todo, bounds, finished, failed, what)
        elif todo:
            workers = min((os.cpu_count() or 1) if threads is None else threads, len(todo))
            if workers <= 1:
                _serial(kernel, grid, todo, bounds, finished)
            else:
                _threads(kernel, grid, todo, bounds, finished, workers)
    finally:
        if bar is not None:
            bar.close()
        if st is not None:
            st.close()
    return results.finish()
