"""Hostile arguments of sm.sweep.run, sm.sweep.gaits and sm.sweep.open_store.

Each draw takes a valid call and makes one argument invalid: a value of the wrong kind,
out of range, a name that no option knows, a grid that is not one, a path that is not a
store, a store damaged in one of the ways test_sweep_store.py repairs. The call runs in
the sandbox worker (sandbox.py, as test_robustness.py): it must return or raise a
documented exception, never hang or crash. And since every draw is invalid, it must be
refused with a TypeError or ValueError whose message names the argument (for a damaged
store: the store). The fraction of draws so refused is measured per target (NAMED) and
test_invalid_draws_are_refused_naming_the_argument asserts at least 95 % of each;
the session's summary prints them.

The "ci" profile (conftest.py) is derandomised: the same draws every run.
"""
import math
import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import Phase, event, given, settings
from hypothesis import strategies as st

import stridemap as sm
import sweep_points
from sandbox import describe

pytest.importorskip("xarray")
pytest.importorskip("zarr")

NO_SHRINK = (Phase.explicit, Phase.reuse, Phase.generate)
#: Wall-clock limit of one call in the worker, s: a refused call takes milliseconds; an
#: accepted one (a validation gap) runs one gait, seconds.
LIMIT = 60.0
#: Least fraction of invalid draws refused naming their argument, per target.
MINIMUM = 0.95

#: Per target: for each invalid draw, whether it was refused naming the argument.
NAMED = {}

NAN, INF = float("nan"), float("inf")

# -- the calls (module-level: the sandbox sends them by reference) ----------------------------------

RUN_BASE = dict(grid={"x": [1.0, 2.0], "y": [0.5]}, progress=False, chunks=1)
GAIT_BASE = dict(grid={"forward_speed": [1.2], "touchdown_anterior": [0.20], "touchdown_posterior": [0.26]},
                 progress=False, chunks=1)


def call_run(change):
    kw = dict(RUN_BASE, fn=sweep_points.closed_form)
    kw.update(change)
    ds = sm.sweep.run(kw.pop("fn"), kw.pop("grid"), **kw)
    return f"a Dataset of sizes {dict(ds.sizes)}"


def call_gaits(change):
    kw = dict(GAIT_BASE, model=sm.models.Bounding)
    kw.update(change)
    ds = sm.sweep.gaits(kw.pop("model"), kw.pop("grid"), **kw)
    return f"a Dataset of sizes {dict(ds.sizes)}"


def call_open_store(path):
    ds = sm.sweep.open_store(path)
    return f"a Dataset of sizes {dict(ds.sizes)}"


# -- strategies -------------------------------------------------------------------------------------

def _values(*vs):
    return st.sampled_from(list(vs))


#: Values that no grid axis is.
bad_axis = _values([], [NAN], [1.0, INF], [-INF], [1j, 2.0], [True, False], ["a", "b"], [[1.0, 2.0]], None, "abc",
                   [1.0, None], {}, {1.0}, b"12", [np.datetime64("2020-01-01")], np.array([1.0, 2.0], dtype=object),
                   [1.0, "2"])
#: Names that no grid axis has.
bad_name = _values("", "a/b", "__x", ".x", "a\\b", "x\0", 1, None, 2.5, ("x",))


def bad_grid(valid):
    """A grid built from ``valid`` with one axis, or its name, or the whole made invalid."""
    names = sorted(valid)
    return st.one_of(
        _values(None, 1.0, "x", [1.0], (1.0,), {}, set()),
        st.tuples(st.sampled_from(names), bad_axis).map(lambda t: {**valid, t[0]: t[1]}),
        st.tuples(st.sampled_from(names), bad_name).map(
            lambda t: {**{k: v for k, v in valid.items() if k != t[0]}, t[1]: valid[t[0]]}),
    )


ENGINE = [
    ("chunks", _values(0, -1, 2.5, "2", True, 2 ** 40, NAN, [1])),
    ("threads", _values(0, -1, 1.5, "2", True, 10 ** 6, [2])),
    ("progress", _values("yes", 1, 0.5, "True", [True])),
    ("client", _values("tcp://127.0.0.1:8786", 1, 2.5, [1])),
    ("store", _values("", 123, 2.5, b"s.zarr", [], True, "<file>", "<foreign>", "<damaged>", "<format 1>")),
]

RUN_ARGS = ENGINE + [
    ("fn", _values(None, 1, "f", 2.5, [sweep_points.closed_form], {})),
    ("grid", bad_grid(RUN_BASE["grid"])),
    ("units", _values("m", {1: "m"}, {"x": 1}, ["m"], 3)),
]

GAIT_ARGS = ENGINE + [
    ("model", _values(None, 1, "Bounding", object, np.float64, [sm.models.Bounding])),
    ("grid", bad_grid(GAIT_BASE["grid"])),
    ("grid", _values({"forward_speed": [1.2], "touchdown_anterior": [0.2]},
                     {**GAIT_BASE["grid"], "stifness": [7000.0]}, {**GAIT_BASE["grid"], "touchdown": [0.2]})),
    ("policy", _values(1, "x", 2.5, [1])),
    ("section", _values("nowhere", 1, 2.5, ["anterior_touchdown"])),
    ("extra", _values(1, "x", [1])),
    ("tol", _values(-1.0, 0.0, NAN, INF, "a", None, True, 1j)),
    ("rtol", _values(-1.0, 0.0, NAN, "a", True, None)),
    ("atol", _values(-1e-9, 0.0, INF, "1e-9")),
    ("integrator", _values("euler", 1, None, "DOP853")),
    ("max_points", _values(0, 1, -5, 1.5, "10", True, 2 ** 40)),
    ("max_steps", _values(0, -1, 2.5, None)),
    ("max_events", _values(0, "a", -3)),
    ("max_phase_time", _values(0.0, -1.0, NAN)),
    ("max_step", _values(-1.0, NAN, "0")),
    ("confirm_failures", _values("maybe", 1, None, True)),
]

#: Stores that open_store must refuse, by what is wrong (made by the stores fixture).
STORES = ["<none>", "<int>", "<float>", "<empty path>", "<bytes>", "<list>", "<file>", "<foreign>", "<empty dir>",
          "<missing>", "<damaged>", "<attrs>", "<format 1>", "<chunk deleted>", "<chunk garbled>", "<array deleted>",
          "<array metadata>", "<grid garbled>", "<zarr array>"]


def unknown_keyword():
    return st.tuples(st.text("abcdefghijklmnopqrstuvwxyz_", min_size=1, max_size=8).map(lambda s: "zz" + s),
                     _values(1, None, "all", 0.5))


def draws(args):
    """(argument name as the message must show it, {argument: value}) of one invalid draw."""
    by_argument = [st.tuples(st.just(name), values).map(lambda t: (t[0], {t[0]: t[1]})) for name, values in args]
    by_keyword = unknown_keyword().map(lambda t: (t[0], {t[0]: t[1]}))
    return st.one_of(*by_argument, by_keyword)


# -- stores ----------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def stores(tmp_path_factory):
    """Placeholder -> value: paths of things that are not sweep stores or are damaged ones."""
    import json
    import shutil

    import zarr
    root = tmp_path_factory.mktemp("fuzz-stores")

    def made(name):
        path = root / name
        sm.sweep.run(sweep_points.closed_form, {"x": [0.0, 1.0, 4.0, 9.0], "y": [0.5]}, chunks=2, progress=False,
                     store=path)
        return path

    def attrs(path, drop):
        doc = json.loads((path / "zarr.json").read_text())
        doc["attributes"].pop(drop)
        (path / "zarr.json").write_text(json.dumps(doc))
        return path

    def garble(path):
        data = bytearray(path.read_bytes())
        for i in range(len(data) // 2, len(data)):
            data[i] ^= 0x5A
        path.write_bytes(bytes(data))

    (root / "file.txt").write_text("not a store")
    (root / "foreign").mkdir()
    (root / "foreign" / "data.csv").write_text("1,2")
    (root / "empty").mkdir()
    out = {"<none>": None, "<int>": 123, "<float>": 2.5, "<empty path>": "", "<bytes>": b"s.zarr", "<list>": [],
           "<file>": root / "file.txt", "<foreign>": root / "foreign", "<empty dir>": root / "empty",
           "<missing>": root / "missing.zarr"}
    p = made("damaged")
    (p / "zarr.json").write_text("{not json")
    out["<damaged>"] = p
    out["<attrs>"] = attrs(made("attrs"), "stridemap_grid")
    out["<format 1>"] = attrs(made("format1"), "stridemap_store")
    p = made("chunk-deleted")
    os.remove(p / "root" / "c" / "1")
    out["<chunk deleted>"] = p
    p = made("chunk-garbled")
    garble(p / "total" / "c" / "0")
    out["<chunk garbled>"] = p
    p = made("array-deleted")
    shutil.rmtree(p / "status")
    out["<array deleted>"] = p
    p = made("array-metadata")
    (p / "total" / "zarr.json").write_text("[")
    out["<array metadata>"] = p
    p = made("grid-garbled")
    garble(p / "grid_x" / "c" / "0")
    out["<grid garbled>"] = p
    zarr.create_array(str(root / "array.zarr"), shape=(3,), dtype="f8")
    out["<zarr array>"] = root / "array.zarr"
    return {k: (str(v) if isinstance(v, Path) else v) for k, v in out.items()}


def _resolve(change, stores):
    return {k: (stores[v] if isinstance(v, str) and v in stores else v) for k, v in change.items()}


def _check(sandbox, target, name, fn, arg):
    out = sandbox.run(fn, arg, timeout=LIMIT)
    assert out[0] in ("returned", "raised"), f"{fn.__name__}({arg!r}): {describe(out)}"
    named = out[0] == "raised" and out[1] in ("TypeError", "ValueError") and name in out[2]
    event("named" if named else f"not named: {describe(out)[:80]}")
    NAMED.setdefault(target, []).append((named, name, repr(arg)[:120], describe(out)[:160]))


# -- the targets -----------------------------------------------------------------------------------

@settings(max_examples=150, deadline=None, phases=NO_SHRINK)
@given(draw=draws(RUN_ARGS))
def test_run_invalid_arguments(sandbox, stores, draw):
    name, change = draw
    _check(sandbox, "run", name, call_run, _resolve(change, stores))


@settings(max_examples=150, deadline=None, phases=NO_SHRINK)
@given(draw=draws(GAIT_ARGS))
def test_gaits_invalid_arguments(sandbox, stores, draw):
    name, change = draw
    _check(sandbox, "gaits", name, call_gaits, _resolve(change, stores))


@settings(max_examples=60, deadline=None, phases=NO_SHRINK)
@given(which=st.sampled_from(STORES))
def test_open_store_invalid_stores(sandbox, stores, which):
    _check(sandbox, "open_store", "store", call_open_store, stores[which])


def test_invalid_draws_are_refused_naming_the_argument():
    if not NAMED:
        pytest.skip("no fuzz target of this module ran in this session")
    low = {}
    for target, rows in NAMED.items():
        frac = sum(r[0] for r in rows) / len(rows)
        print(f"{target}: {sum(r[0] for r in rows)}/{len(rows)} = {100 * frac:.1f} % refused naming the argument")
        if frac < MINIMUM or math.isnan(frac):
            low[target] = [r[1:] for r in rows if not r[0]][:10]
    assert not low, f"targets below {MINIMUM:.0%}: {low}"
