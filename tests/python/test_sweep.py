"""stridemap.sweep: labelled results, the in-process and Dask engines, resumable zarr
stores, and the pickling that sends models, policies and return maps to workers.

Every Dask test runs on one module-scoped LocalCluster (2 worker processes, one thread
each), under an alarm that fails the test instead of hanging it. The per-point functions
live in sweep_points.py, so that workers and the driver subprocess import them by name;
each evaluation is appended to a counter file, which is how evaluations are counted.
"""
import os
import pickle
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import stridemap as sm
import sweep_points

xr = pytest.importorskip("xarray")
distributed = pytest.importorskip("dask.distributed")

HERE = Path(__file__).resolve().parent


@pytest.fixture(autouse=True)
def no_hang():
    """Fails a test that runs more than 150 s (a hung cluster) instead of hanging CI."""
    def expired(signum, frame):
        raise TimeoutError("test_sweep: more than 150 s")
    old = signal.signal(signal.SIGALRM, expired)
    signal.alarm(150)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, old)


@pytest.fixture(scope="module")
def counter(tmp_path_factory):
    """The evaluation counter file, in the environment before the cluster starts (its
    workers inherit it)."""
    path = tmp_path_factory.mktemp("sweep") / "evaluations.txt"
    old = {k: os.environ.get(k) for k in ("STRIDEMAP_SWEEP_COUNTER", "STRIDEMAP_SWEEP_SLEEP", "PYTHONPATH")}
    os.environ["STRIDEMAP_SWEEP_COUNTER"] = str(path)
    os.environ["STRIDEMAP_SWEEP_SLEEP"] = "0"
    os.environ["PYTHONPATH"] = os.pathsep.join(p for p in (str(HERE), old["PYTHONPATH"]) if p)
    yield path
    for k, v in old.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v


@pytest.fixture(scope="module")
def client(counter):
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       dashboard_address=None, silence_logs=40)
    c = distributed.Client(cluster, timeout=60)
    try:
        yield c
    finally:
        c.close()
        cluster.close()


def reset(path):
    path.write_text("")


GRID = {"x": np.array([-1.0, 0.0, 0.25, 1.0, 4.0]), "y": np.array([0.5, 2.0])}

#: Bounding gaits near the built-in seed (1.2 m/s, 0.20, 0.26): every point solves
GAIT_GRID = {"forward_speed": np.array([1.15, 1.2]), "touchdown_anterior": np.array([0.195, 0.20]),
             "touchdown_posterior": np.array([0.26])}


# --- results ------------------------------------------------------------------------------

def test_run_labels_closed_forms_and_records_failures(counter):
    reset(counter)
    ds = sm.sweep.run(sweep_points.closed_form, GRID, chunks=3, progress=False)
    assert dict(ds.sizes) == {"x": 5, "y": 2, "triple_dim_0": 3}
    np.testing.assert_array_equal(ds.x, GRID["x"])
    X, Y = np.meshgrid(GRID["x"], GRID["y"], indexing="ij")
    ok = X >= 0
    # status 0 exactly where sqrt(x) exists; the failure is recorded with its message
    np.testing.assert_array_equal(ds.status.values == 0, ok)
    assert set(ds.status.values[~ok].ravel()) == {3}   # ValueError: invalid_parameter
    assert all("math domain error" in m for m in ds.message.values[~ok].ravel())
    assert all(m == "" for m in ds.message.values[ok].ravel())
    np.testing.assert_array_equal(ds.total.values[ok], (X + Y)[ok])
    np.testing.assert_array_equal(ds.root.values[ok], np.sqrt(X[ok]))
    assert np.all(np.isnan(ds.root.values[~ok]))
    np.testing.assert_array_equal(ds.triple.values[ok], np.stack([X, Y, X * Y], -1)[ok])
    # one evaluation per point, every point
    ev = sweep_points.evaluations(counter)
    assert sorted(ev) == sorted(zip(X.ravel(), Y.ravel()))


def test_gaits_equal_find_gait_and_warm_starts_agree_to_the_tolerance():
    model = sm.models.Bounding
    one = sm.sweep.gaits(model, GAIT_GRID, chunks=1, progress=False)
    assert (one.status == 0).all(), one.message.values
    assert one.z.dims == ("forward_speed", "touchdown_anterior", "touchdown_posterior", "coordinate")
    assert list(one.coordinate.values) == ["y", "theta", "xd", "yd", "thetad"]
    assert one.forward_speed.attrs["units"] == "m/s" and one.period.attrs["units"] == "s"
    assert one.eigenvalues.dtype == complex
    # chunks=1: every point is sm.find_gait's own continuation, value for value
    for v in GAIT_GRID["forward_speed"]:
        for ga in GAIT_GRID["touchdown_anterior"]:
            g = sm.find_gait(sm.models.Bounding(), v, (ga, 0.26))
            pt = one.sel(forward_speed=v, touchdown_anterior=ga, touchdown_posterior=0.26)
            np.testing.assert_array_equal(pt.z.values, g.z)
            np.testing.assert_array_equal(pt.eigenvalues.values, g.eigenvalues)
            assert float(pt.spectral_radius) == g.nontrivial_spectral_radius
            assert float(pt.period) == g.period and float(pt.energy) == g.energy
            # and the point is the gait requested: xd = v on the anterior touchdown section
            assert float(pt.z.sel(coordinate="xd")) == pytest.approx(v, abs=1e-9)
    # chunks=4: warm starts along the grid; the same gaits to the fixed-point tolerance
    four = sm.sweep.gaits(model, GAIT_GRID, chunks=4, progress=False)
    assert (four.status == 0).all()
    np.testing.assert_allclose(four.z, one.z, atol=1e-6)
    np.testing.assert_allclose(four.spectral_radius, one.spectral_radius, atol=1e-5)


def test_closed_loop_symmetric_policy_has_the_root_locus_radius():
    # (32)-(33) about the passive gait: the gait is the closed loop's fixed point, and the
    # non-trivial radius equals sm.studies.bounding.root_locus's at the same c (an independent path).
    grid = {"forward_speed": [1.2], "touchdown_anterior": [0.165], "touchdown_posterior": [0.26]}
    c = 0.3
    ds = sm.sweep.gaits(sm.models.Bounding, grid, policy=lambda g: sm.policies.SymmetricTouchdown(g, c),
                        chunks=1, progress=False, threads=1)
    assert int(ds.status.squeeze()) == 0
    g = sm.find_gait(sm.models.Bounding(), 1.2, (0.165, 0.26))
    rl = sm.studies.bounding.root_locus(g, [c], check=False)
    assert float(ds.spectral_radius.squeeze()) == pytest.approx(float(rl.spectral_radius[0]), abs=1e-7)
    np.testing.assert_allclose(ds.z.values.ravel(), g.z, atol=1e-9)


def test_failing_gait_points_are_recorded_not_fatal():
    # 3.0 rad is outside the traits' touchdown range (ValueError: invalid_parameter); at
    # 40 m/s neither the continuation from the seeds nor the global search finds a gait
    # (NoGaitError: no_gait, the search's attempts in the message)
    grid = {"forward_speed": [1.2, 40.0], "touchdown_anterior": [0.20, 3.0], "touchdown_posterior": [0.26]}
    ds = sm.sweep.gaits(sm.models.Bounding, grid, chunks=4, progress=False, threads=1)
    st, msg = ds.status.values.squeeze(-1), ds.message.values.squeeze(-1)
    np.testing.assert_array_equal(st, [[0, 3], [6, 3]])
    assert "touchdown" in msg[0, 1] and msg[0, 1].startswith("ValueError")
    assert msg[1, 0].startswith("NoGaitError") and "the search made" in msg[1, 0] and msg[0, 0] == ""
    z = ds.z.values.squeeze(2)
    assert np.all(np.isfinite(z[0, 0])) and np.all(np.isnan(z[st != 0]))
    assert sm.sweep.STATUS[6] == "no_gait" and sm.sweep.STATUS[3] == "invalid_parameter"


@pytest.mark.parametrize("grid, name", [
    ({}, "grid"),
    ({"x": []}, "grid['x']"),
    ({"x": [1.0, np.nan]}, "grid['x']"),
    ({"x": [1.0, np.inf]}, "non-finite"),
    ({"x": [[1.0, 2.0]]}, "1-D"),
])
def test_bad_grids_raise_value_error_naming_them(grid, name):
    with pytest.raises(ValueError, match=name.replace("[", r"\[").replace("]", r"\]")):
        sm.sweep.run(sweep_points.closed_form, grid, progress=False)


def test_bad_gait_grids_raise_value_error_naming_them():
    base = dict(forward_speed=[1.2], touchdown_anterior=[0.2], touchdown_posterior=[0.26])
    with pytest.raises(ValueError, match="unknown name 'stifness'"):
        sm.sweep.gaits(sm.models.Bounding, {**base, "stifness": [7000.0]}, progress=False)
    with pytest.raises(ValueError, match="missing 'forward_speed'"):
        sm.sweep.gaits(sm.models.Bounding, {k: v for k, v in base.items() if k != "forward_speed"},
                       progress=False)
    with pytest.raises(ValueError, match=r"grid\['stiffness'\]: non-finite"):
        sm.sweep.gaits(sm.models.Bounding, {**base, "stiffness": [np.nan]}, progress=False)
    with pytest.raises(ValueError, match="chunks"):
        sm.sweep.run(sweep_points.closed_form, GRID, chunks=0, progress=False)
    with pytest.raises(ValueError, match="'x' is a grid name"):
        sm.sweep.run(lambda x: {"x": x}, {"x": [1.0]}, progress=False)
    with pytest.raises(TypeError, match="model"):
        sm.sweep.gaits(object, base, progress=False)


def test_slip_sweep_takes_touchdown():
    # the SLIP's one gait parameter is 'touchdown'; the seed (2.99 m/s, 0.30) is a gait
    ds = sm.sweep.gaits(sm.models.SLIP, {"forward_speed": [2.9907541507601008], "touchdown": [0.30]},
                        chunks=1, progress=False)
    assert "touchdown" in ds.dims and int(ds.status.squeeze()) == 0
    np.testing.assert_allclose(ds.z.values.ravel(), [1.0, 2.9907541507601008], atol=1e-7)


def test_progress_bar_shows_chunks_and_points_and_is_silenced(capsys):
    sm.sweep.run(sweep_points.closed_form, GRID, chunks=5, progress=True, threads=1)
    err = capsys.readouterr().err
    assert "10/10" in err and "chunks 2/2" in err
    sm.sweep.run(sweep_points.closed_form, GRID, chunks=5, progress=False, threads=1)
    assert capsys.readouterr().err == ""


# --- stores -------------------------------------------------------------------------------

def test_store_resumes_without_recomputing_and_refuses_another_grid(tmp_path, counter):
    store = tmp_path / "atlas.zarr"
    reset(counter)
    first = sm.sweep.run(sweep_points.closed_form, GRID, store=store, chunks=3, progress=False)
    assert len(sweep_points.evaluations(counter)) == 10
    reset(counter)
    again = sm.sweep.run(sweep_points.closed_form, GRID, store=store, chunks=3, progress=False)
    assert sweep_points.evaluations(counter) == []          # every chunk from the store
    xr.testing.assert_identical(again, first)
    stored = sm.sweep.open_store(store)
    np.testing.assert_array_equal(stored.status.values, first.status.values)
    np.testing.assert_array_equal(stored.total.values, first.total.values)
    other = {"x": GRID["x"] + 1.0, "y": GRID["y"]}
    with pytest.raises(ValueError, match="holds another sweep"):
        sm.sweep.run(sweep_points.closed_form, other, store=store, chunks=3, progress=False)
    with pytest.raises(ValueError, match="holds another sweep"):
        sm.sweep.run(sweep_points.closed_form, GRID, store=store, chunks=4, progress=False)
    assert sweep_points.evaluations(counter) == []


def test_a_gait_store_reads_back_as_its_run_labelled_it(tmp_path):
    # the SLIP's 'touchdown' (renamed from its gait parameter), the section's coordinates
    # and the attributes come back from the store, in a directory made for it
    store = tmp_path / "new" / "dir" / "slip.zarr"
    grid = {"forward_speed": [2.9907541507601008, 3.0], "touchdown": [0.30]}
    ds = sm.sweep.gaits(sm.models.SLIP, grid, chunks=1, progress=False, store=store)
    assert int((ds.status == 0).sum()) >= 1
    xr.testing.assert_identical(sm.sweep.open_store(store), ds)
    assert list(ds.coordinate.values) == list(sm.sweep.open_store(store).coordinate.values)


def test_killed_driver_resumes_from_its_store(tmp_path, counter):
    import sweep_driver
    store = tmp_path / "killed.zarr"
    env = dict(os.environ, STRIDEMAP_SWEEP_SLEEP="0.15")
    reset(counter)
    p = subprocess.Popen([sys.executable, str(HERE / "sweep_driver.py"), str(store)], env=env)
    try:
        deadline = time.monotonic() + 90
        while len(sweep_points.evaluations(counter)) < 14 and time.monotonic() < deadline:
            assert p.poll() is None, "the driver ended before it was killed"
            time.sleep(0.02)
        p.send_signal(signal.SIGKILL)
        p.wait(30)
    finally:
        if p.poll() is None:
            p.kill()
    before = sweep_points.evaluations(counter)
    n = sweep_driver.GRID["x"].size * sweep_driver.GRID["y"].size
    assert 14 <= len(before) < n
    done = np.asarray(sm.sweep.open_store(store).status.values.ravel() >= 0)
    stored = int(done.sum())
    # at most the chunk in flight is lost (one thread: one chunk), whole chunks only
    assert stored % sweep_driver.CHUNKS == 0 and len(before) - stored < sweep_driver.CHUNKS + 1
    reset(counter)
    resumed = sm.sweep.run(sweep_points.closed_form, sweep_driver.GRID, store=store, chunks=sweep_driver.CHUNKS,
                           progress=False)
    after = sweep_points.evaluations(counter)
    # exactly the points of the chunks not stored, none of a stored chunk
    X, Y = np.meshgrid(sweep_driver.GRID["x"], sweep_driver.GRID["y"], indexing="ij")
    missing = sorted(zip(X.ravel()[~done], Y.ravel()[~done]))
    assert sorted(after) == missing
    reset(counter)
    fresh = sm.sweep.run(sweep_points.closed_form, sweep_driver.GRID, chunks=sweep_driver.CHUNKS, progress=False)
    xr.testing.assert_identical(resumed, fresh)


# --- Dask ---------------------------------------------------------------------------------

def test_local_cluster_equals_in_process(client, counter):
    local = sm.sweep.gaits(sm.models.Bounding, GAIT_GRID, chunks=2, progress=False)
    remote = sm.sweep.gaits(sm.models.Bounding, GAIT_GRID, chunks=2, client=client, progress=False)
    xr.testing.assert_identical(remote, local)
    # a closed loop whose policy is a lambda (cloudpickle) too
    point = {"forward_speed": [1.2], "touchdown_anterior": [0.165], "touchdown_posterior": [0.26]}
    runs = [sm.sweep.gaits(sm.models.Bounding, point, policy=lambda g: sm.policies.SymmetricTouchdown(g, 0.26),
                           chunks=1, progress=False, **kw) for kw in ({}, {"client": client})]
    xr.testing.assert_identical(runs[1], runs[0])
    assert float(runs[0].spectral_radius.squeeze()) < 1   # (32)-(33) stabilises this gait (notebook 01)
    # the tasks ran in the worker processes, not here
    reset(counter)
    sm.sweep.run(sweep_points.closed_form, GRID, chunks=2, client=client, progress=False)
    assert len(sweep_points.evaluations(counter)) == 10
    pids = set(client.run(os.getpid).values())
    assert os.getpid() not in pids and len(pids) == 2


def test_killed_worker_chunk_is_recomputed(client, counter, tmp_path):
    # chunks of 2 points, 0.1 s each: a worker is killed right after it recorded the first
    # point of a chunk (while it sleeps in that point), so that chunk is in flight
    grid = {"x": np.linspace(0.0, 5.0, 16), "y": np.array([1.0, 2.0])}
    reset(counter)
    expected = sm.sweep.run(sweep_points.closed_form, grid, chunks=2, progress=False)
    client.run(lambda: os.environ.__setitem__("STRIDEMAP_SWEEP_SLEEP", "0.1"))
    reset(counter)
    killed = []

    def kill_one():
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            ev = sweep_points.evaluations(counter, pids=True)
            pids = [p for p, _ in ev]
            odd = [p for p in set(pids) if pids.count(p) % 2 == 1 and pids.count(p) >= 3]
            if odd:
                os.kill(odd[0], signal.SIGKILL)
                killed.append((odd[0], [pt for p, pt in ev if p == odd[0]][-1], len(ev)))
                return
            time.sleep(0.005)

    t = threading.Thread(target=kill_one, daemon=True)
    t.start()
    try:
        ds = sm.sweep.run(sweep_points.closed_form, grid, chunks=2, client=client, progress=False,
                          store=tmp_path / "w.zarr")
    finally:
        t.join(60)
        client.run(lambda: os.environ.__setitem__("STRIDEMAP_SWEEP_SLEEP", "0"))
    assert killed, "no worker was killed"
    pid, in_flight, at = killed[0]
    assert at < 32, "the worker was killed after the sweep"
    xr.testing.assert_identical(ds, expected)
    ev = sweep_points.evaluations(counter, pids=True)
    # the killed chunk ran again in another process: its recorded point twice
    again = [p for p, pt in ev if pt == in_flight]
    assert len(again) == 2 and again[0] == pid and again[1] != pid
    assert sorted(set(pt for _, pt in ev)) == sorted(expected_points(grid))
    client.wait_for_workers(2, timeout=60)
    assert pid not in client.run(os.getpid).values()


def expected_points(grid):
    X, Y = np.meshgrid(grid["x"], grid["y"], indexing="ij")
    return list(zip(X.ravel(), Y.ravel()))


def test_basin_sampling_chunked_equals_its_chunks_and_the_cluster(client):
    C = sm.studies.minitaur.table_controller(2.25)
    S = np.eye(6) / 1e-4   # V = |dx|^2 / 1e-4: samples within 1e-2 of z* in norm... scaled below
    rho = 4.0
    local = sm.basin.sampling_estimate(C, S, rho, samples=24, chunks=8, seed=5, max_strides=40)
    remote = sm.basin.sampling_estimate(C, S, rho, samples=24, chunks=8, seed=5, max_strides=40, client=client)
    for name in ("dx0", "converged", "status", "strides"):
        np.testing.assert_array_equal(getattr(remote, name), getattr(local, name))
    assert remote.rho == local.rho
    # each chunk is sample_ellipsoid + iterate with the generator seeded (seed, k)
    F = sm.basin.ClosedLoop(C)
    for k in range(3):
        dx = sm.basin.sample_ellipsoid(S, rho, 8, np.random.default_rng([5, k]), distribution="level")
        np.testing.assert_array_equal(local.dx0[8 * k:8 * k + 8], dx)
        conv, status, strides, _ = sm.basin.iterate(F, F.z_star + dx, S=S, max_strides=40)
        np.testing.assert_array_equal(local.converged[8 * k:8 * k + 8], conv)
        np.testing.assert_array_equal(local.strides[8 * k:8 * k + 8], strides)


# --- pickling -----------------------------------------------------------------------------

def _models():
    return [sm.models.SLIP(mass=70.0), sm.models.Bounding(stiffness=7500.0), sm.models.Minitaur(),
            sm.models.Minitaur.step_down(0.01, 0.3, mass=2.5), sm.models.Pronking(seed_mass_form=False, damping=15.0)]


@pytest.mark.parametrize("model", _models(), ids=lambda m: m.name)
def test_models_pickle_and_round_trip_equal(model):
    m2 = pickle.loads(pickle.dumps(model))
    assert type(m2) is type(model)
    assert m2.parameter_names == model.parameter_names
    np.testing.assert_array_equal(m2.parameter_values, model.parameter_values)
    if isinstance(model, sm.models.Minitaur):
        assert (m2.leg.upper, m2.leg.lower, m2.leg.foot) == (model.leg.upper, model.leg.lower, model.leg.foot)
        assert m2.terrain.edges == model.terrain.edges and m2.terrain.heights == model.terrain.heights
    if isinstance(model, sm.models.Pronking):
        assert m2.seed_mass_form == model.seed_mass_form
    # the same stride from the traits' seed, bit for bit
    tr = model.traits
    seed = tr.seeds[0]
    pol = tr.policy(seed.gait_parameters)
    z = np.asarray(seed.z, float)
    P1, P2 = sm.ReturnMap(model, pol), sm.ReturnMap(m2, pol)
    np.testing.assert_array_equal(P2(z), P1(z))


@pytest.mark.parametrize("cls, state", [(sm.models.SLIP, (np.zeros(3),)),
                                         (sm.models.Bounding, (np.zeros(6), 1)),
                                         (sm.models.Pronking, (np.zeros(10), True)),
                                         (sm.models.Minitaur, (np.zeros(5),))])
def test_a_corrupt_pickle_state_is_a_named_error(cls, state):
    # a parameter vector of the wrong size, or a state tuple of the wrong length
    obj = cls.__new__(cls)
    with pytest.raises(ValueError, match=f"state.*invalid {cls.__name__} pickle state"):
        obj.__setstate__(state)


def test_return_maps_and_policies_pickle_and_round_trip_equal():
    g = sm.find_gait(sm.models.Bounding(), 1.2, (0.165, 0.26))
    policies = [(sm.models.Bounding(), sm.policies.FixedTouchdown(anterior=0.2, posterior=0.26)),
                (sm.models.SLIP(), sm.policies.FixedTouchdown(angle=0.3)),
                (g.model, sm.policies.SymmetricTouchdown(g, 0.3)),
                (g.model, sm.policies.BoundingController(g, 0.3, K=0.2, K_vel=0.1)),
                (sm.models.Minitaur(), sm.policies.VirtualPivot(d_p=0.01, d_a=0.01)),
                (sm.models.Pronking(), sm.policies.PronkPitchControl(forward_speed=0.9))]
    for model, pol in policies:
        P = sm.ReturnMap(model, pol, rtol=1e-9, atol=1e-9, max_events=30)
        P2 = pickle.loads(pickle.dumps(P))
        pol2 = pickle.loads(pickle.dumps(pol))
        assert repr(pol2) == repr(pol) and repr(P2) == repr(P)
        assert P2.alpha_names == P.alpha_names and P2.section_name == P.section_name
        np.testing.assert_array_equal(P2.alpha, P.alpha)
        np.testing.assert_array_equal(sm.ReturnMap(model, pol2).alpha, sm.ReturnMap(model, pol).alpha)
        assert P2._options == P._options
        z = g.z if isinstance(model, sm.models.Bounding) else np.asarray(model.traits.seeds[0].z, float)
        np.testing.assert_array_equal(*(_outcome(Q, z) for Q in (P2, P)))


def _outcome(P, z):
    """P(z), or the exception's type and message (the pronk's seed state violates the
    pitch controller's positioning constraint: the same failure, in the same words)."""
    try:
        return P(z)
    except sm.StrideError as err:
        return np.array([type(err).__name__, str(err)])
