"""``sweep.run``: a function of named scalars over a grid of their values."""
import numpy as np

from .._util import engine
from .._util import validate as check
from .common import check_units, dataset, default_chunks, message_of, result_row, status_of

__all__ = ["run"]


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
                out.append(result_row(self.fn(**{k: float(v[i]) for k, v in points.items()})))
            except (KeyboardInterrupt, SystemExit):
                raise
            except Exception as err:  # a failing point is recorded, never fatal
                out.append(None)
                status[i], message[i] = status_of(err), message_of(err)
        return engine.stack(out, status), status, message


def run(fn, grid, *, store=None, client=None, chunks=None, progress=None, threads=None, units=None):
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

    Parameters
    ----------
    fn : callable
        ``fn(**point) -> dict`` of numbers or arrays.
    grid : dict of array_like
        1-D arrays of the swept quantities (their units in :data:`UNITS` or ``units``).
    store : str, optional
        Path of a zarr store: the run is resumable.
    client : dask.distributed.Client, optional
        Run each chunk as a Dask task.
    chunks : int, optional
        Points per chunk.
    progress : bool or None, optional
        A bar of the grid points done, updated as each chunk completes (on Dask too);
        None shows it in a terminal or a notebook only (docs/progress.md).
    threads : int, optional
        Threads of the in-process pool.
    units : dict, optional
        ``{name: unit}`` for the results and the grid.

    Returns
    -------
    xarray.Dataset
        A dimension per grid entry, a variable per result, ``status`` and ``message``.

    Raises
    ------
    TypeError, ValueError
        A bad argument, or a grid too large for memory, before any point runs.

    Examples
    --------
    >>> import stridemap as sm
    >>> ds = sm.sweep.run(lambda a, b: {"s": a + b}, {"a": [1.0, 2.0], "b": [10.0]}, progress=False)
    >>> ds.s.values.tolist(), ds.status.values.tolist()
    ([[11.0], [12.0]], [[0], [0]])
    """
    if not callable(fn):
        raise TypeError(f"fn: expected a function, got {check.show(fn)} ({type(fn).__name__})")
    grid = engine.check_grid(grid)
    store, chunks, progress, threads = engine.check_engine(store=store, client=client, chunks=chunks,
                                                           progress=progress, threads=threads)
    units = check_units(units)
    chunks = default_chunks(grid) if chunks is None else chunks
    layout = dict(attrs=dict(chunks=chunks, sweep=engine.describe("run", grid, chunks)), units=units)
    data, status, message = engine.execute(
        _FunctionKernel(fn), grid, chunks=chunks, store=store, client=client, progress=progress, threads=threads,
        kind="run", parts={"function": fn}, desc="sweep", what="fn", layout=layout)
    return dataset(grid, data, status, message, layout)


#: find_gait's own options (the others go to ReturnMap).
