"""The grid of a chunked evaluation (:mod:`.engine`): the checked grid and engine
arguments, the points of a chunk, the dtypes of their results, the memory they need and
the merged flat results (one entry per point)."""
import math
import os

import numpy as np

from . import store as storage
from . import validate as check
from .progress import check_progress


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
    progress = check_progress(progress)
    threads = None if threads is None else check.count("threads", threads, maximum=4096)
    return path, chunks, progress, threads


# --- points ---------------------------------------------------------------------------------

def points(grid, start, stop):
    """The grid points with flat (C-order) indices in [start, stop) as a dict of arrays."""
    shape = tuple(len(v) for v in grid.values())
    idx = np.unravel_index(np.arange(start, stop), shape)
    return {name: values[i] for (name, values), i in zip(grid.items(), idx)}


def label(pts, i):
    return ", ".join(f"{name}={float(v[i])!r}" for name, v in pts.items())


class Disagree(ValueError):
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
    (fill values where a point failed); {} when no point succeeded. ``Disagree`` for
    points with other names or shapes, or values no dtype holds together."""
    good = [(i, r) for i, r in enumerate(rows) if r is not None]
    if not good:
        return {}
    i0, r0 = good[0]
    for i, r in good[1:]:
        if set(r) != set(r0):
            raise Disagree(f"returned the names {sorted(r)} at {{b}} but {sorted(r0)} at {{a}}: every point must "
                            "return the same names", i0, i)
    out = {}
    for name in r0:
        values = [(i, np.asarray(r[name])) for i, r in good]
        shape, kind = values[0][1].shape, kind_of(values[0][1].dtype)
        for i, a in values[1:]:
            if a.shape != shape:
                raise Disagree(f"{name!r} has shape {a.shape} at {{b}} but {shape} at {{a}}: a name must have one "
                                "shape at every point", i0, i)
            k = promote(kind, kind_of(a.dtype))
            if k is None:
                raise Disagree(f"{name!r} is {kind_of(a.dtype) or a.dtype} at {{b}} but {kind} at {{a}}: no dtype "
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


def schema_bytes(schema):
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
        return "point " + label(points(self.grid, i, i + 1), 0)

    def _allocate(self, name, kind, shape, where):
        trial = {**self.schema, name: (kind, shape, where)}
        check_memory(self.grid, self.n, -(-self.n // self.chunks), schema_bytes(trial), what=self.what)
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
