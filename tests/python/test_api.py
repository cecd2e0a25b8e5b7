"""The binding surface: shapes, names, batches, trajectories, typed errors, argument
validation, and the analysis helpers (dlqr, stability, fixed_point)."""
import math
import re
import signal
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
import scipy.linalg

import stridemap as sm
from conftest import BOUNDING_TD, BOUNDING_Z, strides_lasting
from sandbox import describe

# Runs against an installed wheel too (tests/packaging/test_wheel.py).
pytestmark = pytest.mark.wheel_safe

FT = sm.policies.FixedTouchdown
L, L0 = 0.276, 0.323   # Table I: hip_to_com, leg_length

#: A row that falls: a small perturbation of the fixed point grows (eigenvalue 2.05)
#: until, after several bounds, the anterior hip reaches the ground (the scipy
#: reference falls at the same time, t = 1.7523 s).
FALLING_Z = BOUNDING_Z + 1e-3
#: Anterior hip above the leg length: not an anterior touchdown state.
HIGH_Z = np.array([1.0, 0.0, 1.0, 0.0, 0.0])
#: Apex state (y, theta, xd, thetad) of the symmetric gait at 1.2 m/s.
APEX_Z = np.array([0.3230862520, 0.0, 1.2, -4.685648620])


def status_code(name):
    return {v: k for k, v in sm.STATUS.items()}[name]


# -- names, shapes and dtypes --------------------------------------------------------------

def test_exports_and_exception_hierarchy():
    for name in sm.__all__:
        assert hasattr(sm, name), name
    for cls in (sm.FallError, sm.NoTouchdownError, sm.NoLiftoffError, sm.IntegratorError,
                sm.InvalidStateError, sm.SectionNotReachedError, sm.ConstraintViolationError):
        assert issubclass(cls, sm.StrideError)
    assert issubclass(sm.StrideError, RuntimeError)
    assert issubclass(sm.ConvergenceError, RuntimeError)
    assert not issubclass(sm.ConvergenceError, sm.StrideError)
    assert sm.STATUS == {0: "ok", 1: "fell", 2: "no_touchdown", 3: "no_liftoff",
                         4: "integrator_failure", 5: "invalid_state", 6: "section_not_reached",
                         7: "constraint_violated", 8: "invalid_parameter", 9: "cancelled"}


def test_models_describe_themselves():
    b = sm.models.Bounding()
    assert b.name == "Bounding"
    assert b.parameter_names == ["mass", "inertia", "hip_to_com", "leg_length", "stiffness", "gravity"]
    np.testing.assert_array_equal(b.parameter_values, [20.865, 1.39, 0.276, 0.323, 7040.0, 9.81])
    assert b.state_names == ["x", "y", "theta", "xd", "yd", "thetad"]
    assert b.phase_names == ["flight", "stance_anterior", "stance_posterior", "double_stance"]
    assert {"touchdown_anterior", "touchdown_posterior", "liftoff_anterior", "liftoff_posterior",
            "apex"} <= set(b.guard_names)
    s = sm.models.SLIP(mass=70.0)
    assert sm.models.parameters(s) == {"mass": 70.0, "stiffness": 20000.0, "leg_length": 1.0, "gravity": 9.81}
    assert s.state_names == ["x", "y", "xd", "yd"]


CASES = [
    # (model factory, policy, section, z, coordinates)
    (sm.models.SLIP, FT(angle=0.3), None, [1.0, 3.0], ["y", "xd"]),
    (sm.models.Bounding, FT(anterior=0.20, posterior=0.26), None, BOUNDING_Z,
     ["y", "theta", "xd", "yd", "thetad"]),
    (sm.models.Bounding, FT(anterior=0.20, posterior=0.26), "apex", APEX_Z, ["y", "theta", "xd", "thetad"]),
]


@pytest.mark.parametrize("factory, policy, section, z, coordinates", CASES, ids=["slip", "bounding", "bounding-apex"])
def test_shapes_dtypes_and_names(factory, policy, section, z, coordinates):
    model = factory()
    P = sm.ReturnMap(model, policy, section)
    n = len(coordinates)
    slots = ["touchdown_angle"] if policy.angle is not None else ["touchdown_anterior", "touchdown_posterior"]
    assert P.dim == n and P.coordinates == coordinates
    assert P.alpha_names == list(model.parameter_names) + slots
    np.testing.assert_array_equal(P.alpha, list(model.parameter_values) + policy.slots(model)[1])
    z1 = P(z)
    assert z1.shape == (n,) and z1.dtype == np.float64
    z1j, A = P.jacobian(z)
    assert A.shape == (n, n) and A.dtype == np.float64
    z1p, Ap, B = P.parameter_jacobian(z)
    assert B.shape == (n, len(P.alpha_names)) and B.dtype == np.float64
    for out in (z1, A, B):
        assert np.all(np.isfinite(out))
    # Any numeric sequence is accepted for z: lists, tuples, other dtypes.
    np.testing.assert_array_equal(P(list(z)), z1)
    np.testing.assert_array_equal(P(tuple(np.float32(v) for v in z)), P(np.float32(z).astype(float)))
    stride = P.evaluate(z, derivatives="all")
    np.testing.assert_array_equal(stride.z, z1p)
    assert stride.period > 0 and stride.phases and stride.events
    assert set(stride.events[0]) == {"guard", "time", "from", "to", "x", "p"}
    assert "section=" in repr(P) and model.name in repr(P)


def test_alpha_argument_equals_a_rebuilt_map(bounding, bounding_map):
    np.testing.assert_array_equal(bounding_map(BOUNDING_Z, alpha=bounding_map.alpha), bounding_map(BOUNDING_Z))
    alpha = bounding_map.alpha.copy()
    alpha[bounding_map.alpha_names.index("touchdown_posterior")] = 0.25
    alpha[bounding_map.alpha_names.index("stiffness")] = 7500.0
    other = sm.ReturnMap(sm.models.Bounding(stiffness=7500.0), FT(anterior=0.20, posterior=0.25))
    # Same computation with the same numbers: identical results.
    np.testing.assert_array_equal(bounding_map(BOUNDING_Z, alpha=alpha), other(BOUNDING_Z))
    np.testing.assert_array_equal(bounding_map.jacobian(BOUNDING_Z, alpha=alpha)[1], other.jacobian(BOUNDING_Z)[1])


# -- batch ---------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def batch_rows():
    rng = np.random.default_rng(7)
    good = BOUNDING_Z + rng.normal(size=(5, 5)) * [1e-4, 1e-4, 1e-3, 1e-3, 1e-2]
    rows = np.vstack([good[:2], np.full(5, np.nan), good[2:4], FALLING_Z, HIGH_Z, good[4:]])
    expected = ["ok", "ok", "invalid_state", "ok", "ok", "fell", "invalid_state", "ok"]
    return rows, expected


def test_batch_equals_serial_and_reports_status_per_sample(bounding_map, batch_rows):
    Z, expected = batch_rows
    Z1, status = bounding_map.batch(Z)
    assert Z1.shape == Z.shape and Z1.dtype == np.float64 and status.shape == (len(Z),)
    assert [sm.STATUS[s] for s in status] == expected
    for z, z1, s in zip(Z, Z1, status):
        if s == 0:
            # Same deterministic computation as the serial call: identical.
            np.testing.assert_array_equal(z1, bounding_map(z))
            continue
        assert np.all(np.isnan(z1))
        if np.all(np.isfinite(z)):
            # The serial call raises the StrideError whose status the batch reported.
            with pytest.raises(sm.StrideError) as info:
                bounding_map(z)
            assert info.value.status == sm.STATUS[s]
        else:
            with pytest.raises(ValueError, match=r"\bz\b"):
                bounding_map(z)


def test_batch_jacobians_equal_serial(bounding_map, batch_rows):
    Z, expected = batch_rows
    Z1, J, status = bounding_map.batch(Z, jacobian=True)
    assert J.shape == (len(Z), 5, 5)
    for z, z1, j, s in zip(Z, Z1, J, status):
        if s == 0:
            z1s, js = bounding_map.jacobian(z)
            np.testing.assert_array_equal(j, js)
            np.testing.assert_array_equal(z1, z1s)
        else:
            assert np.all(np.isnan(j))


def test_batch_threads_1_and_2_are_identical(bounding_map, batch_rows):
    Z, _ = batch_rows
    Z = np.vstack([Z] * 4)
    one = bounding_map.batch(Z, jacobian=True, threads=1)
    two = bounding_map.batch(Z, jacobian=True, threads=2)
    default = bounding_map.batch(Z, jacobian=True)
    for a, b, c in zip(one, two, default):
        np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(a, c)


def test_batch_with_per_sample_parameters(bounding_map):
    names = bounding_map.alpha_names
    alphas = np.tile(bounding_map.alpha, (4, 1))
    alphas[1, names.index("touchdown_anterior")] = 0.21
    alphas[2, names.index("mass")] = 21.5
    alphas[3, names.index("mass")] = -1.0          # invalid parameters: a status, no exception
    Z = np.tile(BOUNDING_Z, (4, 1))
    Z1, status = bounding_map.batch(Z, alphas)
    for i in range(3):
        assert status[i] == 0
        np.testing.assert_array_equal(Z1[i], bounding_map(Z[i], alpha=alphas[i]))
    # Its own status, not that of a bad state; the serial call names the parameter.
    assert sm.STATUS[status[3]] == "invalid_parameter" and np.all(np.isnan(Z1[3]))
    with pytest.raises(ValueError, match="mass"):
        bounding_map(Z[3], alpha=alphas[3])


def _run_child(code, timeout=120):
    """Runs ``code`` in a fresh interpreter; returns (exit code, stdout, stderr)."""
    import subprocess
    import sys
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=timeout)
    return r.returncode, r.stdout, r.stderr


_CHILD_SETUP = """
import resource, numpy as np, stridemap as sm
P = sm.ReturnMap(sm.models.Bounding(), sm.policies.FixedTouchdown(anterior=0.20, posterior=0.26))
z = np.array({z!r})
serial = P(z)
def vm_size():
    for line in open("/proc/self/status"):
        if line.startswith("VmSize:"):
            return int(line.split()[1]) * 1024
""".format(z=BOUNDING_Z.tolist())


def test_batch_thread_count_is_capped():
    # threads=10**6 under a 3 GiB address-space limit: a thread per requested worker
    # (8 MiB of stack each) would exceed it; the count is capped to the rows and the
    # cores, so the batch completes with the serial results.
    code = _CHILD_SETUP + """
resource.setrlimit(resource.RLIMIT_AS, (3 << 30, 3 << 30))
Z1, status = P.batch(np.tile(z, (8, 1)), threads=10**6)
assert (status == 0).all() and (Z1 == serial).all()
print("ok")
"""
    rc, out, err = _run_child(code)
    assert rc == 0 and out.strip() == "ok", (rc, out, err)


def test_batch_failed_thread_spawn_is_an_exception():
    # With the address space limited to what the process uses plus 12 MiB, the first
    # thread (the batch's runner, 8 MiB stack) starts and the next cannot: a RuntimeError,
    # not an abort of the interpreter; afterwards the process goes on.
    code = _CHILD_SETUP + """
limit = vm_size() + (12 << 20)
resource.setrlimit(resource.RLIMIT_AS, (limit, resource.RLIM_INFINITY))
try:
    P.batch(np.tile(z, (64, 1)), threads=2)
except RuntimeError as e:
    print("RuntimeError:", e)
else:
    print("returned")
resource.setrlimit(resource.RLIMIT_AS, (resource.RLIM_INFINITY, resource.RLIM_INFINITY))
assert (P(z) == serial).all()
print("usable")
"""
    rc, out, err = _run_child(code)
    assert rc == 0, (rc, out, err)
    lines = out.strip().splitlines()
    assert lines[-1] == "usable" and lines[0].startswith("RuntimeError:"), out
    assert "thread" in lines[0] or "Resource temporarily unavailable" in lines[0], lines[0]


def test_batch_of_no_rows(bounding_map):
    Z1, status = bounding_map.batch(np.zeros((0, 5)))
    assert Z1.shape == (0, 5) and status.shape == (0,)


class _Interrupted(Exception):
    pass


def test_batch_checks_for_interrupts(bounding_map):
    # STYLE: long calls release the GIL and poll for Ctrl-C. A signal handler that raises
    # must stop a batch of ~20 s of work (strides with Jacobians on one thread, as many as
    # this machine makes in 20 s) within a fraction of a second of the alarm at 0.3 s.
    def handler(signum, frame):
        raise _Interrupted

    Z = np.tile(BOUNDING_Z, (strides_lasting(bounding_map, 20.0, jacobian=True), 1))
    old = signal.signal(signal.SIGALRM, handler)
    t0 = time.perf_counter()
    try:
        signal.setitimer(signal.ITIMER_REAL, 0.3)
        with pytest.raises(_Interrupted):
            bounding_map.batch(Z, jacobian=True, threads=1)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    assert time.perf_counter() - t0 < 2.0


def test_concurrent_python_threads_match_serial(bounding_map):
    # Models are immutable and work memory is per thread: calls from several Python
    # threads at once give the serial results.
    rng = np.random.default_rng(3)
    Z = BOUNDING_Z + rng.normal(size=(16, 5)) * [1e-4, 1e-4, 1e-3, 1e-3, 1e-2]
    serial = [bounding_map.jacobian(z) for z in Z]
    with ThreadPoolExecutor(max_workers=4) as pool:
        threaded = list(pool.map(bounding_map.jacobian, Z))
    for (za, Aa), (zb, Ab) in zip(serial, threaded):
        np.testing.assert_array_equal(za, zb)
        np.testing.assert_array_equal(Aa, Ab)


def test_many_concurrent_calls_are_bitwise_serial(slip_map):
    # 4000 Jacobians from 8 Python threads at once (each releases the GIL and uses its
    # thread's workspace) equal the serial ones bitwise, and so do batches run from
    # several threads at once, each with two workers.
    rng = np.random.default_rng(11)
    Z = np.array([1.0, 3.0]) + rng.normal(size=(4000, 2)) * [1e-3, 1e-2]
    serial = [slip_map.jacobian(z) for z in Z]
    with ThreadPoolExecutor(max_workers=8) as pool:
        threaded = list(pool.map(slip_map.jacobian, Z))
    for (za, Aa), (zb, Ab) in zip(serial, threaded):
        np.testing.assert_array_equal(za, zb)
        np.testing.assert_array_equal(Aa, Ab)
    chunks = np.array_split(Z, 8)
    with ThreadPoolExecutor(max_workers=4) as pool:
        batches = list(pool.map(lambda c: slip_map.batch(c, jacobian=True, threads=2), chunks))
    np.testing.assert_array_equal(np.vstack([b[0] for b in batches]), np.array([z for z, _ in serial]))
    np.testing.assert_array_equal(np.vstack([b[1] for b in batches]), np.array([A for _, A in serial]))


# -- simulate --------------------------------------------------------------------------------

@pytest.mark.parametrize("which", ["bounding", "slip"])
def test_simulate_records_continuous_strides(which, bounding_map, slip_map):
    P, z0 = (bounding_map, BOUNDING_Z) if which == "bounding" else (slip_map, np.array([1.0, 3.0]))
    strides, dt = 3, 1e-3
    tr = P.simulate(z0, strides=strides, dense_dt=dt)
    n = len(tr.t)
    nx = len(P.model.state_names)
    assert tr.x.shape == (n, nx) and tr.phase.shape == (n,)
    assert tr.state_names == list(P.model.state_names) and tr.phase_names == list(P.model.phase_names)
    # Times: from 0, non-decreasing (an event time is recorded once for each adjacent
    # phase), dense samples at most dense_dt apart.
    assert tr.t[0] == 0.0
    assert np.all(np.diff(tr.t) >= 0.0)
    assert np.max(np.diff(tr.t)) <= dt * (1 + 1e-9)
    # Phase labels index phase_names and follow each stride's phase sequence.
    assert set(np.unique(tr.phase)) <= set(range(len(tr.phase_names)))
    labels = [tr.phase_names[i] for i in tr.phase]
    runs = [lab for k, lab in enumerate(labels) if k == 0 or lab != labels[k - 1]]
    expected = []
    z = z0
    for _ in range(strides):
        stride = P.evaluate(z)
        expected += stride.phases
        z = stride.z
    merged = [lab for k, lab in enumerate(expected) if k == 0 or lab != expected[k - 1]]
    assert runs == merged
    # Section states: z_{k+1} = P(z_k), the same computation as the map.
    assert len(tr.z) == strides + 1
    np.testing.assert_array_equal(tr.z[0], z0)
    for k in range(strides):
        np.testing.assert_array_equal(tr.z[k + 1], P(tr.z[k]))
    # Events: in time order, named by the model's guards, each on a recorded sample with
    # the recorded state (x continued across strides).
    times = [e["time"] for e in tr.events]
    assert times == sorted(times) and len(tr.events) >= 3 * strides
    for e in tr.events:
        assert e["guard"] in P.model.guard_names and e["from"] in tr.phase_names
        # exact equality by construction: the event's time and the sample recorded at it
        # are the same double, shifted by the same stride offset
        k = np.flatnonzero(tr.t == e["time"])
        assert k.size >= 1, e
        np.testing.assert_allclose(tr.x[k[0]], e["x"], rtol=0, atol=1e-12)
    # Continuity: between samples no position coordinate moves further than its largest
    # rate times the time step (x is shifted at each stride so that it continues, and the
    # section's lift restores the other positions). 1.1 allows for the rate's variation
    # over a step.
    jumps = np.abs(np.diff(tr.x[:, :nx // 2], axis=0)).max(axis=0)
    vmax = np.abs(tr.x[:, nx // 2:]).max(axis=0)
    assert np.all(jumps <= 1.1 * vmax * dt + 1e-12), (jumps, vmax * dt)
    # The last sample is the final section state (bounding: z = x[1:]).
    if which == "bounding":
        np.testing.assert_array_equal(tr.x[-1, 1:], tr.z[-1])
    assert tr.t[-1] == pytest.approx(sum(P.evaluate(z).period for z in tr.z[:-1]), rel=1e-12)


def test_dense_sampling_is_bounded(bounding_map):
    # A stride of 0.3735 s sampled every 1e-6 s would need 3.7e5 samples: max_samples
    # stops it with a ValueError before the memory grows (the core counts every sample it
    # records, at the dense times, the integrator steps and the events).
    opt = sm._core.SimulationOptions()
    assert opt.max_samples == 10 ** 6
    P = bounding_map._map
    with pytest.raises(ValueError, match="max_samples"):
        P.trajectory(BOUNDING_Z, None, 1e-6, 1000)
    ev, (t, x, ph) = P.trajectory(BOUNDING_Z, None, 1e-3, 1000)
    assert 373 <= len(t) <= 1000          # one sample per ms of the stride, plus steps and events
    np.testing.assert_array_equal(ev.z, bounding_map(BOUNDING_Z))
    assert np.max(np.diff(t)) <= 1e-3 * (1 + 1e-9) and t[-1] == ev.period
    # Below 1e-6 s (finer than the dense output resolves) or non-finite: rejected, naming it.
    for bad in (1e-7, -1.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="dense_dt"):
            bounding_map.simulate(BOUNDING_Z, dense_dt=bad)
    # P.simulate's own cap counts the samples of all its strides.
    with pytest.raises(ValueError, match="max_samples"):
        bounding_map.simulate(BOUNDING_Z, strides=3, max_samples=1000)
    tr = bounding_map.simulate(BOUNDING_Z, strides=1, max_samples=1000)
    assert len(tr.t) <= 1000
    for bad in (0, -5, 1.5, True):
        with pytest.raises((ValueError, TypeError), match="max_samples"):
            bounding_map.simulate(BOUNDING_Z, max_samples=bad)


# -- typed errors ----------------------------------------------------------------------------

def test_fall_error_carries_phase_time_and_state(bounding_map):
    with pytest.raises(sm.FallError) as info:
        bounding_map(FALLING_Z)
    err = info.value
    assert isinstance(err, sm.StrideError)
    assert err.status == "fell" and err.phase == "flight"
    # The scipy reference falls at t = 1.752255021 s (rtol 1e-12).
    assert err.time == pytest.approx(1.752255021, abs=1e-6)
    assert err.state.shape == (6,)
    # The guard that fired (hip_anterior_ground) is zero at the reported state: the
    # anterior hip y + L sin(theta) is on the ground (event location to ~1e-12).
    x = err.state
    assert "hip_anterior_ground" in str(err)
    assert x[1] + L * math.sin(x[2]) == pytest.approx(0.0, abs=1e-9)
    assert "flight" in str(err) and "t = 1.75" in str(err)
    # Batch evaluation reports the same failure as a status instead.
    assert bounding_map.batch(FALLING_Z[None])[1][0] == status_code("fell")


def test_invalid_state_error(bounding_map):
    with pytest.raises(sm.InvalidStateError) as info:
        bounding_map(HIGH_Z)
    err = info.value
    assert err.status == "invalid_state" and err.phase == "stance_anterior" and err.time == 0.0
    np.testing.assert_array_equal(err.state, HIGH_Z)
    # Below the ground: the same.
    with pytest.raises(sm.InvalidStateError):
        bounding_map([-0.1, 0.0, 1.0, 0.0, 0.0])
    with pytest.raises(sm.InvalidStateError):
        sm.ReturnMap(sm.models.SLIP(), FT(angle=0.3))([-1.0, 3.0])


def test_no_touchdown_error_at_the_closed_form_time(slip_map):
    # Closed form: dropped from 200 m the flight lasts sqrt(400 / g) = 6.4 s > max_phase_time
    # = 5 s; at t = 5 s, y = 200 - g t^2 / 2 = 77.375 m, yd = -g t, x = xd t.
    with pytest.raises(sm.NoTouchdownError) as info:
        slip_map([200.0, 1.0])
    err = info.value
    assert err.status == "no_touchdown" and err.phase == "flight" and err.time == 5.0
    np.testing.assert_allclose(err.state, [5.0, 200.0 - 9.81 * 12.5, 1.0, -9.81 * 5.0], rtol=1e-14)


def test_section_not_reached_and_integrator_errors(bounding):
    with pytest.raises(sm.SectionNotReachedError) as info:
        sm.ReturnMap(bounding, FT(anterior=0.2, posterior=0.26), max_events=1)(BOUNDING_Z)
    assert info.value.status == "section_not_reached" and info.value.time > 0
    # The message says what failed: the native backend names the exceeded option, a
    # SUNDIALS backend the failing call.
    for integrator, says in (("dop853", "max_steps = 1"), ("cvodes", "CVode")):
        with pytest.raises(sm.IntegratorError) as info:
            sm.ReturnMap(bounding, FT(anterior=0.2, posterior=0.26), max_steps=1, integrator=integrator)(BOUNDING_Z)
        assert info.value.status == "integrator_failure" and info.value.phase == "stance_anterior"
        assert says in str(info.value), (integrator, str(info.value))


# The next calls might not return: they run in the sandbox worker (see sandbox.py) under a
# 5 s limit, three orders of magnitude above their cost when they work (milliseconds).

def _stride_error(model, model_kwargs, policy_kwargs, options, z, call):
    model = getattr(sm.models, model)(**model_kwargs)
    P = sm.ReturnMap(model, FT(**policy_kwargs), **options)
    try:
        if call == "simulate":
            P.simulate(z)
        elif call == "batch":
            return ("status", sm.STATUS[int(P.batch(np.asarray([z], dtype=float))[1][0])])
        else:
            getattr(P, call)(z) if call != "map" else P(z)
    except sm.StrideError as err:
        return (type(err).__name__, err.status, err.phase, float(err.time))
    return None


#: (model, touchdown, max_phase_time, z, start of the stance): the SLIP's stance (0.21 s)
#: begins after the closed-form flight sqrt(2 (y - l0 cos gamma) / g) = 0.0954 s; the
#: bounding stride begins in its anterior stance (0.128 s).
_SLIP_LONG_STANCE = ("SLIP", dict(angle=0.3), 0.15, [1.0, 3.0], math.sqrt(2 * (1 - math.cos(0.3)) / 9.81))
_BOUNDING_LONG_STANCE = ("Bounding", dict(anterior=0.2, posterior=0.26), 0.1, list(BOUNDING_Z), 0.0)


@pytest.mark.parametrize("model, td, max_phase_time, z, t_stance, call", [
    (*_SLIP_LONG_STANCE, "map"), (*_SLIP_LONG_STANCE, "jacobian"),
    (*_BOUNDING_LONG_STANCE, "map"), (*_BOUNDING_LONG_STANCE, "batch"),
], ids=["slip-map", "slip-jacobian", "bounding-map", "bounding-batch"])
def test_stance_longer_than_max_phase_time_raises_no_liftoff(sandbox, model, td, max_phase_time, z, t_stance,
                                                            call):
    # Documented: a stance phase that exceeds max_phase_time is a NoLiftoffError (status
    # no_liftoff in a batch) in the stance phase, at the stride time where the phase ran
    # out (its start + max_phase_time). The flight before it is shorter than max_phase_time.
    out = sandbox.run(_stride_error, model, {}, td, dict(max_phase_time=max_phase_time), z, call, timeout=5)
    assert out[0] == "returned", describe(out)
    if call == "batch":
        assert out[1] == ("status", "no_liftoff")
    else:
        name, status, phase, t = out[1]
        assert (name, status) == ("NoLiftoffError", "no_liftoff")
        assert phase.startswith("stance")
        assert t == pytest.approx(t_stance + max_phase_time, rel=1e-12)


@pytest.mark.parametrize("model_kwargs, options", [
    ({}, dict(max_steps=1)),              # one step cannot finish the anterior stance
    ({"inertia": 1e-300}, {}),            # pitch dynamics 1e300 times too fast to resolve
], ids=["max_steps=1", "stiff"])
def test_simulate_fails_like_the_map(sandbox, model_kwargs, options):
    # simulate() runs the same strides as P(z) with a dense record; the integrator's
    # max_steps limit must hold there too, so it fails with the same IntegratorError.
    args = ("Bounding", model_kwargs, dict(anterior=0.2, posterior=0.26), options, list(BOUNDING_Z))
    out = sandbox.run(_stride_error, *args, "map", timeout=5)
    assert out[0] == "returned" and out[1][:2] == ("IntegratorError", "integrator_failure"), describe(out)
    out = sandbox.run(_stride_error, *args, "simulate", timeout=5)
    assert out[0] == "returned", describe(out)
    assert out[1] is not None and out[1][:2] == ("IntegratorError", "integrator_failure"), describe(out)


def test_find_gait_far_from_any_gait_raises_convergence_error(bounding):
    with pytest.raises(sm.ConvergenceError, match="no gait found"):
        sm.find_gait(bounding, forward_speed=100.0, touchdown=(0.2, 0.26))


# -- bad arguments ---------------------------------------------------------------------------

def _gait():
    return sm.find_gait(sm.models.Bounding(), forward_speed=1.2, touchdown=BOUNDING_TD)


def _bmap(**options):
    return sm.ReturnMap(sm.models.Bounding(), FT(anterior=0.2, posterior=0.26), **options)


def _smap():
    return sm.ReturnMap(sm.models.SLIP(), FT(angle=0.3))


NAN, INF = float("nan"), float("inf")
BAD_ARGUMENTS = [
    # (id, call, argument name that the message must contain)
    *[(f"Bounding({p}={v})", (lambda p=p, v=v: sm.models.Bounding(**{p: v})), p)
      for p in ("mass", "inertia", "hip_to_com", "leg_length", "stiffness", "gravity") for v in (-1.0, 0.0, NAN, INF)],
    *[(f"SLIP({p}={v})", (lambda p=p, v=v: sm.models.SLIP(**{p: v})), p)
      for p in ("mass", "stiffness", "leg_length", "gravity") for v in (-1.0, 0.0, NAN, -INF)],
    ("Bounding(mass='heavy')", lambda: sm.models.Bounding(mass="heavy"), "mass"),
    ("SLIP(stiffness=None)", lambda: sm.models.SLIP(stiffness=None), "stiffness"),
    ("FixedTouchdown(angle='a')", lambda: FT(angle="a"), "angle"),
    ("FixedTouchdown(angle=nan)", lambda: FT(angle=NAN), "angle"),
    ("FixedTouchdown(anterior=inf)", lambda: FT(anterior=INF, posterior=0.2), "anterior"),
    ("FixedTouchdown()", lambda: FT(), "angle"),
    ("FixedTouchdown(angle=, anterior=)", lambda: FT(0.3, anterior=0.2, posterior=0.2), "angle"),
    ("FixedTouchdown(angle) on Bounding", lambda: sm.ReturnMap(sm.models.Bounding(), FT(angle=0.3)), "anterior"),
    ("FixedTouchdown(anterior) on SLIP", lambda: sm.ReturnMap(sm.models.SLIP(), FT(anterior=0.2, posterior=0.2)), "angle"),
    ("ReturnMap(model='x')", lambda: sm.ReturnMap("x", FT(angle=0.3)), "model"),
    ("ReturnMap(policy='x')", lambda: sm.ReturnMap(sm.models.SLIP(), "x"), "policy"),
    ("ReturnMap(section='foo')", lambda: sm.ReturnMap(sm.models.Bounding(), FT(anterior=0.2, posterior=0.2), "foo"),
     "section"),
    ("ReturnMap(section=3)", lambda: sm.ReturnMap(sm.models.Bounding(), FT(anterior=0.2, posterior=0.2), 3), "section"),
    ("ReturnMap(integrator='euler')", lambda: _bmap(integrator="euler"), "integrator"),
    ("ReturnMap(rtol=-1)", lambda: _bmap(rtol=-1), "rtol"),
    ("ReturnMap(rtol=nan)", lambda: _bmap(rtol=NAN), "rtol"),
    ("ReturnMap(rtol='tight')", lambda: _bmap(rtol="tight"), "rtol"),
    ("ReturnMap(atol=0)", lambda: _bmap(atol=0.0), "atol"),
    ("ReturnMap(max_steps=0)", lambda: _bmap(max_steps=0), "max_steps"),
    ("ReturnMap(max_events=0)", lambda: _bmap(max_events=0), "max_events"),
    ("ReturnMap(max_phase_time=0)", lambda: _bmap(max_phase_time=0.0), "max_phase_time"),
    ("ReturnMap(max_phase_time=inf)", lambda: _bmap(max_phase_time=INF), "max_phase_time"),
    ("P(z[:4])", lambda: _bmap()(BOUNDING_Z[:4]), "z"),
    ("P(z[None])", lambda: _bmap()(BOUNDING_Z[None]), "z"),
    ("P('abcde')", lambda: _bmap()("abcde"), "z"),
    ("P(None)", lambda: _bmap()(None), "z"),
    ("P(nan)", lambda: _bmap()(np.full(5, NAN)), "z"),
    ("P(inf)", lambda: _bmap()(BOUNDING_Z * INF), "z"),
    ("P(alpha=short)", lambda: _bmap()(BOUNDING_Z, alpha=[1.0, 2.0]), "alpha"),
    ("P(alpha: mass<0)", lambda: _bmap()(BOUNDING_Z, alpha=[-1, 1.39, .276, .323, 7040, 9.81, .2, .26]), "mass"),
    ("P(alpha: stiffness=nan)", lambda: _bmap()(BOUNDING_Z, alpha=[20.865, 1.39, .276, .323, NAN, 9.81, .2, .26]),
     "stiffness"),
    ("jacobian(z[:2])", lambda: _bmap().jacobian(BOUNDING_Z[:2]), "z"),
    ("parameter_jacobian('z')", lambda: _bmap().parameter_jacobian("zzzzz"), "z"),
    ("evaluate(derivatives='some')", lambda: _bmap().evaluate(BOUNDING_Z, derivatives="some"), "derivatives"),
    ("energy(nan)", lambda: _bmap().energy(np.full(5, NAN)), "z"),
    ("batch(1-D)", lambda: _bmap().batch(BOUNDING_Z), "Z"),
    ("batch(N x 4)", lambda: _bmap().batch(np.zeros((3, 4))), "Z"),
    ("batch(strings)", lambda: _bmap().batch([["a"] * 5]), "Z"),
    ("batch(threads=-1)", lambda: _bmap().batch(BOUNDING_Z[None], threads=-1), "threads"),
    ("batch(threads=1.5)", lambda: _bmap().batch(BOUNDING_Z[None], threads=1.5), "threads"),
    ("batch(alphas shape)", lambda: _bmap().batch(BOUNDING_Z[None], alphas=np.zeros((1, 3))), "alphas"),
    ("simulate(strides=0)", lambda: _bmap().simulate(BOUNDING_Z, strides=0), "strides"),
    ("simulate(strides=1.5)", lambda: _bmap().simulate(BOUNDING_Z, strides=1.5), "strides"),
    ("simulate(dense_dt=-1)", lambda: _bmap().simulate(BOUNDING_Z, dense_dt=-1.0), "dense_dt"),
    ("simulate(dense_dt=nan)", lambda: _bmap().simulate(BOUNDING_Z, dense_dt=NAN), "dense_dt"),
    ("simulate(z0 short)", lambda: _bmap().simulate(BOUNDING_Z[:3]), "z0"),
    # Touchdown angles are measured from the vertical: |gamma| >= 90 deg puts the toe at
    # or above the hip.
    *[(f"find_gait(touchdown={td})", (lambda td=td: sm.find_gait(sm.models.Bounding(), 1.2, td)), "touchdown")
      for td in ((0.2, 2.0), (-2.0, 0.2), (0.2, math.pi / 2), (-math.pi / 2, 0.2), (0.2, NAN), (0.2,), (0.1, 0.2, 0.3))],
    *[(f"find_gait(SLIP, touchdown={td})", (lambda td=td: sm.find_gait(sm.models.SLIP(), 3.0, td)), "touchdown")
      for td in (1.6, -1.6, 100.0, INF)],
    ("find_gait(touchdown='ab')", lambda: sm.find_gait(sm.models.Bounding(), 1.2, "ab"), "touchdown"),
    ("find_gait(forward_speed=nan)", lambda: sm.find_gait(sm.models.Bounding(), NAN, BOUNDING_TD), "forward_speed"),
    ("find_gait(forward_speed='fast')", lambda: sm.find_gait(sm.models.Bounding(), "fast", BOUNDING_TD),
     "forward_speed"),
    ("find_gait(model='Bounding')", lambda: sm.find_gait("Bounding", 1.2, BOUNDING_TD), "model"),
    ("fixed_point(fix={'foo'})", lambda: sm.fixed_point(_bmap(), BOUNDING_Z, fix={"foo": 1.0}), "fix"),
    ("fixed_point(fix={'xd': nan})", lambda: sm.fixed_point(_bmap(), BOUNDING_Z, fix={"xd": NAN}), "fix"),
    ("fixed_point(free={'foo'})", lambda: sm.fixed_point(_bmap(), BOUNDING_Z, free=("foo",)), "free"),
    ("fixed_point(z0 short)", lambda: sm.fixed_point(_bmap(), BOUNDING_Z[:3]), "z0"),
    ("fixed_point(tol=-1)", lambda: sm.fixed_point(_bmap(), BOUNDING_Z, fix={"xd": 1.2}, tol=-1.0), "tol"),
    ("fixed_point(max_iterations=0)", lambda: sm.fixed_point(_bmap(), BOUNDING_Z, fix={"xd": 1.2}, max_iterations=0),
     "max_iterations"),
    ("fixed_point(bounds shape)", lambda: sm.fixed_point(_bmap(), BOUNDING_Z, bounds=(BOUNDING_Z[:2], BOUNDING_Z[:2])),
     "lower"),
    ("fixed_point(bounds inverted)", lambda: sm.fixed_point(_bmap(), BOUNDING_Z, bounds=(BOUNDING_Z + 1, BOUNDING_Z)),
     "lower"),
    ("dlqr(B rows)", lambda: sm.dlqr(np.eye(2), np.eye(3), np.eye(2), np.eye(3)), "B"),
    ("dlqr(Q indefinite)", lambda: sm.dlqr(np.eye(2), np.eye(2), -np.eye(2), np.eye(2)), "Q"),
    ("dlqr(R singular)", lambda: sm.dlqr(np.eye(2), np.eye(2), np.eye(2), np.zeros((2, 2))), "R"),
    ("dlqr(A nan)", lambda: sm.dlqr(np.full((2, 2), NAN), np.eye(2), np.eye(2), np.eye(2)), "A"),
    ("dlqr(A='a')", lambda: sm.dlqr("a", np.eye(2), np.eye(2), np.eye(2)), "A"),
    ("dlqr(A 1-D)", lambda: sm.dlqr(np.ones(2), np.eye(2), np.eye(2), np.eye(2)), "A"),
    ("stability(2x3)", lambda: sm.stability(np.ones((2, 3))), "A"),
    ("stability(nan)", lambda: sm.stability(np.full((2, 2), NAN)), "A"),
    ("stability(0x0)", lambda: sm.stability(np.zeros((0, 0))), "A"),
    ("stability('A')", lambda: sm.stability("A"), "A"),
    ("SymmetricTouchdown(c=nan)", lambda: sm.policies.SymmetricTouchdown(None, c=NAN), "c"),
    ("BoundingController(K=-1)", lambda: sm.policies.BoundingController(None, c=0.5, K=-1.0), "K"),
    ("SymmetricTouchdown on SLIP", lambda: sm.ReturnMap(sm.models.SLIP(), sm.policies.SymmetricTouchdown(_gait(), 0.5)),
     "Bounding"),
    # The classes of the checks: no bool as a number or a count, no complex value as a real
    # one, no integer beyond the core's, no name that no option knows, no string as a list
    # of names; and the cause reported is the argument, not a later failure.
    ("SLIP(mass=True)", lambda: sm.models.SLIP(mass=True), "mass"),
    ("Bounding(stiffness=complex)", lambda: sm.models.Bounding(stiffness=np.complex128(7040 + 1j)), "stiffness"),
    ("P(complex z)", lambda: _bmap()(BOUNDING_Z + 1e-3j), "z"),
    ("simulate(strides=True)", lambda: _bmap().simulate(BOUNDING_Z, strides=True), "strides"),
    ("batch(threads=True)", lambda: _bmap().batch(BOUNDING_Z[None], threads=True), "threads"),
    ("batch(threads=2**40)", lambda: _bmap().batch(BOUNDING_Z[None], threads=2 ** 40), "threads"),
    ("batch(jacobian='yes')", lambda: _bmap().batch(BOUNDING_Z[None], jacobian="yes"), "jacobian"),
    ("ReturnMap(max_steps=2**70)", lambda: _bmap(max_steps=2 ** 70), "max_steps"),
    ("ReturnMap(max_events=True)", lambda: _bmap(max_events=True), "max_events"),
    ("ReturnMap(rtol=complex)", lambda: _bmap(rtol=np.complex128(1e-9 + 1j)), "rtol"),
    ("fixed_point(max_iterations=1.5)", lambda: sm.fixed_point(_bmap(), BOUNDING_Z, max_iterations=1.5), "max_iterations"),
    ("fixed_point(free='stiffness')", lambda: sm.fixed_point(_bmap(), BOUNDING_Z, free="stiffness"), "free"),
    ("find_gait(tol=-1)", lambda: sm.find_gait(sm.models.Bounding(), 1.2, BOUNDING_TD, tol=-1.0), "tol"),
    ("find_gait(section='top')", lambda: sm.find_gait(sm.models.Bounding(), 1.2, BOUNDING_TD, section="top"), "section"),
    ("stability(complex)", lambda: sm.stability(np.eye(2) * (1 + 1j)), "A"),
    ("dlqr(bool B)", lambda: sm.dlqr(np.eye(2), np.ones((2, 1), bool), np.eye(2), np.eye(1)), "B"),
    ("constrained(complex A)", lambda: sm.constrained.projector(np.eye(2) * (1 + 1j), np.zeros((0, 2))), "A"),
    ("Pronking(seed_mass_form='no')", lambda: sm.models.Pronking(seed_mass_form="no"), "seed_mass_form"),
    ("VirtualPivot(symmetric='False')", lambda: sm.policies.VirtualPivot(symmetric="False"), "symmetric"),
    ("PronkPitchControl(pitch_control=0)", lambda: sm.policies.PronkPitchControl(pitch_control=0), "pitch_control"),
    ("walking T complex", lambda: sm.studies.walking.max_stride(1.15, 0.0153, 0.3, np.complex128(0.8 + 1j)), "T"),
    ("speed_profile(steps=0)", lambda: __import__("stridemap.studies.pronking.scenarios").studies.pronking.scenarios.speed_profile(steps=0),
     "steps"),
    ("sample_ellipsoid(n=-1)", lambda: sm.basin.sample_ellipsoid(np.eye(2), 1.0, -1), "n"),
    ("sos_estimate(solver='MOSEKX')", lambda: sm.basin.sos_estimate(sm.basin.TaylorModel(
        np.zeros(1), 0.5 * np.eye(1), np.zeros((1, 1, 1)), np.ones(1), 0.0, 0.0, 0.0), solver="MOSEKX"), "solver"),
    ("plot_family(quantity='nope')", lambda: sm.plotting.plot_family(object(), quantity="nope"), "family"),
]


@pytest.mark.parametrize("call, name", [c[1:] for c in BAD_ARGUMENTS], ids=[c[0] for c in BAD_ARGUMENTS])
def test_bad_arguments_raise_value_or_type_error_naming_the_argument(call, name):
    # STYLE (Errors): bad arguments raise ValueError/TypeError naming the argument.
    with pytest.raises((ValueError, TypeError)) as info:
        call()
    assert re.search(rf"(?<![A-Za-z_]){re.escape(name)}", str(info.value)), str(info.value)


# -- analysis helpers ------------------------------------------------------------------------

def _scalar_dare(a, b, q, r):
    """Closed form of the scalar Riccati equation p = a^2 p - (a b p)^2 / (r + b^2 p) + q:
    b^2 p^2 + (r (1 - a^2) - q b^2) p - q r = 0, positive root."""
    c1 = r * (1 - a * a) - q * b * b
    return (-c1 + math.sqrt(c1 * c1 + 4 * b * b * q * r)) / (2 * b * b)


@pytest.mark.parametrize("a, b, q, r", [(2.0, 1.0, 1.0, 1.0), (0.5, 2.0, 3.0, 0.1), (-1.5, 0.3, 1.0, 10.0)])
def test_dlqr_scalar_closed_form(a, b, q, r):
    K, P, ev = sm.dlqr([[a]], [[b]], [[q]], [[r]])
    p = _scalar_dare(a, b, q, r)
    assert P[0, 0] == pytest.approx(p, rel=1e-10)
    k = a * b * p / (r + b * b * p)
    assert K[0, 0] == pytest.approx(k, rel=1e-10)
    assert ev[0] == pytest.approx(a - b * k, rel=1e-10)


@pytest.mark.parametrize("seed", range(4))
def test_dlqr_matches_scipy_solve_discrete_are(seed):
    rng = np.random.default_rng(seed)
    n, m = 5, 2
    A = rng.normal(size=(n, n))                      # generically unstable and controllable
    B = rng.normal(size=(n, m))
    Mq = rng.normal(size=(n, n))
    Q = Mq @ Mq.T + 0.1 * np.eye(n)
    R = np.diag(rng.uniform(0.5, 2.0, size=m))
    K, P, ev = sm.dlqr(A, B, Q, R)
    # Independent solver: scipy's DARE (Schur method); the solution is unique among the
    # stabilising ones, agreement to ~1e-10 relative for these well-conditioned cases.
    Ps = scipy.linalg.solve_discrete_are(A, B, Q, R)
    np.testing.assert_allclose(P, Ps, rtol=1e-8, atol=1e-8 * np.abs(Ps).max())
    Ks = np.linalg.solve(R + B.T @ Ps @ B, B.T @ Ps @ A)
    np.testing.assert_allclose(K, Ks, rtol=1e-8, atol=1e-8 * np.abs(Ks).max())
    # u = -K z: the closed loop A - B K has the returned eigenvalues, all inside the unit circle.
    cl = np.linalg.eigvals(A - B @ K)
    np.testing.assert_allclose(np.sort_complex(ev), np.sort_complex(cl), atol=1e-8)
    assert np.max(np.abs(ev)) < 1.0
    np.testing.assert_allclose(P, P.T, atol=1e-10 * np.abs(P).max())


def test_dlqr_unstabilisable_raises_convergence_error():
    # The mode x2 (eigenvalue 2) is not reachable from u: no stabilising gain exists.
    with pytest.raises(sm.ConvergenceError):
        sm.dlqr(2.0 * np.eye(2), [[1.0], [0.0]], np.eye(2), np.eye(1))


def test_stability_closed_forms():
    s = sm.stability(np.diag([0.5, -3.0, 2.0]))
    np.testing.assert_allclose(s.eigenvalues, [-3.0, 2.0, 0.5])
    assert s.spectral_radius == 3.0 and s.abs_determinant == pytest.approx(3.0, rel=1e-15)
    rot = sm.stability([[0.0, -2.0], [2.0, 0.0]])      # eigenvalues +-2i
    np.testing.assert_allclose(np.sort(np.abs(rot.eigenvalues)), [2.0, 2.0])
    assert rot.spectral_radius == pytest.approx(2.0) and rot.abs_determinant == pytest.approx(4.0)
    rng = np.random.default_rng(11)
    for _ in range(5):
        A = rng.normal(size=(6, 6))
        s = sm.stability(A)
        mods = np.abs(s.eigenvalues)
        assert np.all(np.diff(mods) <= 1e-12)                    # by decreasing modulus
        np.testing.assert_allclose(np.sort_complex(s.eigenvalues), np.sort_complex(np.linalg.eigvals(A)),
                                   atol=1e-10)
        assert s.spectral_radius == pytest.approx(mods[0], rel=1e-14)
        assert s.abs_determinant == pytest.approx(abs(np.linalg.det(A)), rel=1e-10)


def test_stability_of_the_passive_gait(bounding_map):
    z1, A = bounding_map.jacobian(BOUNDING_Z)
    s = sm.stability(A)
    # Invariants: energy conservation gives the eigenvalue 1 (a family of gaits), and P
    # lands on the 4-D section y + L sin(theta) = l0 cos(gamma_a), so DP is singular: 0.
    assert np.min(np.abs(s.eigenvalues - 1.0)) < 1e-7
    assert np.min(np.abs(s.eigenvalues)) < 1e-9
    assert s.spectral_radius > 1.0                    # the passive bound is unstable (seed 003)


def test_fixed_point_with_fixed_speed(bounding_map):
    z0 = np.round(BOUNDING_Z, 2)
    fp = sm.fixed_point(bounding_map, z0, fix={"xd": 1.2})
    # Seed equations: P(z) = z and xd = 1.2, solved to max |residual| <= tol = 1e-8.
    assert fp.residual <= 1e-8
    assert fp.z[2] == pytest.approx(1.2, abs=1e-8)
    np.testing.assert_allclose(bounding_map(fp.z), fp.z, atol=1e-8)
    # The scipy fixed point (rtol 1e-12): the two differ by the C++ integration error at
    # rtol 1e-10 over the (nearly singular, eigenvalue 1 removed by xd) fixed-point system.
    np.testing.assert_allclose(fp.z, BOUNDING_Z, atol=1e-6)
    assert fp.alpha == dict(zip(bounding_map.alpha_names, bounding_map.alpha))
    z1, A = bounding_map.jacobian(fp.z)
    np.testing.assert_allclose(fp.jacobian, A, rtol=1e-8, atol=1e-8)
    assert fp.parameter_jacobian.shape == (5, 8)
    assert fp.period == pytest.approx(bounding_map.evaluate(fp.z).period, rel=1e-9)
    assert fp.iterations >= 1


def test_fixed_point_with_a_free_parameter(bounding_map):
    # Free gamma_p with the pitch fixed as well: the reference point (gamma_p = 0.26) is the
    # solution, found from gamma_p = 0.25.
    alpha = bounding_map.alpha.copy()
    alpha[7] = 0.25
    fp = sm.fixed_point(bounding_map, BOUNDING_Z, fix={"xd": 1.2, "theta": BOUNDING_Z[1]},
                        free=("touchdown_posterior",), alpha=alpha)
    assert fp.alpha["touchdown_posterior"] == pytest.approx(0.26, abs=1e-6)
    np.testing.assert_allclose(fp.z, BOUNDING_Z, atol=1e-6)


def test_fixed_point_under_bounds(bounding_map):
    lo, hi = BOUNDING_Z - 0.05, BOUNDING_Z + 0.05
    fp = sm.fixed_point(bounding_map, np.round(BOUNDING_Z, 2), fix={"xd": 1.2}, bounds=(lo, hi))
    assert fp.residual <= 1e-8
    assert np.all(fp.z >= lo) and np.all(fp.z <= hi)
    np.testing.assert_allclose(fp.z, BOUNDING_Z, atol=1e-6)


def test_find_gait_from_a_guess_and_repr(bounding, bounding_map):
    g = sm.find_gait(bounding, forward_speed=1.2, touchdown=BOUNDING_TD)
    again = sm.find_gait(bounding, forward_speed=1.2, touchdown=BOUNDING_TD, guess=g)
    np.testing.assert_allclose(again.z, g.z, atol=1e-8)
    np.testing.assert_allclose(again.z, BOUNDING_Z, atol=1e-6)
    assert "Bounding" in repr(g) and "xd=1.2" in repr(g)
    # The eigenvalues are those of the exact Jacobian by LAPACK (numpy; the core uses Eigen),
    # by decreasing modulus, with the structural 1 (energy) and 0 (the touchdown surface).
    w = np.linalg.eigvals(g.jacobian)
    np.testing.assert_allclose(np.sort_complex(g.eigenvalues), np.sort_complex(w), rtol=0, atol=1e-9)
    assert np.all(np.diff(np.abs(g.eigenvalues)) <= 1e-12)
    assert np.min(np.abs(g.eigenvalues - 1)) < 1e-6 and np.min(np.abs(g.eigenvalues)) < 1e-9
    assert g.spectral_radius == pytest.approx(np.abs(w).max(), rel=1e-12)
    # The energy at anterior touchdown in closed form: the anterior leg is at its rest
    # length and the posterior leg in the air, so E = m g y + m (xd^2 + yd^2) / 2 + J thetad^2 / 2.
    q = sm.models.parameters(bounding)
    y, _, xd, yd, thd = g.z
    E = q["mass"] * q["gravity"] * y + 0.5 * q["mass"] * (xd * xd + yd * yd) + 0.5 * q["inertia"] * thd * thd
    assert g.energy == pytest.approx(E, rel=1e-14)


def test_repeat_stride_is_the_direct_call_in_a_loop(bounding_map):
    # The baseline of the Python-overhead benchmark (benchmarks/bench_strides.py): the same
    # core evaluation as P(z) and P.jacobian(z), bitwise, n times; bad sizes raise.
    core = sm._core
    np.testing.assert_array_equal(core._repeat_stride(bounding_map._map, BOUNDING_Z, 3), bounding_map(BOUNDING_Z))
    np.testing.assert_array_equal(core._repeat_stride(bounding_map._map, BOUNDING_Z, 2, True),
                                  bounding_map.jacobian(BOUNDING_Z)[0])
    with pytest.raises(ValueError, match="n"):
        core._repeat_stride(bounding_map._map, BOUNDING_Z, 0)
    with pytest.raises(ValueError, match="z"):
        core._repeat_stride(bounding_map._map, BOUNDING_Z[:4], 1)
