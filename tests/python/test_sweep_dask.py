"""Dask with a single worker: the sweep survives the loss of its only worker.

Each test starts its own LocalCluster of one worker process (under a nanny, which
restarts it) with the environment the per-point functions read (sweep_points.py), and
the scheduler's ``allowed-failures`` at 1: a task is retried once after its worker dies,
and a task that kills its worker twice is given up (KilledWorker). The reference for
every result is the same sweep in this process.
"""
import contextlib
import os
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import stridemap as sm
import sweep_points
from stridemap._util import engine as sweep_engine

xr = pytest.importorskip("xarray")
distributed = pytest.importorskip("dask.distributed")
dask = pytest.importorskip("dask")

HERE = Path(__file__).resolve().parent
GRID = {"x": np.linspace(0.0, 3.5, 8), "y": np.array([0.5, 1.0])}   # 16 points, chunks of 2


@pytest.fixture(autouse=True)
def no_hang():
    def expired(signum, frame):
        raise TimeoutError("test_sweep_dask: more than 200 s")
    old = signal.signal(signal.SIGALRM, expired)
    signal.alarm(200)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, old)


@contextlib.contextmanager
def without(*names):
    """This process's environment without ``names`` (to compute a reference here while
    the workers keep them)."""
    saved = {k: os.environ.pop(k) for k in names if k in os.environ}
    try:
        yield
    finally:
        os.environ.update(saved)


@pytest.fixture
def cluster(tmp_path, monkeypatch):
    """start(**env) -> a Client of a fresh one-worker cluster whose worker (and every
    restart of it: the nanny, in this process, passes its environment on) sees ``env``."""
    made = []
    counter = tmp_path / "evaluations.txt"

    def start(**env):
        monkeypatch.setenv("STRIDEMAP_SWEEP_COUNTER", str(counter))
        monkeypatch.setenv("PYTHONPATH", os.pathsep.join(p for p in (str(HERE), os.environ.get("PYTHONPATH")) if p))
        for k, v in env.items():
            monkeypatch.setenv(k, v)
        with dask.config.set({"distributed.scheduler.allowed-failures": 1}):
            c = distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None,
                                         silence_logs=50)
        client = distributed.Client(c, timeout=60)
        made.append((client, c))
        return client

    start.counter = counter
    yield start
    for client, c in made:
        client.close()
        c.close()


def test_the_only_worker_killed_mid_chunk_loses_nothing(cluster, tmp_path):
    client = cluster(STRIDEMAP_SWEEP_SLEEP="0.1")
    counter = cluster.counter
    with without("STRIDEMAP_SWEEP_SLEEP"):
        expected = sm.sweep.run(sweep_points.closed_form, GRID, chunks=2, progress=False)
    counter.write_text("")
    killed = []

    def kill_the_worker():
        # in the middle of a chunk: its worker has recorded an odd number of points (>= 3)
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline:
            ev = sweep_points.evaluations(counter, pids=True)
            if len(ev) >= 3 and len(ev) % 2 == 1:
                os.kill(ev[-1][0], signal.SIGKILL)
                killed.append((ev[-1][0], ev[-1][1], len(ev)))
                return
            time.sleep(0.005)

    t = threading.Thread(target=kill_the_worker, daemon=True)
    t.start()
    store = tmp_path / "one.zarr"
    try:
        ds = sm.sweep.run(sweep_points.closed_form, GRID, chunks=2, client=client, progress=False, store=store)
    finally:
        t.join(90)
    assert killed, "the worker was not killed"
    pid, point, at = killed[0]
    assert at < 16, "the worker was killed after the sweep"
    xr.testing.assert_identical(ds, expected)
    xr.testing.assert_identical(sm.sweep.open_store(store), expected)
    ev = sweep_points.evaluations(counter, pids=True)
    again = [p for p, pt in ev if pt == point]
    assert len(again) == 2 and again[0] == pid and again[1] != pid   # rerun by the restarted worker
    assert sorted(set(pt for _, pt in ev)) == sorted(zip(*[a.ravel() for a in np.meshgrid(*GRID.values(),
                                                                                         indexing="ij")]))


def test_a_point_that_ends_its_worker_once_is_rerun(cluster, tmp_path):
    marker = tmp_path / "exited"
    client = cluster(STRIDEMAP_SWEEP_EXIT_AT="1.0", STRIDEMAP_SWEEP_EXIT_MARKER=str(marker))
    ds = sm.sweep.run(sweep_points.exit_at, GRID, chunks=2, client=client, progress=False)
    assert marker.exists()   # the worker did end once
    with without("STRIDEMAP_SWEEP_EXIT_AT"):
        expected = sm.sweep.run(sweep_points.exit_at, GRID, chunks=2, progress=False)
    xr.testing.assert_identical(ds, expected)
    assert (ds.status == 0).all()


def test_a_point_that_always_ends_its_worker_fails_its_chunk_and_the_sweep_goes_on(cluster, tmp_path):
    client = cluster(STRIDEMAP_SWEEP_EXIT_AT="1.0")
    store = tmp_path / "k.zarr"
    ds = sm.sweep.run(sweep_points.exit_at, GRID, chunks=2, client=client, progress=False, store=store)
    with without("STRIDEMAP_SWEEP_EXIT_AT"):
        expected = sm.sweep.run(sweep_points.exit_at, GRID, chunks=2, progress=False)
    # x = 1.0 is the grid's point 2 (flat index 4, y = 0.5): chunk 2 holds points 4 and 5
    bad = np.zeros((8, 2), bool)
    bad[2, :] = True
    st = ds.status.values
    assert (st[bad] == 4).all() and (st[~bad] == 0).all()
    assert all(m.startswith("KilledWorker: the workers running this chunk died") for m in ds.message.values[bad])
    np.testing.assert_array_equal(ds.total.values[~bad], expected.total.values[~bad])
    assert np.isnan(ds.total.values[bad]).all()
    # not stored: a later run retries the chunk
    stored = sm.sweep.open_store(store)
    assert (stored.status.values[bad] == -1).all() and (stored.status.values[~bad] == 0).all()


def test_a_cluster_left_without_workers_fails_the_chunks_left_and_does_not_hang(cluster, tmp_path, monkeypatch):
    # The nanny brings a dead worker back; a worker that does not come back leaves the
    # scheduler holding the chunks forever. The sweep fails the
    # chunks left once the cluster has had no worker for NO_WORKER_TIMEOUT, and a later run
    # on a live cluster completes the store.
    monkeypatch.setattr(sweep_engine, "NO_WORKER_TIMEOUT", 3.0)
    client = cluster(STRIDEMAP_SWEEP_SLEEP="0.1")
    counter = cluster.counter
    counter.write_text("")

    from distributed.core import Status
    for nanny in client.cluster.workers.values():
        # a nanny that will not bring its worker back (one closing gracefully closes itself
        # when its worker exits, distributed.nanny.Nanny._on_worker_exit)
        nanny.status = Status.closing_gracefully

    def kill_the_worker():
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline:
            ev = sweep_points.evaluations(counter, pids=True)
            if len(ev) >= 4:
                os.kill(ev[-1][0], signal.SIGKILL)
                return
            time.sleep(0.005)

    t = threading.Thread(target=kill_the_worker, daemon=True)
    t.start()
    store = tmp_path / "none.zarr"
    start = time.monotonic()
    ds = sm.sweep.run(sweep_points.closed_form, GRID, chunks=2, client=client, progress=False, store=store)
    elapsed = time.monotonic() - start
    t.join(90)
    st = ds.status.values.ravel()
    lost = st == 4
    # the chunks that ran before the worker died are kept (status 0), every other point
    # failed with the message, and the wait ended: 3 s without a worker plus the poll, far
    # from the alarm's 200 s
    # (killed at the 4th point evaluated, the second of chunk 1: chunk 0 came back, chunk 1
    # may or may not have)
    assert lost.any() and (st[~lost] == 0).all() and 2 <= (~lost).sum() <= 4
    assert all(m.startswith("no Dask worker for 3 s") for m in ds.message.values.ravel()[lost])
    assert elapsed < 60
    with without("STRIDEMAP_SWEEP_SLEEP"):
        expected = sm.sweep.run(sweep_points.closed_form, GRID, chunks=2, progress=False)
        # the lost chunks were not stored: a run in this process completes the store
        resumed = sm.sweep.run(sweep_points.closed_form, GRID, chunks=2, progress=False, store=store)
    xr.testing.assert_identical(resumed, expected)
