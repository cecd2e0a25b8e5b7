"""Ctrl-C stops every long call within a second and leaves the objects usable.

Each test starts a long call in the main thread (where Python runs its signal
handlers) and sends SIGINT to the process from a timer thread DELAY seconds later.
The call must raise KeyboardInterrupt within LATENCY seconds of the signal, and the
objects it used must then give the results they gave before, bitwise.

The calls are chosen to last far longer than DELAY + LATENCY (tens of seconds to
hours when not interrupted), so a call that ignores the signal fails the test by
returning late or by overrunning the limit; LATENCY is 50 times the core's polling
interval (20 ms) and leaves room for a loaded 2-core machine. While a test runs,
SIGINT raises KeyboardInterrupt only inside the call: a signal that arrived after it
would otherwise interrupt pytest itself.
"""
import os
import signal
import threading
import time

import numpy as np
import pytest

import stridemap as sm
from stridemap import _core, basin
from stridemap.studies.pronking import scenarios as ps
from conftest import BOUNDING_TD, BOUNDING_Z, samples_lasting, strides_lasting

#: Time between the start of the call and the signal, s.
DELAY = 0.3
#: Largest accepted time between the signal and the KeyboardInterrupt, s.
LATENCY = 1.0


class _Interrupt:
    """SIGINT to this process DELAY s after start(); the handler raises KeyboardInterrupt
    while armed and records when it ran."""

    def __init__(self):
        self.sent = self.handled = None
        self.armed = False

    def _handler(self, signum, frame):
        self.handled = time.perf_counter()
        if self.armed:
            raise KeyboardInterrupt

    def _fire(self):
        self.sent = time.perf_counter()
        os.kill(os.getpid(), signal.SIGINT)

    def run(self, call):
        """Runs call(); returns (seconds from the signal to the KeyboardInterrupt, seconds
        the call ran before the signal)."""
        previous = signal.signal(signal.SIGINT, self._handler)
        timer = threading.Timer(DELAY, self._fire)
        try:
            self.armed = True
            start = time.perf_counter()
            timer.start()
            try:
                call()
            except KeyboardInterrupt:
                caught = time.perf_counter()
            else:
                caught = None
            finally:
                self.armed = False
                timer.join()
        finally:
            signal.signal(signal.SIGINT, previous)
        assert caught is not None, (
            f"the call returned after {time.perf_counter() - start:.2f} s without being interrupted "
            f"(signal sent {self.sent - start:.2f} s after the start)")
        return caught - self.sent, self.sent - start


def interrupted(call):
    latency, before = _Interrupt().run(call)
    assert before >= DELAY
    assert latency < LATENCY, f"KeyboardInterrupt {latency:.2f} s after the signal"
    print(f"KeyboardInterrupt {1e3 * latency:.1f} ms after the signal")   # shown with pytest -s
    return latency


@pytest.fixture(scope="module")
def bounding_gait():
    return sm.find_gait(sm.models.Bounding(), forward_speed=1.2, touchdown=BOUNDING_TD)


@pytest.fixture(scope="module")
def pronk():
    """The controlled pronk at 0.8 m/s, a stable gait (spectral radius 0.49): (z, P)."""
    z, _, P = ps.steady_gait(sm.models.Pronking(), sm.policies.PronkPitchControl(0.8, 0.29),
                             [0.29, 0, 0.8, 0, 0.15, 0.15], strides=150)
    return z, P


def test_simulate_many_strides(pronk):
    # 10^5 strides recorded (about 3e7 samples), the budget 5 s of this machine's samples
    z, P = pronk
    before = P(z)
    budget = samples_lasting(lambda: len(P.simulate(z, strides=100).t), 5.0)
    interrupted(lambda: P.simulate(z, strides=10 ** 5, max_samples=budget))
    np.testing.assert_array_equal(P(z), before)


def test_batch(bounding_map):
    # as many strides as this machine makes in 30 s (a fixed count was 1.7 s on a fast one)
    before = bounding_map(BOUNDING_Z)
    Z = np.tile(BOUNDING_Z, (strides_lasting(bounding_map, 30.0), 1))
    interrupted(lambda: bounding_map.batch(Z, threads=1))
    np.testing.assert_array_equal(bounding_map(BOUNDING_Z), before)
    np.testing.assert_array_equal(bounding_map.batch(Z[:3])[0], np.tile(before, (3, 1)))


def _slow_map(**options):
    """A bounding map whose strides take ~0.1 s each (max_step 2e-6 s): many short
    integrator calls."""
    return sm.ReturnMap(sm.models.Bounding(), sm.policies.FixedTouchdown(anterior=BOUNDING_TD[0],
                                                                         posterior=BOUNDING_TD[1]),
                        max_step=2e-6, max_steps=10 ** 7, **options)


@pytest.mark.parametrize("bounded", [False, True], ids=["gauss-newton", "nlopt"])
def test_fixed_point(bounded):
    # A tolerance below the map's rounding (rtol 1e-10) is never met: the search goes
    # on for max_iterations (Gauss-Newton) or 20 max_iterations strides (NLopt).
    P = _slow_map()
    before = P(BOUNDING_Z)
    z0 = BOUNDING_Z + np.array([0.002, 0.003, 0.0, 0.01, 0.05])
    bounds = (BOUNDING_Z - 0.1, BOUNDING_Z + 0.1) if bounded else None
    interrupted(lambda: sm.fixed_point(P, z0, tol=1e-300, max_iterations=10 ** 6, bounds=bounds))
    np.testing.assert_array_equal(P(BOUNDING_Z), before)


def test_trajectory_of_long_strides():
    # Strides sampled every 1e-6 s: 3.4e5 interpolations each (the dense record runs the
    # integrator step by step); 1000 strides asked, the budget 5 s of this machine's samples.
    P = _slow_map()
    before = P(BOUNDING_Z)
    budget = samples_lasting(lambda: len(P.simulate(BOUNDING_Z, strides=1, dense_dt=1e-6).t), 5.0)
    interrupted(lambda: P.simulate(BOUNDING_Z, strides=1000, dense_dt=1e-6, max_samples=budget))
    np.testing.assert_array_equal(P(BOUNDING_Z), before)


def test_one_slow_stride_arkode():
    # One stride with its Jacobian at max_step 1e-8 s: 3.4e7 steps. ARKODE stops at the
    # first failed right-hand side, so the interruption is immediate.
    P = sm.ReturnMap(sm.models.Bounding(), sm.policies.FixedTouchdown(anterior=BOUNDING_TD[0],
                                                                      posterior=BOUNDING_TD[1]),
                     integrator="arkode", max_step=1e-8, max_steps=10 ** 9)
    fast = sm.ReturnMap(P.model, P.policy, integrator="arkode")
    before = fast.jacobian(BOUNDING_Z)
    interrupted(lambda: P.jacobian(BOUNDING_Z))
    for a, b in zip(fast.jacobian(BOUNDING_Z), before):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("integrator", ["cvodes", "dop853"])
def test_one_slow_stride(integrator):
    # One stride at max_step 2e-8 s: each stance is 6.5e6 steps, several seconds. CVODES's
    # fixed-point corrector accepts a step whose right-hand side failed and goes on; once an
    # interruption is stored every later callback fails, and the failing root function
    # stops it at once.
    P = sm.ReturnMap(sm.models.Bounding(), sm.policies.FixedTouchdown(anterior=BOUNDING_TD[0],
                                                                      posterior=BOUNDING_TD[1]),
                     max_step=2e-8, max_steps=10 ** 9, integrator=integrator)
    fast = sm.ReturnMap(P.model, P.policy, integrator=integrator)
    before = fast(BOUNDING_Z)
    interrupted(lambda: P(BOUNDING_Z))
    np.testing.assert_array_equal(fast(BOUNDING_Z), before)


def test_core_simulate_many_events():
    # The SLIP hopping in place until t = 10^6 s (about 3e6 events). Every step and event is
    # a trajectory sample, so the trajectory's budget, not the events, would end the call:
    # max_samples is sized to about 5 s of this machine's samples (measured on 3000 s of
    # hopping), which outlasts DELAY + LATENCY on a fast machine as on a slow one (10^6
    # samples, the default, took 0.6 s here and ended the call before a late KeyboardInterrupt).
    m = sm.models.SLIP()
    opt = _core.SimulationOptions()
    opt.max_events = 10 ** 7
    x0 = np.array([0.0, 1.2, 0.0, 0.0])
    p0 = np.array(m.initial_p())
    res, t, _, _ = _core.simulate(m, m.phase_index("flight"), x0, p0, 3.0, opt)
    t0 = time.perf_counter()
    _, t_long, _, _ = _core.simulate(m, m.phase_index("flight"), x0, p0, 3000.0, opt)
    opt.max_samples = max(10 ** 6, int(5.0 * len(t_long) / (time.perf_counter() - t0)))
    interrupted(lambda: _core.simulate(m, m.phase_index("flight"), x0, p0, 1e6, opt))
    res2, t2, _, _ = _core.simulate(m, m.phase_index("flight"), x0, p0, 3.0, opt)
    np.testing.assert_array_equal(res2.x, res.x)
    np.testing.assert_array_equal(t2, t)


def test_continuation(bounding_gait):
    # A trace of 10^5 points in small steps (about 60 strides each).
    interrupted(lambda: sm.continue_family(bounding_gait, "touchdown_posterior", step=1e-4,
                                           max_step=1e-4, max_points=10 ** 5))
    np.testing.assert_array_equal(bounding_gait.return_map(bounding_gait.z),
                                  sm.ReturnMap(bounding_gait.model, bounding_gait.return_map.policy)(bounding_gait.z))


@pytest.fixture(scope="module")
def minitaur_controller():
    return sm.studies.minitaur.table_controller(2.25)


def test_basin_sweep(minitaur_controller):
    # The DLQR closed loop iterated in batch from 10^3 states for up to 10^6 strides: the
    # convergence test V <= 1e-300 V(z0) is never met (rounding stops V near 1e-24).
    C = minitaur_controller
    F = basin.ClosedLoop(C)
    before = F(C.z_star + 1e-3)
    Z0 = C.z_star + 1e-3 * np.random.default_rng(0).standard_normal((10 ** 3, 6))
    interrupted(lambda: basin.iterate(C, Z0, tol=1e-300, max_strides=10 ** 6, threads=1))
    np.testing.assert_array_equal(F(C.z_star + 1e-3), before)


def test_max_step_down(minitaur_controller):
    # The bisection of Table 4.1 at a resolution of 1e-9 m, 10^5 strides per trial.
    interrupted(lambda: sm.studies.minitaur.max_step_down(minitaur_controller, resolution=1e-9, strides=10 ** 5))


def test_pronk_scenario():
    m = sm.models.Pronking()
    interrupted(lambda: ps.run_scenario(m, np.full(10 ** 6, 0.8)))
    r = ps.run_scenario(m, np.full(3, 0.8))
    assert not r.fell and r.strides == 3
