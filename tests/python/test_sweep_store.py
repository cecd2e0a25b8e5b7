"""Sweep stores that never lose or mix data: one writer at a time (with real processes
racing for a store, and a writer killed while it holds it), a fingerprint of what runs
(a function edited between two runs of a driver process), and every kind of damage to
a store's files detected, recomputed by the next run and refused by open_store.

The reference for every stored result is the same sweep computed in memory without a
store: a store may only ever give that result (whole, after a resume) or refuse.
Evaluations are counted through sweep_points' counter file, so "recomputes exactly the
damaged chunks" is a statement about which points ran.
"""
import json
import os
import shutil
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

import stridemap as sm
import sweep_driver
import sweep_points
from stridemap._util import lock as _sweep_lock
from stridemap._util import store as _sweep_store

xr = pytest.importorskip("xarray")
pytest.importorskip("zarr")

HERE = Path(__file__).resolve().parent
GRID = {"x": np.array([0.0, 0.25, 1.0, 4.0, 9.0, 16.0]), "y": np.array([0.5, 2.0])}
CHUNKS = 3   # 12 points: chunks 0..3


@pytest.fixture(autouse=True)
def no_hang():
    """Fails a test that runs more than 150 s instead of hanging CI."""
    def expired(signum, frame):
        raise TimeoutError("test_sweep_store: more than 150 s")
    old = signal.signal(signal.SIGALRM, expired)
    signal.alarm(150)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, old)


@pytest.fixture
def counter(tmp_path, monkeypatch):
    path = tmp_path / "evaluations.txt"
    monkeypatch.setenv("STRIDEMAP_SWEEP_COUNTER", str(path))
    monkeypatch.setenv("STRIDEMAP_SWEEP_SLEEP", "0")
    monkeypatch.delenv("STRIDEMAP_SWEEP_GATE", raising=False)
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(p for p in (str(HERE), os.environ.get("PYTHONPATH")) if p))
    monkeypatch.setenv("PYTHONDONTWRITEBYTECODE", "1")   # an edited module is recompiled, never read from a stale .pyc
    return path


def sweep(store=None, **kw):
    return sm.sweep.run(sweep_points.closed_form, GRID, chunks=CHUNKS, progress=False, threads=1, store=store, **kw)


def chunk_points(*ks):
    X, Y = np.meshgrid(GRID["x"], GRID["y"], indexing="ij")
    pts = list(zip(X.ravel(), Y.ravel()))
    return sorted(p for k in ks for p in pts[k * CHUNKS:(k + 1) * CHUNKS])


def driver(store, *args, env=None):
    return subprocess.Popen([sys.executable, str(HERE / "sweep_driver.py"), str(store), *args],
                            env=env or dict(os.environ), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def wait_for(condition, what, timeout=90.0):
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.02)


# --- 1. two writers on one store -------------------------------------------------------------

@pytest.mark.parametrize("trial", range(3))
def test_two_writers_started_together_one_writes_the_other_is_refused_by_name(tmp_path, counter, trial):
    # Both drivers start at once with K = 2 and K = 3 and hold at their first point (a
    # gate file) until the test opens the gate: whichever takes the lock first writes,
    # the other must be refused naming the writer's pid, while the writer still holds it.
    store = tmp_path / "s.zarr"
    gate = tmp_path / "gate"
    env = dict(os.environ, STRIDEMAP_SWEEP_GATE=str(gate))
    procs = {k: driver(store, "--scaled", str(k), env=env) for k in (2, 3)}
    try:
        wait_for(lambda: any(p.poll() is not None for p in procs.values()), "one driver to be refused")
        loser = next(k for k, p in procs.items() if p.poll() is not None)
        winner = 5 - loser
        out, err = procs[loser].communicate()
        assert procs[loser].returncode == 3, err
        assert f"pid {procs[winner].pid} on host" in err and str(store) in err and "one writer at a time" in err
        assert "ContainsGroupError" not in err and "Traceback" not in err
        assert procs[winner].poll() is None   # still holding the store at its gate
        gate.write_text("")
        assert procs[winner].wait(120) == 0, procs[winner].stderr.read()
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
            p.wait()
            p.stdout.close()
            p.stderr.close()
    # the store holds the winner's sweep, every point of it, and nothing of the loser's
    ds = sm.sweep.open_store(store)
    assert (ds.status == 0).all()
    np.testing.assert_array_equal(ds.y.values, winner * np.arange(80.0))
    assert not (Path(str(store) + ".lock")).exists()   # released
    # the loser run again, now alone, is refused by the fingerprint: its lambda reads another K
    p = driver(store, "--scaled", str(loser))
    _, err = p.communicate(timeout=120)
    assert p.returncode == 4 and "holds another sweep" in err and "function" in err


def test_second_writer_is_refused_while_the_first_runs_and_a_killed_writers_lock_is_taken_over(tmp_path, counter):
    store = tmp_path / "s.zarr"
    gate = tmp_path / "gate"
    env = dict(os.environ, STRIDEMAP_SWEEP_GATE=str(gate))
    first = driver(store, env=env)
    try:
        wait_for(lambda: len(sweep_points.evaluations(counter)) >= 1, "the first writer's first point")
        # the same sweep from this process: refused, naming the holder
        with pytest.raises(sm.sweep.StoreLockedError, match=f"pid {first.pid} on host .*one writer at a time"):
            sm.sweep.run(sweep_points.closed_form, sweep_driver.GRID, store=store, chunks=3, progress=False)
        lock = json.loads(Path(str(store) + ".lock").read_text())
        assert lock["pid"] == first.pid and lock["host"]
        first.send_signal(signal.SIGKILL)   # killed while it holds the lock, mid-chunk
        first.wait(30)
    finally:
        if first.poll() is None:
            first.kill()
        first.wait()
        first.stdout.close()
        first.stderr.close()
    assert Path(str(store) + ".lock").exists()   # left behind by the killed writer
    # the next writer takes the stale lock over and completes the sweep
    ds = sm.sweep.run(sweep_points.closed_form, sweep_driver.GRID, store=store, chunks=3, progress=False)
    fresh = sm.sweep.run(sweep_points.closed_form, sweep_driver.GRID, chunks=3, progress=False)
    xr.testing.assert_identical(ds, fresh)
    assert not Path(str(store) + ".lock").exists()


def test_lock_without_flock_uses_an_exclusive_file_with_owner_and_stale_detection(tmp_path, monkeypatch):
    # where fcntl is missing: O_EXCL lock file; a live owner on this host (this pid) or
    # an owner on another host is respected, a dead pid on this host is stale
    monkeypatch.setattr(_sweep_lock, "fcntl", None)
    store = str(tmp_path / "s.zarr")
    lock = _sweep_lock.WriterLock(store)
    lock.acquire()
    owner = json.loads(Path(lock.path).read_text())
    assert owner["pid"] == os.getpid()
    with pytest.raises(sm.sweep.StoreLockedError, match=f"pid {os.getpid()} on host"):
        _sweep_lock.WriterLock(store).acquire()
    lock.release()
    assert not Path(lock.path).exists()
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    pid = int(dead.stdout)   # the process has exited: its pid is (almost surely) free
    Path(lock.path).write_text(json.dumps(dict(pid=pid, host=_sweep_lock.socket.gethostname(), since="then")))
    taker = _sweep_lock.WriterLock(store)
    taker.acquire()
    assert taker.stale["pid"] == pid
    taker.release()
    Path(lock.path).write_text(json.dumps(dict(pid=pid, host="another-host", since="then")))
    with pytest.raises(sm.sweep.StoreLockedError, match="on host another-host"):
        _sweep_lock.WriterLock(store).acquire()


# --- 2. a fingerprint of what runs ---------------------------------------------------------------

USERMOD = '''import numpy as np
import sweep_points

SCALE = 2.0


def helper(x):
    return SCALE * x


def f(x):
    sweep_points.record(x)
    return {"y": helper(x)}
'''


def test_a_function_edited_between_runs_is_refused_and_a_comment_is_not(tmp_path, counter):
    # a driver process is killed half-way; the module of its function is edited (the
    # helper it calls, then a constant the helper reads); each edited run is refused,
    # never mixed; the original (moved down by a comment) resumes and completes
    mod = tmp_path / "mod"
    mod.mkdir()
    (mod / "usermod.py").write_text(USERMOD)
    store = tmp_path / "u.zarr"
    env = dict(os.environ, STRIDEMAP_SWEEP_SLEEP="0.1")
    p = driver(store, "--user", str(mod), env=env)
    try:
        wait_for(lambda: len(sweep_points.evaluations(counter)) >= 7, "two chunks of the first run")
        p.send_signal(signal.SIGKILL)
        p.wait(30)
    finally:
        if p.poll() is None:
            p.kill()
        p.wait()
        p.stdout.close()
        p.stderr.close()
    stored = sm.sweep.open_store(store)
    done = stored.status.values >= 0
    assert 0 < done.sum() < 12
    for edit in (USERMOD.replace("return SCALE * x", "return SCALE * x + 0.0"),
                 USERMOD.replace("SCALE = 2.0", "SCALE = 3.0")):
        (mod / "usermod.py").write_text(edit)
        q = driver(store, "--user", str(mod))
        _, err = q.communicate(timeout=120)
        assert q.returncode == 4, err
        assert "holds another sweep" in err and "differs in its function" in err
    np.testing.assert_array_equal(sm.sweep.open_store(store).status.values >= 0, done)   # untouched
    (mod / "usermod.py").write_text("# a comment moves every line down\n\n" + USERMOD)
    counter.write_text("")
    q = driver(store, "--user", str(mod))
    _, err = q.communicate(timeout=120)
    assert q.returncode == 0, err
    assert sorted(x for (x,) in sweep_points.evaluations(counter)) == list(np.arange(12.0)[~done])
    ds = sm.sweep.open_store(store)
    np.testing.assert_array_equal(ds.y.values, 2.0 * np.arange(12.0))


def test_fingerprint_follows_code_closures_globals_and_defaults():
    from stridemap._util.fingerprint import digest
    k = 2.0

    def f(x, c=1.0):
        return {"y": k * x + c}

    d = digest(f)
    assert digest(f) == d
    k = 3.0
    assert digest(f) != d                  # a closure value
    k = 2.0
    assert digest(f) == d
    f.__defaults__ = (2.0,)
    assert digest(f) != d                  # a default
    g = lambda x: {"y": x}                 # noqa: E731
    h = lambda x: {"y": -x}                # noqa: E731
    assert digest(g) != digest(h)          # the code
    assert digest(sweep_points.closed_form) == digest(sweep_points.closed_form)
    assert digest({1, 2, "a"}) == digest({"a", 2, 1})   # sets: independent of hashing order
    # an attribute is not a global: a module variable named like a method the function
    # calls (a notebook's `best` and root_locus(...).best()) is no part of the digest; a
    # global it reads is
    d = digest(_calls_best)
    globals()["max"] = 1.0
    try:
        assert digest(_calls_best) == d
    finally:
        del globals()["max"]
    globals()["OFFSET"] = 2.0
    try:
        assert digest(_calls_best) != d
    finally:
        globals()["OFFSET"] = 1.0


OFFSET = 1.0


def _calls_best(x):
    return {"y": np.array([x]).max() + OFFSET}   # max: an attribute


# --- 4. damaged stores ------------------------------------------------------------------------------

def _corrupt_bytes(path):
    data = bytearray(Path(path).read_bytes())
    for i in range(len(data) // 2, len(data)):
        data[i] ^= 0x5A
    Path(path).write_bytes(bytes(data))


def _set_attr(store, **attrs):
    meta = Path(store) / "zarr.json"
    doc = json.loads(meta.read_text())
    doc["attributes"].update(attrs)
    meta.write_text(json.dumps(doc))


def _array_shape(store, name, shape):
    meta = Path(store) / name / "zarr.json"
    doc = json.loads(meta.read_text())
    doc["shape"] = shape
    meta.write_text(json.dumps(doc))


def _status_code(store, k, value):
    import zarr
    zarr.open_group(str(store), mode="r+")["status"][k * CHUNKS:(k + 1) * CHUNKS] = value


#: (id, damage(store), chunks recomputed, words of the refusal and of the warning)
DAMAGE = [
    ("data chunk deleted", lambda s: os.remove(s / "root" / "c" / "1"), [1], "'root' missing"),
    ("status chunk deleted", lambda s: os.remove(s / "status" / "c" / "2"), [2], "'status' missing"),
    ("message chunk deleted", lambda s: os.remove(s / "message" / "c" / "0"), [0], "'message' missing"),
    ("2-D chunk deleted", lambda s: os.remove(s / "triple" / "c" / "3" / "0"), [3], "'triple' missing"),
    ("data chunk garbled", lambda s: _corrupt_bytes(s / "total" / "c" / "1"), [1], "'total' unreadable"),
    ("data chunk truncated", lambda s: (s / "total" / "c" / "2").write_bytes(b""), [2], "'total' unreadable"),
    ("status chunk holds no status code", lambda s: _status_code(s, 3, 9), [3], "'status' holds 9"),
    # the flags are kept 256 to a file: the 4 chunks' flags are one file
    ("done flags garbled", lambda s: _corrupt_bytes(s / "done" / "c" / "0"), [0, 1, 2, 3], "done flag is unreadable"),
    ("variable deleted", lambda s: shutil.rmtree(s / "root"), [0, 1, 2, 3], "'root' missing"),
    ("status deleted", lambda s: shutil.rmtree(s / "status"), [0, 1, 2, 3], "'status' missing"),
    ("variable reshaped", lambda s: _array_shape(s, "total", [7]), [0, 1, 2, 3], "'total' damaged"),
    ("variable metadata garbled", lambda s: (s / "total" / "zarr.json").write_text("{"), [0, 1, 2, 3],
     "'total' damaged"),
]


@pytest.mark.parametrize("name, damage, chunks, words", DAMAGE, ids=[d[0] for d in DAMAGE])
def test_damaged_chunks_are_refused_by_open_store_and_recomputed_by_the_next_run(tmp_path, counter, name, damage,
                                                                                chunks, words):
    fresh = sweep()
    store = tmp_path / "d.zarr"
    xr.testing.assert_identical(sweep(store), fresh)
    xr.testing.assert_identical(sm.sweep.open_store(store), fresh)
    damage(store)
    with pytest.raises(ValueError, match=f"store: '{store}' is damaged: .*{words}") as refusal:
        sm.sweep.open_store(store)
    if len(chunks) < 4:
        assert f"chunk {chunks[0]} (points {chunks[0] * CHUNKS}-{chunks[0] * CHUNKS + 2})" in str(refusal.value)
    counter.write_text("")
    with pytest.warns(sm.sweep.StoreRepairWarning, match=f"store: '{store}' is damaged: .*{words}.*Recomputing"):
        resumed = sweep(store)
    # exactly the damaged chunks ran again, and the result is the undamaged one
    assert sorted(sweep_points.evaluations(counter)) == chunk_points(*chunks)
    xr.testing.assert_identical(resumed, fresh)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        xr.testing.assert_identical(sm.sweep.open_store(store), fresh)
        counter.write_text("")
        xr.testing.assert_identical(sweep(store), fresh)
    assert sweep_points.evaluations(counter) == []


def test_a_chunk_killed_mid_write_is_not_stored(tmp_path, counter):
    # its arrays written but not its flag (the order of a write): open_store shows it
    # as not computed, the next run computes it
    fresh = sweep()
    store = tmp_path / "m.zarr"
    sweep(store)
    import zarr
    zarr.open_group(str(store), mode="r+")["done"][1] = False
    ds = sm.sweep.open_store(store)
    st = ds.status.values.ravel()
    assert (st[3:6] == -1).all() and (st[:3] >= 0).all() and (st[6:] >= 0).all()
    assert np.isnan(ds.total.values.ravel()[3:6]).all()
    counter.write_text("")
    xr.testing.assert_identical(sweep(store), fresh)
    assert sorted(sweep_points.evaluations(counter)) == chunk_points(1)


@pytest.mark.parametrize("damage, words", [
    (lambda s: (s / "zarr.json").write_text("{not json"), "zarr.json cannot be read"),
    (lambda s: (s / "zarr.json").write_bytes(b"\x28\xb5\x2f\xfd garbage"), "zarr.json cannot be read"),
    (lambda s: _set_attr(s, stridemap_store=2) or _drop_attr(s, "stridemap_grid"), "lack 'stridemap_grid'"),
    (lambda s: _drop_attr(s, "stridemap_store"), "not a stridemap sweep store"),
    (lambda s: _drop_attr(s, "stridemap_store", keep_fingerprint=True), "older stridemap"),
    (lambda s: _corrupt_bytes(s / "grid_x" / "c" / "0"), "grid array 'grid_x' cannot be read"),
], ids=["group metadata not JSON", "group metadata binary", "attribute missing", "no stridemap attributes",
        "format 1", "grid garbled"])
def test_a_store_whose_metadata_is_damaged_is_refused_naming_it(tmp_path, counter, damage, words):
    store = tmp_path / "g.zarr"
    sweep(store)
    damage(store)
    with pytest.raises(ValueError, match=f"store: '{store}' .*{words}"):
        sm.sweep.open_store(store)
    if words.startswith("grid array"):   # the next run rewrites the grid it was given, with a warning
        with pytest.warns(sm.sweep.StoreRepairWarning, match="grid_x"):
            xr.testing.assert_identical(sweep(store), sweep())
        xr.testing.assert_identical(sm.sweep.open_store(store), sweep())
    else:
        with pytest.raises(ValueError, match=f"store: '{store}' .*{words}"):
            sweep(store)


def _drop_attr(store, name, keep_fingerprint=False):
    meta = Path(store) / "zarr.json"
    doc = json.loads(meta.read_text())
    doc["attributes"].pop(name)
    if name == "stridemap_store" and not keep_fingerprint:
        doc["attributes"] = {}
    meta.write_text(json.dumps(doc))


def test_done_array_deleted_recomputes_everything_and_open_store_refuses(tmp_path, counter):
    fresh = sweep()
    store = tmp_path / "f.zarr"
    sweep(store)
    shutil.rmtree(store / "done")
    with pytest.raises(ValueError, match="'done' missing"):
        sm.sweep.open_store(store)
    counter.write_text("")
    with pytest.warns(sm.sweep.StoreRepairWarning, match="'done' missing: recreated"):
        xr.testing.assert_identical(sweep(store), fresh)
    assert len(sweep_points.evaluations(counter)) == 12


# --- 5, 11, 12: names and paths -----------------------------------------------------------------------

def test_result_names_the_store_cannot_hold_are_refused(tmp_path):
    # refused before the chunk is stored: the store holds no variable and no chunk
    for i, name in enumerate(("a/b", "", ".hidden", "__x", "status", "grid_x", "x")):
        store = tmp_path / f"n{i}.zarr"
        with pytest.raises(ValueError, match=f"fn: the result name {name!r}"):
            sm.sweep.run(lambda x: {name: x}, {"x": [1.0, 2.0]}, progress=False, store=store)
        ds = sm.sweep.open_store(store)
        assert set(ds.data_vars) == {"status", "message"} and (ds.status == -1).all()
        assert sorted(os.listdir(store)) == ["done", "grid_x", "message", "status", "zarr.json"]


def test_store_arguments_are_named(tmp_path):
    a_file = tmp_path / "file.txt"
    a_file.write_text("not a store")
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "data.csv").write_text("1,2")
    cases = [(123, TypeError, "store: expected a path"), ("", ValueError, "store: empty path"),
             (b"s.zarr", TypeError, "store: expected a path"), (a_file, ValueError, "is a file, not a sweep store"),
             (foreign, ValueError, "not a stridemap sweep store")]
    for value, error, words in cases:
        with pytest.raises(error, match=words):
            sm.sweep.run(sweep_points.closed_form, GRID, store=value, progress=False)
        with pytest.raises(error, match=words):
            sm.sweep.open_store(value)
    assert a_file.read_text() == "not a store" and os.listdir(foreign) == ["data.csv"]
    with pytest.raises(TypeError, match="store: expected a path .* None"):
        sm.sweep.open_store(None)
    with pytest.raises(ValueError, match="store: no such store"):
        sm.sweep.open_store(tmp_path / "missing.zarr")
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(ValueError, match="empty directory"):
        sm.sweep.open_store(empty)
    # an empty directory is a new store
    xr.testing.assert_identical(sweep(empty), sweep())


def test_flags_of_many_chunks_across_their_blocks(tmp_path):
    # 600 chunks (3 blocks of flags): interrupted at chunk 400, the store holds exactly
    # chunks 0..399; the resume computes exactly 400..599
    marker, seen = tmp_path / "interrupted-once", []

    def fn(x):
        if x == 400.0 and not marker.exists():
            marker.write_text("")
            raise KeyboardInterrupt
        seen.append(x)
        return {"y": 2 * x}

    grid = {"x": np.arange(600.0)}
    store = tmp_path / "many.zarr"
    with pytest.raises(KeyboardInterrupt):
        sm.sweep.run(fn, grid, chunks=1, threads=1, progress=False, store=store)
    st = sm.sweep.open_store(store).status.values
    assert (st[:400] == 0).all() and (st[400:] == -1).all()
    seen.clear()
    ds = sm.sweep.run(fn, grid, chunks=1, threads=1, progress=False, store=store)
    assert seen == list(np.arange(400.0, 600.0))
    np.testing.assert_array_equal(ds.y.values, 2 * np.arange(600.0))
    xr.testing.assert_identical(sm.sweep.open_store(store), ds)
