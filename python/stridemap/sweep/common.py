"""What every sweep shares: the status codes of a point and how an exception maps to one,
the units of the quantities a sweep knows by name, the per-point result rows, the default
chunking, and the labelled ``xarray.Dataset`` of a finished (or stored) sweep."""
import json
import math

import numpy as np

from .. import _core
from .._util import engine
from .._util import validate as check
from .._util.store import STATUS as _STATUS
from ..gaits.search import NoGaitError

__all__ = ["STATUS", "CLASS_WIDTH", "UNITS", "status_of", "message_of", "result_row", "dataset", "default_chunks",
           "check_units"]

#: Status codes of a sweep point: 0 ok, 1 no_convergence, 2 stride_failed, 3
#: invalid_parameter, 4 error; for :func:`gaits` also 5 branch_lost (the continuation from
#: the neighbouring point lost the gait, no global search made here), 6 no_gait (a global
#: search at the point, :func:`~stridemap.find_gaits`, found no gait of the accepted
#: classes), 7 other_class (it found gaits of other classes only) and 8 no_branch
#: (``branches="all"``: a branch slot not in use).
STATUS = dict(_STATUS)

#: Width of the gait-class strings of :func:`gaits` (a class is its phase names joined).
CLASS_WIDTH = 256

#: Units of the quantities a sweep knows by name (``attrs["units"]`` of its variables): the
#: gait request, the leg angles of the built-in models' policies and the gait's own results.
#: A model's physical parameters carry their units themselves (``model.parameter_units()``,
#: declared with the parameters in C++): :func:`stridemap.sweep.gaits` adds them.
UNITS = dict(
    forward_speed="m/s", touchdown="rad", touchdown_angle="rad", touchdown_anterior="rad",
    touchdown_posterior="rad", touchdown_back="rad", touchdown_front="rad", theta_td_p="rad",
    theta_td_a="rad", period="s", energy="J", spectral_radius="1", eigenvalues="1",
    rho="1", rho_sampled="1")


def status_of(err):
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


def message_of(err):
    return f"{type(err).__name__}: {err}"


def result_row(r):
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


# --- labelling -----------------------------------------------------------------------------

def dataset(grid, data, status, message, layout):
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


def default_chunks(grid):
    """A line of the grid's last axis (the warm starts follow it), at most 64 points and
    at most an eighth of the points: the same on every machine, so that a default run
    gives the same values everywhere."""
    n = math.prod(len(v) for v in grid.values())
    return max(1, min(len(list(grid.values())[-1]), -(-n // 8), 64))


def check_units(units):
    if units is None:
        return {}
    if not isinstance(units, dict) or not all(isinstance(k, str) and isinstance(v, str) for k, v in units.items()):
        raise TypeError(f"units: expected a dict name -> unit (strings), got {check.show(units)}")
    return dict(units)
