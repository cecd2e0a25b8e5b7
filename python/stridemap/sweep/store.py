"""``sweep.open_store``: the labelled Dataset of a sweep's store, finished or not."""
import numpy as np

from .._util.store import read as _read_store
from .common import dataset

__all__ = ["open_store"]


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
    return dataset(grid, data, status, message, layout)
