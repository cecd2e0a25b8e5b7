"""The resumable store of a sweep: a zarr group with one writer at a time, verified
whenever it is opened.

Layout (store format 2; zarr format 3, zarr-python 3): the points flattened (dimension
``point``), cut into zarr chunks of ``chunks`` points, so that a chunk of the sweep is
one file per array: ``status`` (int64, -1 not computed), ``message`` (strings), one
array per result variable, ``done`` (one bool per chunk of the sweep, in zarr chunks of
FLAG_BLOCK flags) and ``grid_<name>`` (the grid, 1-D). Every array is Zstd-compressed with its
checksum, and written with its empty chunks (a chunk of fill values is a file too), so
that a missing file is always a missing chunk. The group's attributes hold the format,
the fingerprint (one digest per part of the sweep: kind, grid, chunks, function or
model and options), the grid's names, the variables' dtypes and shapes, and how the
Dataset is labelled.

Writing a chunk writes its arrays and then its flag in ``done`` (zarr writes each file
to a temporary name and renames it, so a file is whole or absent). A chunk counts as
stored only when its flag is set and every array's chunk is present and readable with
status codes in it; anything else is recomputed by the next run (a
:class:`StoreRepairWarning` names the chunks and what was wrong) and refused by
:func:`read` (``ValueError`` naming them). A store whose metadata cannot be read is
refused by both, in words that name the store and what is wrong.

One writer at a time: the writer holds an exclusive ``flock`` on ``<store>.lock``
(beside the store, with its pid, host, start time and command) from before the store
is opened until the sweep ends. The kernel releases it when the writer dies, however
it dies, so a killed writer's lock is stale and taken over; a second writer while the
first runs is refused with :class:`StoreLockedError` naming the first. Where ``fcntl``
is missing the lock file is created exclusively (``O_EXCL``) and a lock whose process
is gone from this host is stale.
"""
import hashlib
import json
import os
import shutil
import warnings

import numpy as np

from .lock import StoreLockedError, WriterLock

__all__ = ["StoreLockedError", "StoreRepairWarning", "Store", "check_path", "check_name", "grid_digest",
           "read", "FORMAT", "RESERVED"]

#: Store format: 2 is this layout (format 1 had no lock, verification or layout attributes).
FORMAT = 2
#: Names the store keeps for itself (and the prefix of the grid's arrays).
RESERVED = ("status", "message", "done")
GRID_PREFIX = "grid_"
#: Chunks of the sweep per zarr chunk of ``done``: a flag is written by rewriting its
#: block (from the flags in memory), and a resume reads one file per block.
FLAG_BLOCK = 256
#: Status codes of a sweep point (stridemap.sweep.STATUS). For sweep.gaits: 5, the
#: continuation from the neighbouring point lost the gait (no global search made there);
#: 6, a global search at the point (find_gaits) found no gait of the accepted classes; 7,
#: it found gaits of other classes only; 8 (branches="all"), a branch slot not in use.
STATUS = {0: "ok", 1: "no_convergence", 2: "stride_failed", 3: "invalid_parameter", 4: "error",
          5: "branch_lost", 6: "no_gait", 7: "other_class", 8: "no_branch"}
#: The status codes a stored point may hold.
STATUS_CODES = tuple(STATUS)
_KEYS = ("stridemap_fingerprint", "stridemap_parts", "stridemap_sweep", "stridemap_grid", "stridemap_points",
         "stridemap_chunks", "stridemap_variables", "stridemap_layout")


#: What the parts of a fingerprint are, in the words of a refusal.
_GLOSS = {"kind": "kind of sweep", "grid": "grid (names or values)",
          "function": "function (its code, defaults, closure values or a global it reads)"}


class StoreRepairWarning(UserWarning):
    """Stored chunks were damaged or incomplete and are being recomputed."""


def _zarr():
    import zarr
    if int(zarr.__version__.split(".")[0]) < 3:
        raise ImportError(f"stridemap.sweep needs zarr >= 3 (the format-3 API), found {zarr.__version__}")
    return zarr


# --- arguments ------------------------------------------------------------------------------

def check_path(store):
    """``store`` as a path string: ``TypeError`` for a value that is not a path,
    ``ValueError`` for an empty path or one naming something other than a directory."""
    if not isinstance(store, (str, os.PathLike)):
        raise TypeError(f"store: expected a path (str or os.PathLike) of a zarr directory, got {store!r} "
                        f"({type(store).__name__})")
    path = os.fspath(store)
    if not isinstance(path, str):
        raise TypeError(f"store: expected a text path, got {path!r}")
    if not path.strip():
        raise ValueError(f"store: empty path {path!r} (give the directory of the store, e.g. 'atlas.zarr')")
    if "\0" in path:
        raise ValueError(f"store: the path {path!r} holds a NUL character")
    if os.path.exists(path) and not os.path.isdir(path):
        raise ValueError(f"store: {path!r} is a file, not a sweep store (a zarr directory)")
    return path


def check_name(what, name):
    """A variable or grid name that the store can hold as an array name: ``ValueError``
    for '', a '/', '\\' or NUL, '.', '..', a leading '.' or '__' (zarr keeps those).
    ``what`` starts the message ("grid: the name")."""
    if not isinstance(name, str):
        raise TypeError(f"{what} {name!r} is not a string ({type(name).__name__})")
    if name == "":
        raise ValueError(f"{what} '' is empty")
    if "/" in name or "\\" in name or "\0" in name:
        raise ValueError(f"{what} {name!r} holds a '/', '\\' or NUL (names are array names in the store)")
    if name.startswith(".") or name.startswith("__"):
        raise ValueError(f"{what} {name!r} starts with '.' or '__' (reserved by zarr)")
    return name


def grid_digest(grid):
    """SHA-256 of the grid's names, order and values."""
    h = hashlib.sha256()
    for name, values in grid.items():
        h.update(name.encode() + b"\0")
        a = np.ascontiguousarray(values, dtype="<f8")
        h.update(len(a).to_bytes(8, "little") + a.tobytes())
    return h.hexdigest()


# --- metadata ---------------------------------------------------------------------------------

def _read_attrs(path):
    """The stridemap attributes of the store at ``path`` (an existing, non-empty
    directory), or ``ValueError`` saying what is wrong with them."""
    meta = os.path.join(path, "zarr.json")
    if not os.path.exists(meta):
        raise ValueError(f"store: {path!r} is not a stridemap sweep store (a directory without zarr metadata, "
                         "zarr.json): give a new path or an empty directory")
    try:
        with open(meta, encoding="utf-8") as f:
            doc = json.load(f)
    except (OSError, UnicodeDecodeError, ValueError) as err:
        raise ValueError(f"store: {path!r} is damaged: its metadata file zarr.json cannot be read ({err}); "
                         "the sweep it holds cannot be identified: delete the store to start again") from None
    if not isinstance(doc, dict) or doc.get("node_type") != "group" or not isinstance(doc.get("attributes", {}), dict):
        raise ValueError(f"store: {path!r} is not a stridemap sweep store (its zarr.json is not a zarr group's)")
    attrs = doc.get("attributes", {})
    if "stridemap_store" not in attrs:
        if "stridemap_fingerprint" in attrs:
            raise ValueError(f"store: {path!r} was written by an older stridemap (store format 1, without "
                             "verification): it cannot be resumed or read; delete it and run the sweep again")
        raise ValueError(f"store: {path!r} is a zarr group but not a stridemap sweep store (no stridemap attributes)")
    if attrs["stridemap_store"] != FORMAT:
        raise ValueError(f"store: {path!r} has store format {attrs['stridemap_store']!r}; this stridemap reads "
                         f"format {FORMAT}")
    missing = [k for k in _KEYS if k not in attrs]
    if missing:
        raise ValueError(f"store: {path!r} is damaged: its attributes lack {', '.join(map(repr, missing))}; "
                         "delete the store to start again")
    return attrs


def _chunk_key(arr, k):
    return arr.metadata.encode_chunk_key((k,) + (0,) * (arr.ndim - 1))


def _expected(name, variables, n, chunks, nchunks):
    """(shape, zarr chunks, dtype string) an array of the store must have."""
    if name == "status":
        return (n,), (chunks,), "int64"
    if name == "message":
        return (n,), (chunks,), "str"
    if name == "done":
        return (nchunks,), (min(nchunks, FLAG_BLOCK),), "bool"
    v = variables[name]
    shape = tuple(v["shape"])
    return (n, *shape), (chunks, *shape), v["dtype"]


def _dtype_matches(arr, dtype):
    if dtype == "str":
        return np.dtype(arr.dtype).kind in "TUO"
    return np.dtype(arr.dtype) == np.dtype(dtype)


def fill_value(dtype):
    """The value of a point without a result: NaN (complex NaN) for floating arrays,
    '' for strings, 0 or False otherwise."""
    if dtype == "str":
        return ""
    dtype = np.dtype(dtype)
    if dtype.kind == "c":
        return complex(np.nan, 0.0)
    if dtype.kind == "f":
        return np.nan
    return dtype.type(0).item()


def _create(group, name, shape, chunks, dtype):
    zarr = _zarr()
    return group.create_array(name, shape=shape, chunks=chunks, dtype=str if dtype == "str" else dtype,
                              fill_value=fill_value(dtype),
                              compressors=zarr.codecs.ZstdCodec(level=0, checksum=True),
                              config={"write_empty_chunks": True}, overwrite=True)


def _chunk_words(problems, chunks, n, limit=8):
    """'chunk 1 (points 8-15): 'y' missing; ...' for a dict chunk -> [reasons]."""
    words = []
    for k in sorted(problems)[:limit]:
        lo, hi = k * chunks, min(n, (k + 1) * chunks) - 1
        words.append(f"chunk {k} (points {lo}-{hi}): {', '.join(problems[k])}")
    more = len(problems) - limit
    return "; ".join(words) + (f"; and {more} more chunks" if more > 0 else "")


class _Verified:
    """What the arrays of a store hold: the chunks whose flag is set and whose every
    array's chunk is present and readable (``done``), the arrays read, and what is
    wrong elsewhere."""

    def __init__(self, path, group, variables, n, chunks, nchunks):
        self.path, self.group = path, group
        self.n, self.chunks, self.nchunks = n, chunks, nchunks
        self.arrays, self.values = {}, {}
        self.broken = {}     # array name -> what is wrong with it as a whole
        self.problems = {}   # chunk -> [what is wrong with it]
        self.unreadable = {}  # array name -> {chunk: error}
        names = ["done", "status", "message", *variables]
        for name in names:
            self._open(name, variables)
        flags = self._read("done")
        if flags is None:
            self.done = np.zeros(nchunks, bool)
        else:
            self.done = np.asarray(flags, bool).copy()
            block = self.arrays["done"].chunks[0]
            for b in self.unreadable.get("done", ()):   # a zarr chunk of FLAG_BLOCK flags
                for k in range(b * block, min(nchunks, (b + 1) * block)):
                    self.done[k] = False
                    self.problems.setdefault(k, []).append("its done flag is unreadable")
        for name in names[1:]:
            a = self._read(name)
            for k in np.flatnonzero(self.done):
                if name in self.broken:
                    self.problems.setdefault(k, []).append(f"{name!r} {self.broken[name]}")
                elif not os.path.exists(os.path.join(path, name, _chunk_key(self.arrays[name], k))):
                    self.problems.setdefault(k, []).append(f"{name!r} missing")
                elif k in self.unreadable.get(name, ()):
                    self.problems.setdefault(k, []).append(f"{name!r} unreadable ({self.unreadable[name][k]})")
            if a is not None:
                self.values[name] = a
        st = self.values.get("status")
        for k in np.flatnonzero(self.done):
            if k in self.problems or st is None:
                continue
            s = st[k * chunks:min(n, (k + 1) * chunks)]
            bad = s[~np.isin(s, STATUS_CODES)]
            if bad.size:
                self.problems.setdefault(k, []).append(f"'status' holds {bad[0]}, not a status code")
        for k in self.problems:
            self.done[k] = False

    def _open(self, name, variables):
        shape, chunks, dtype = _expected(name, variables, self.n, self.chunks, self.nchunks)
        try:
            arr = self.group[name]
        except KeyError:
            self.broken[name] = "missing"
            return
        except Exception as err:  # unreadable metadata: JSON, codec or schema errors
            self.broken[name] = f"damaged (its metadata: {type(err).__name__}: {err})"
            return
        if not hasattr(arr, "shape") or tuple(arr.shape) != shape or tuple(arr.chunks) != chunks \
                or not _dtype_matches(arr, dtype):
            got = f"shape {getattr(arr, 'shape', None)}, chunks {getattr(arr, 'chunks', None)}, " \
                  f"dtype {getattr(arr, 'dtype', None)}"
            self.broken[name] = f"damaged (its metadata says {got}; expected shape {shape}, chunks {chunks}, " \
                                f"dtype {dtype})"
            return
        # the write configuration is not stored: every chunk is written, even one of fill values
        self.arrays[name] = arr.with_config({"write_empty_chunks": True})

    def _read(self, name):
        """The whole array (unreadable zarr chunks as fill values, their indices in
        ``unreadable``), or None where the array is broken."""
        arr = self.arrays.get(name)
        if arr is None:
            return None
        try:
            return np.asarray(arr[:])
        except Exception:  # a damaged chunk: find which, chunk by chunk
            pass
        strings = np.dtype(arr.dtype).kind in "TUO"
        out = np.full(arr.shape, "" if strings else arr.fill_value, dtype=object if strings else arr.dtype)
        step = arr.chunks[0]
        for k in range(-(-arr.shape[0] // step)):
            sl = slice(k * step, min(arr.shape[0], (k + 1) * step))
            try:
                out[sl] = np.asarray(arr[sl])
            except Exception as err:
                self.unreadable.setdefault(name, {})[k] = f"{type(err).__name__}: {err}"
        return out

    def describe(self):
        return _chunk_words(self.problems, self.chunks, self.n)


def _strings(a):
    """The elements of a string array of any shape, flattened, as Python strings."""
    return [str(x) for x in np.asarray(a).ravel().tolist()]


# --- the writer ---------------------------------------------------------------------------------

class Store:
    """A sweep's store opened for writing: locked, created or checked against the
    sweep's fingerprint, verified. ``done`` (bool per chunk) and ``loaded`` (status,
    message and the variables' full arrays) are what it holds; :meth:`write` adds a
    chunk; :meth:`define` creates or widens a variable; :meth:`close` releases the lock."""

    def __init__(self, path, fingerprint, grid, n, chunks, layout):
        self.path, self.n, self.chunks = path, n, chunks
        self.nchunks = -(-n // chunks)
        self.lock = WriterLock(path)
        self.lock.acquire()
        try:
            self._open(fingerprint, grid, layout)
        except BaseException:
            self.lock.release()
            raise

    def _open(self, fingerprint, grid, layout):
        zarr = _zarr()
        digest, parts, description = fingerprint
        if os.path.isdir(self.path) and os.listdir(self.path):
            attrs = _read_attrs(self.path)
            self._compare(attrs, digest, parts, description)
            try:
                self.group = zarr.open_group(self.path, mode="r+")
            except Exception as err:
                raise ValueError(f"store: {self.path!r} is damaged: zarr cannot open it ({type(err).__name__}: "
                                 f"{err}); delete it to start again") from None
            self.variables = {k: dict(v) for k, v in attrs["stridemap_variables"].items()}
            self._verify(grid)
        else:
            # the group and its attributes in one write: a store killed while it is
            # created is a store without arrays, which the next run completes
            self.group = zarr.open_group(self.path, mode="w", attributes=dict(
                stridemap_store=FORMAT, stridemap_fingerprint=digest, stridemap_parts=parts,
                stridemap_sweep=description, stridemap_grid=list(grid), stridemap_points=self.n,
                stridemap_chunks=self.chunks, stridemap_variables={}, stridemap_layout=layout))
            self.variables = {}
            for name, values in grid.items():
                _create(self.group, GRID_PREFIX + name, (len(values),), (len(values),), "float64")[:] = values
            self.arrays = {name: _create(self.group, name, *_expected(name, {}, self.n, self.chunks, self.nchunks))
                           for name in ("status", "message", "done")}
            self.done = np.zeros(self.nchunks, bool)
            self.loaded = {}

    def _compare(self, attrs, digest, parts, description):
        stored = attrs["stridemap_parts"] if isinstance(attrs["stridemap_parts"], dict) else {}
        if attrs["stridemap_fingerprint"] == digest and stored == parts:
            return
        differ = [p for p in parts if stored.get(p) != parts[p]] + [p for p in stored if p not in parts]
        words = ", ".join(_GLOSS.get(p, p) for p in differ) or "fingerprint"
        raise ValueError(f"store: {self.path!r} holds another sweep ({attrs['stridemap_sweep']}); this one "
                         f"({description}) differs in its {words}: use another store, or delete this one to "
                         "start again")

    def _verify(self, grid):
        v = _Verified(self.path, self.group, self.variables, self.n, self.chunks, self.nchunks)
        repaired = []
        for name in ("status", "message", "done"):
            if name in v.broken:
                self._drop(name)
                v.arrays[name] = _create(self.group, name, *_expected(name, {}, self.n, self.chunks, self.nchunks))
                repaired.append(f"{name!r} {v.broken[name]}: recreated")
        for name in list(self.variables):
            if name in v.broken:
                self._drop(name)
                v.arrays[name] = _create(self.group, name, *_expected(name, self.variables, self.n, self.chunks,
                                                                         self.nchunks))
                repaired.append(f"{name!r} {v.broken[name]}: recreated")
        for name, values in grid.items():
            try:
                ok = np.array_equal(np.asarray(self.group[GRID_PREFIX + name][:]), values)
            except Exception:
                ok = False
            if not ok:
                self._drop(GRID_PREFIX + name)
                _create(self.group, GRID_PREFIX + name, (len(values),), (len(values),), "float64")[:] = values
                repaired.append(f"'{GRID_PREFIX}{name}' damaged: rewritten")
        self.arrays = v.arrays
        self.done = v.done
        if v.problems:   # clear the flags of the chunks to recompute
            self.arrays["done"][:] = self.done
        self.loaded = {name: a for name, a in v.values.items() if name != "done"}
        if "message" in self.loaded:
            self.loaded["message"] = _strings(self.loaded["message"])
        if v.problems or repaired:
            what = "; ".join(filter(None, [v.describe(), "; ".join(repaired)]))
            warnings.warn(StoreRepairWarning(
                f"store: {self.path!r} is damaged: {what}. Recomputing the {len(v.problems)} chunks concerned "
                f"({int(self.done.sum())} of {self.nchunks} chunks are stored intact)"), stacklevel=4)

    def _drop(self, name):
        try:
            del self.group[name]
        except Exception:  # the node's metadata is unreadable: remove its directory
            shutil.rmtree(os.path.join(self.path, name), ignore_errors=True)

    def define(self, name, dtype, shape, full):
        """Creates variable ``name`` (or recreates it with a wider ``dtype``), writing
        ``full`` (the values of every point, fill values where none) into the chunks
        already stored, so that every stored chunk has every array."""
        self.variables[name] = dict(dtype=dtype, shape=list(shape))
        self.group.attrs.update(stridemap_variables=self.variables)
        if name in self.arrays:
            self._drop(name)
        arr = _create(self.group, name, *_expected(name, self.variables, self.n, self.chunks, self.nchunks))
        self.arrays[name] = arr
        ks = np.flatnonzero(self.done)
        if ks.size:   # runs of consecutive stored chunks, one write each
            breaks = np.flatnonzero(np.diff(ks) != 1)
            for a, b in zip(np.r_[ks[0], ks[breaks + 1]], np.r_[ks[breaks], ks[-1]]):
                lo, hi = a * self.chunks, min(self.n, (b + 1) * self.chunks)
                arr[lo:hi] = full[lo:hi]

    def write(self, k, start, stop, data, status, message):
        """Chunk ``k``: its arrays, then its flag."""
        for name, a in data.items():
            self.arrays[name][start:stop] = a
        self.arrays["status"][start:stop] = status
        self.arrays["message"][start:stop] = np.array(list(message), dtype=str)
        self.done[k] = True
        lo = k - k % FLAG_BLOCK
        hi = min(self.nchunks, lo + FLAG_BLOCK)
        self.arrays["done"][lo:hi] = self.done[lo:hi]

    def close(self):
        self.lock.release()


# --- the reader -----------------------------------------------------------------------------------

def read(store):
    """(grid, data, status, message, layout, description) of a store, without
    computing: the chunks not stored read as status -1, message '' and fill values.
    ``ValueError`` naming the store and what is wrong for a missing, foreign or damaged
    store."""
    zarr = _zarr()
    path = check_path(store)
    if not os.path.exists(path):
        raise ValueError(f"store: no such store {path!r}")
    if not os.listdir(path):
        raise ValueError(f"store: {path!r} is an empty directory, not a sweep store")
    attrs = _read_attrs(path)
    try:
        group = zarr.open_group(path, mode="r")
    except Exception as err:
        raise ValueError(f"store: {path!r} is damaged: zarr cannot open it ({type(err).__name__}: {err})") from None
    grid = {}
    for name in attrs["stridemap_grid"]:
        try:
            values = np.asarray(group[GRID_PREFIX + name][:], dtype=float)
        except Exception as err:
            raise ValueError(f"store: {path!r} is damaged: its grid array '{GRID_PREFIX}{name}' cannot be read "
                             f"({type(err).__name__}: {err})") from None
        grid[name] = values
    if grid_digest(grid) != attrs["stridemap_parts"].get("grid"):
        raise ValueError(f"store: {path!r} is damaged: its grid arrays do not match its fingerprint")
    n, chunks = attrs["stridemap_points"], attrs["stridemap_chunks"]
    if n != int(np.prod([len(v) for v in grid.values()])) or not isinstance(chunks, int) or chunks < 1:
        raise ValueError(f"store: {path!r} is damaged: {n} points in chunks of {chunks} do not fit its grid")
    nchunks = -(-n // chunks)
    variables = attrs["stridemap_variables"]
    v = _Verified(path, group, variables, n, chunks, nchunks)
    if v.problems or "done" in v.broken:
        what = v.describe() if v.problems else f"'done' {v.broken['done']}"
        raise ValueError(f"store: {path!r} is damaged: {what}. Run the same sweep with this store to recompute "
                         "the chunks concerned")
    stored = np.repeat(v.done, chunks)[:n]
    status = np.where(stored, v.values["status"], -1).astype(np.int64)
    message = [m if s else "" for m, s in zip(_strings(v.values["message"]), stored)]
    data = {}
    for name, spec in variables.items():
        a = v.values[name]
        fill = fill_value(spec["dtype"])
        if spec["dtype"] == "str":
            a = np.array(_strings(a), dtype=object).reshape(a.shape)
        a[~stored] = fill
        data[name] = a
    return grid, data, status, message, attrs["stridemap_layout"], attrs["stridemap_sweep"]
