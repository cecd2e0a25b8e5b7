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
Layout and checks: ``stridemap/_util/store.py``; docs/sweeps.md.
"""
from .._util.store import StoreLockedError, StoreRepairWarning
from .common import CLASS_WIDTH, STATUS, UNITS
from .run import run
from .gaits import gaits
from .store import open_store

__all__ = ["gaits", "run", "open_store", "STATUS", "UNITS", "CLASS_WIDTH", "StoreLockedError", "StoreRepairWarning"]
