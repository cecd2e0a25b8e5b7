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
import contextlib
import hashlib
import math
import os
import queue
import threading
import time
import uuid

import numpy as np

from .. import _core
from . import fingerprint as _fingerprint
from . import store as storage
from .grid import (Disagree, Results, check_engine, check_grid, check_memory, kind_of,
                   label, memory_limit, points, promote, schema_bytes, stack)
from .progress import progress as progress_bar

__all__ = ["check_grid", "check_engine", "check_memory", "kind_of", "promote", "points", "stack", "execute",
           "memory_limit", "stop_requested", "Results"]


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
    except Disagree as err:
        raise ValueError("the per-point results disagree: " + err.text.format(
            a="point " + label(pts, err.a), b="point " + label(pts, err.b))) from None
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
    check_memory(grid, n, nchunks, bytes_per_point + schema_bytes(
        {k: (kd, tuple(s), None) for k, (kd, s) in (declared or {}).items()}))
    results = Results(grid, n, chunks, declared, what, kept)
    st = None
    if store is not None:
        st = storage.Store(store, fingerprint(kind, grid, chunks, parts), grid, n, chunks, layout or {})
    bars = contextlib.ExitStack()
    try:
        if st is not None:
            results.load(st)
            for name in results.schema:   # declared variables a new store does not have yet
                if name not in st.variables:
                    st.define(name, results.schema[name][0], results.schema[name][1], results.data[name])
        todo = [k for k in range(nchunks) if st is None or not st.done[k]]

        def bounds(k):
            return k * chunks, min(n, (k + 1) * chunks)

        bar = bars.enter_context(progress_bar(progress, total=n, desc=desc, unit="point"))
        bar.update(n - sum(b - a for a, b in map(bounds, todo)))   # the points a store held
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
        bars.close()   # the bar, closed on every exit (an error, Ctrl-C)
        if st is not None:
            st.close()
    return results.finish()
