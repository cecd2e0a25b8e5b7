"""The sweep engine: results promoted over all points and refused where points disagree,
grids too large for memory refused before anything is allocated, Ctrl-C on the thread
pool, and every argument of sm.sweep.run and sm.sweep.gaits checked before any work.
"""
import faulthandler
import os
import signal
import threading
import time
import tracemalloc

import numpy as np
import pytest

import stridemap as sm
import sweep_points
from stridemap._util import engine as _sweep_engine
from stridemap._util import grid as _sweep_grid

xr = pytest.importorskip("xarray")

X3 = {"x": [0.0, 1.0, 2.0]}
GAIT_POINT = {"forward_speed": [1.2], "touchdown_anterior": [0.20], "touchdown_posterior": [0.26]}


def run(fn, grid=X3, **kw):
    return sm.sweep.run(fn, grid, progress=False, **dict(dict(chunks=1), **kw))


# --- 3. dtypes, shapes and names over all points --------------------------------------------------

@pytest.mark.parametrize("chunks, threads", [(1, 1), (1, 3), (3, 1)])
def test_dtypes_are_promoted_over_all_points_in_any_order(chunks, threads):
    # the first point no longer fixes the dtype: an int, a bool, a narrow string or a
    # real number first, and the values of the later points survive exactly
    kw = dict(chunks=chunks, threads=threads)
    ds = run(lambda x: {"y": 0 if x == 0 else x / 3}, **kw)
    assert ds.y.dtype == np.float64
    np.testing.assert_array_equal(ds.y.values, [0.0, 1 / 3, 2 / 3])
    ds = run(lambda x: {"y": True if x == 0 else x / 3}, **kw)
    np.testing.assert_array_equal(ds.y.values, [1.0, 1 / 3, 2 / 3])
    ds = run(lambda x: {"y": "a" if x == 0 else "b" * int(x + 3)}, **kw)
    assert ds.y.values.tolist() == ["a", "bbbb", "bbbbb"]
    ds = run(lambda x: {"y": x if x < 2 else 1j}, **kw)
    np.testing.assert_array_equal(ds.y.values, [0.0, 1.0, 1j])
    ds = run(lambda x: {"y": x > 0}, **kw)   # bools stay bools
    assert ds.y.dtype == bool and ds.y.values.tolist() == [False, True, True]


def test_a_failed_point_reads_as_the_fill_value_of_the_promoted_dtype():
    # an integer at x = 0, a failure at x = 1 (filled with 0 while the dtype is int64),
    # a float at x = 2: the failure must read NaN, not 0.0
    def fn(x):
        if x == 1:
            raise ValueError("no value here")
        return {"y": 7 if x == 0 else 0.5}

    for threads in (1, 2):
        ds = run(fn, threads=threads)
        assert ds.y.values[0] == 7.0 and np.isnan(ds.y.values[1]) and ds.y.values[2] == 0.5
        assert ds.status.values.tolist() == [0, 3, 0]


def test_a_store_widens_its_stored_dtype_when_later_points_need_it(tmp_path):
    # the first run stores the integer chunks and is interrupted; the resumed run's
    # floats widen the stored array; result and store equal the run without a store
    marker = tmp_path / "interrupted-once"

    def fn(x):
        if x == 2.0 and not marker.exists():
            marker.write_text("")
            raise KeyboardInterrupt
        return {"y": int(x) if x < 2 else x / 3}

    grid = {"x": [0.0, 1.0, 2.0, 3.0]}
    store = tmp_path / "w.zarr"
    with pytest.raises(KeyboardInterrupt):
        run(fn, grid, store=store, threads=1)
    partial = sm.sweep.open_store(store)
    assert partial.y.dtype == np.int64 and partial.status.values.tolist() == [0, 0, -1, -1]
    resumed = run(fn, grid, store=store, threads=1)
    fresh = run(fn, grid)
    xr.testing.assert_identical(resumed, fresh)
    np.testing.assert_array_equal(fresh.y.values, [0.0, 1.0, 2 / 3, 1.0])
    xr.testing.assert_identical(sm.sweep.open_store(store), fresh)


@pytest.mark.parametrize("chunks", [1, 3])
def test_points_that_disagree_stop_the_sweep_naming_both(chunks):
    with pytest.raises(ValueError, match=r"'y' has shape \(1,\) at point x=1.0 but \(2,\) at point x=0.0"):
        run(lambda x: {"y": np.zeros(2) if x == 0 else np.zeros(1)}, chunks=chunks, threads=1)
    with pytest.raises(ValueError, match=r"'y' is float64 at point x=1.0 but str at point x=0.0"):
        run(lambda x: {"y": "a" if x == 0 else 1.0}, chunks=chunks, threads=1)
    with pytest.raises(ValueError, match=r"returned the names \['y', 'z'\] at point x=1.0 but \['y'\] at point x=0.0"):
        run(lambda x: {"y": x} if x == 0 else {"y": x, "z": x}, chunks=chunks, threads=1)


def test_values_that_are_not_numbers_fail_their_point():
    ds = run(lambda x: {"y": None if x == 1 else x})
    assert ds.status.values.tolist() == [0, 3, 0]
    assert "fn: returned 'y' = None, which is not a number" in ds.message.values[1]
    ds = run(lambda x: {"y": [1.0, [2.0]] if x == 1 else x})
    assert ds.status.values.tolist() == [0, 3, 0] and "not a number" in ds.message.values[1]
    ds = run(lambda x: [x])
    assert (ds.status == 3).all() and "must return a dict" in ds.message.values[0]


# --- 8. grids too large for memory --------------------------------------------------------------

def _peak(call):
    tracemalloc.start()
    try:
        call()
    finally:
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    return peak


def test_a_grid_too_large_is_refused_before_allocating_with_the_estimate(monkeypatch):
    big = {"x": np.arange(1e6), "y": np.arange(1e6)}   # 10^12 points
    seen = []

    def refuse():
        with pytest.raises(ValueError, match=r"grid: 1,000,000,000,000 points \(x\[1000000\] x y\[1000000\]\) "
                                             r"need about 1[0-9.]* TiB .* more than this machine's memory") as e:
            sm.sweep.run(sweep_points.closed_form, big, progress=False)
        seen.append(str(e.value))

    # nothing is allocated beyond the grid's own 16 MB (8 bytes a value, copied once)
    assert _peak(refuse) < 64 << 20, seen
    with pytest.raises(ValueError, match=r"grid: 1,000,000,000,000 points"):
        sm.sweep.gaits(sm.models.Bounding, {"forward_speed": np.linspace(1, 2, 10 ** 6),
                                            "touchdown_anterior": np.linspace(0.1, 0.3, 10 ** 6),
                                            "touchdown_posterior": [0.26]}, progress=False)
    # 10^9 points where the machine has 4 GiB: 16 bytes a point for status and message, 128
    # a chunk of 64 points (the default: a line of the last axis, at most 64)
    monkeypatch.setattr(_sweep_grid, "memory_limit", lambda: 4 << 30)
    g9 = {"x": np.arange(1e3), "y": np.arange(1e3), "z": np.arange(1e3)}
    with pytest.raises(ValueError, match=r"1,000,000,000 points .* need about 16.8 GiB .* \(4 GiB\)"):
        sm.sweep.run(sweep_points.closed_form, g9, progress=False)
    C = sm.studies.minitaur.table_controller(2.25)
    with pytest.raises(ValueError, match=r"samples: 2,147,483,647 points .* more than this machine's memory"):
        sm.basin.sampling_estimate(C, np.eye(6), 1.0, samples=2 ** 31 - 1, chunks=10)


def test_results_too_large_are_refused_when_the_first_chunk_shows_their_size(monkeypatch):
    # 100,000 points of 80 kB each (8 GB) on a machine of 1 GiB: refused after the first
    # chunk (64 points, 5 MB), never allocated
    monkeypatch.setattr(_sweep_grid, "memory_limit", lambda: 1 << 30)
    grid = {"x": np.arange(1000.0), "y": np.arange(100.0)}

    def refuse():
        with pytest.raises(ValueError, match=r"fn: 100,000 points .* need about 7.45 GiB"):
            sm.sweep.run(lambda x, y: {"v": np.zeros(10_000)}, grid, progress=False, threads=1)

    assert _peak(refuse) < 64 << 20


# --- 6. Ctrl-C on the thread pool ------------------------------------------------------------------

#: Time between the start of the sweep and the signal, s (the pool is busy by then).
DELAY = 0.3
#: Largest accepted time between the signal and the KeyboardInterrupt, s: 50 times the
#: core's polling interval (20 ms), room for a loaded 2-core machine (as test_interrupt.py).
LATENCY = 1.0
#: Largest CPU time (s) the sweep's threads may spend after the interrupt when each point
#: is many short core calls: ten accounting ticks, where ending the current gait point
#: takes 0.45-1.2 s.
STOP_CPU = 0.1


def _interrupted_after(call):
    """Runs call() in the main thread, SIGINT DELAY s after its start: (s from the signal
    to the KeyboardInterrupt, CPU s the sweep's threads spent from then until they had
    ended). The second is the CPU time of the sweep's own threads (read from
    /proc/self/task, 10 ms resolution), not wall time nor the process's CPU time: threads
    that go on working spend it, threads that stopped do not, whatever the load of the
    machine, and the BLAS threads' spinning does not count."""
    sent, armed = [], [True]

    def handler(signum, frame):
        if armed[0]:
            raise KeyboardInterrupt

    def fire():
        sent.append(time.perf_counter())
        os.kill(os.getpid(), signal.SIGINT)

    previous = signal.signal(signal.SIGINT, handler)
    timer = threading.Timer(DELAY, fire)
    try:
        timer.start()
        try:
            call()
        except KeyboardInterrupt:
            caught = time.perf_counter()
            workers = [t.native_id for t in threading.enumerate() if t.name.startswith("stridemap-sweep-")]
            first = {tid: _task_cpu(tid) for tid in workers}
        else:
            caught = None
        finally:
            armed[0] = False
            timer.join()
    finally:
        signal.signal(signal.SIGINT, previous)
    assert caught is not None, "the sweep returned without being interrupted"
    deadline = caught + 10.0
    last = {tid: c for tid, c in first.items() if c is not None}
    while any(t.name.startswith("stridemap-sweep-") for t in threading.enumerate()):
        if time.perf_counter() > deadline:
            faulthandler.dump_traceback(all_threads=True)   # where they are, in the test's output
            raise AssertionError("the sweep's threads still run 10 s after the interrupt")
        for tid in last:
            c = _task_cpu(tid)
            if c is not None:
                last[tid] = c
        time.sleep(0.005)
    return caught - sent[0], sum(last[tid] - first[tid] for tid in last)


def _task_cpu(tid):
    """CPU seconds (user + system) of the thread with Linux id ``tid``, or None once it has
    ended."""
    try:
        with open(f"/proc/self/task/{tid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
    except OSError:
        return None
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")   # utime, stime


def test_ctrl_c_stops_a_gait_sweep_on_threads_at_once():
    # 40 x 12 gaits (minutes of work) on 2 threads, a point per chunk. A gait solve is many
    # core calls too short to reach the core's poll (once per 20 ms of one call); a thread
    # asked to stop raises at the entry of its next core call, so the two threads spend at
    # most a Newton step's Python work after the interrupt. Measured 0.00-0.01 CPU-s (the
    # kernel's 10 ms accounting tick) where ending the current gait point took 0.45-1.2 CPU-s.
    grid = {"forward_speed": np.linspace(1.0, 1.4, 40), "touchdown_anterior": np.linspace(0.17, 0.23, 12),
            "touchdown_posterior": [0.26]}
    latency, ended = _interrupted_after(lambda: sm.sweep.gaits(sm.models.Bounding, grid, threads=2, progress=False))
    assert latency < LATENCY and ended < STOP_CPU


P_BOUNDING = sm.ReturnMap(sm.models.Bounding(), sm.policies.FixedTouchdown(anterior=0.20, posterior=0.26))
Z_BOUNDING = np.array([0.322965936451375, -0.023206545975564, 1.2, -0.048585848929677, -4.685648620654215])


def jacobians(x):
    """2000 strides with sensitivities at the fixed point (about a second; none falls)."""
    for _ in range(2000):
        z, A = P_BOUNDING.jacobian(Z_BOUNDING)
    return {"y": z[0] + x}


Z_MANY = np.tile(Z_BOUNDING, (100_000, 1))


def one_long_call(x):
    """100,000 strides in one batch call on one thread: seconds inside the core."""
    P_BOUNDING.batch(Z_MANY, threads=1)
    return {"y": x}


def test_ctrl_c_stops_a_python_function_sweep_on_threads_at_once():
    # points of many short calls into the core, and of one long call: each stops
    # within the core's polling (the thread pool's workers are asked through the
    # core's interrupter: Python handles the signal in the main thread only)
    for fn in (jacobians, one_long_call):
        latency, ended = _interrupted_after(lambda: sm.sweep.run(fn, {"x": np.arange(40.0)}, chunks=1, threads=2,
                                                                 progress=False))
        assert latency < LATENCY and ended < LATENCY, fn.__name__
    # and a pure-Python point (no core call to interrupt) stops at its next point
    latency, ended = _interrupted_after(lambda: sm.sweep.run(lambda x: time.sleep(0.05) or {"y": x},
                                                             {"x": np.arange(2000.0)}, chunks=50, threads=2,
                                                             progress=False))
    assert latency < LATENCY and ended < LATENCY


def test_after_an_interrupt_the_threads_run_again():
    # the interrupt request of a thread is withdrawn when it ends: a thread that reuses
    # its ident computes normally
    _interrupted_after(lambda: sm.sweep.run(jacobians, {"x": np.arange(40.0)}, chunks=1, threads=2, progress=False))
    ds = sm.sweep.run(lambda x: {"y": P_BOUNDING(Z_BOUNDING)[0] + x}, {"x": np.arange(8.0)}, chunks=1, threads=2,
                      progress=False)
    assert (ds.status == 0).all()
    # Z_BOUNDING is the fixed point to 1e-9 (the scipy reference's tolerance, conftest.py)
    np.testing.assert_allclose(ds.y.values, Z_BOUNDING[0] + np.arange(8.0), atol=1e-9)


# --- 11, 12. arguments checked before any work -----------------------------------------------------

@pytest.fixture
def no_work(monkeypatch):
    """Fails a call that reaches the engine."""
    def refuse(*args, **kwargs):
        raise AssertionError("the sweep started although an argument was invalid")
    monkeypatch.setattr(_sweep_engine, "execute", refuse)


RUN_CASES = [
    (dict(fn=None), TypeError, "fn: expected a function"),
    (dict(grid={"x": [1j, 2j]}), TypeError, r"grid\['x'\]: expected real numbers, got complex"),
    (dict(grid={"x": [True, False]}), TypeError, r"grid\['x'\]: expected real numbers, got bool"),
    (dict(grid={"x": ["a"]}), TypeError, r"grid\['x'\]"),
    (dict(grid={"": [1.0]}), ValueError, "grid: the name '' is empty"),
    (dict(grid={"a/b": [1.0]}), ValueError, "grid: the name 'a/b' holds a '/'"),
    (dict(grid=[1.0]), TypeError, "grid: expected a dict"),
    (dict(store=""), ValueError, "store: empty path"),
    (dict(store=123), TypeError, "store: expected a path"),
    (dict(chunks=0), ValueError, "chunks: must be >= 1"),
    (dict(chunks=2.5), TypeError, "chunks: expected an integer"),
    (dict(threads=0), ValueError, "threads: must be >= 1"),
    (dict(progress="yes"), TypeError, "progress: expected True, False or None"),
    (dict(client="tcp://127.0.0.1:8786"), TypeError, "client: expected a dask.distributed.Client"),
    (dict(units=["m"]), TypeError, "units: expected a dict"),
    (dict(foo=1), TypeError, "foo"),
]


@pytest.mark.parametrize("change, error, words", RUN_CASES, ids=[str(c[0]) for c in RUN_CASES])
def test_run_arguments_are_refused_naming_them_before_any_work(tmp_path, no_work, change, error, words):
    kw = dict(fn=sweep_points.closed_form, grid={"x": [1.0, 2.0], "y": [0.5]}, store=tmp_path / "never.zarr",
              progress=False)
    kw.update(change)
    with pytest.raises(error, match=words):
        sm.sweep.run(kw.pop("fn"), kw.pop("grid"), **kw)
    assert not (tmp_path / "never.zarr").exists()


GAIT_CASES = [
    (dict(foo=1), TypeError, "gaits: unexpected keyword argument 'foo'"),
    (dict(rtol=-1), ValueError, "rtol: must be > 0"),
    (dict(integrator="euler"), ValueError, "integrator: must be one of"),
    (dict(max_points=0), ValueError, "max_points: must be >= 2"),
    (dict(max_points=1.5), TypeError, "max_points: expected an integer"),
    (dict(max_steps=0), ValueError, "max_steps: must be >= 1"),
    (dict(confirm_failures="maybe"), ValueError, "confirm_failures"),
    (dict(tol=-1.0), ValueError, "tol: must be > 0"),
    (dict(section="nowhere"), ValueError, "section: must be one of"),
    (dict(policy=3), TypeError, "policy: expected a stride policy"),
    (dict(extra=3), TypeError, "extra: expected a function"),
    (dict(store=""), ValueError, "store: empty path"),
    (dict(chunks=0), ValueError, "chunks"),
    (dict(threads=-2), ValueError, "threads"),
    (dict(progress="yes"), TypeError, "progress: expected True, False or None"),
    (dict(grid={**GAIT_POINT, "stiffness": [1j]}), TypeError, r"grid\['stiffness'\]: expected real numbers"),
    (dict(grid={**GAIT_POINT, "stifness": [7000.0]}), ValueError, "grid: unknown name 'stifness'"),
    (dict(grid={"touchdown_anterior": [0.2], "touchdown_posterior": [0.26]}), ValueError,
     "grid: missing 'forward_speed'"),
    (dict(model="Bounding"), TypeError, "model: expected a stridemap model class"),
]


@pytest.mark.parametrize("change, error, words", GAIT_CASES, ids=[str(c[0]) for c in GAIT_CASES])
def test_gaits_arguments_are_refused_naming_them_before_any_work(tmp_path, no_work, change, error, words):
    kw = dict(model=sm.models.Bounding, grid=GAIT_POINT, store=tmp_path / "never.zarr", progress=False)
    kw.update(change)
    with pytest.raises(error, match=words):
        sm.sweep.gaits(kw.pop("model"), kw.pop("grid"), **kw)
    assert not (tmp_path / "never.zarr").exists()


def test_valid_solver_options_reach_the_gait_search():
    # the options accepted up front are the ones find_gait takes: the sweep's gait is
    # find_gait's with the same options, value for value
    opts = dict(rtol=1e-9, atol=1e-9, max_points=300, integrator="dop853")
    ds = sm.sweep.gaits(sm.models.Bounding, GAIT_POINT, chunks=1, progress=False, **opts)
    g = sm.find_gait(sm.models.Bounding(), 1.2, (0.20, 0.26), **opts)
    assert int(ds.status.squeeze()) == 0
    np.testing.assert_array_equal(ds.z.values.reshape(-1), g.z)
