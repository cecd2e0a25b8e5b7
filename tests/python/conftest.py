"""Shared fixtures of the Python test suite.

Run from the repository root:
``PYTHONPATH=python python3 -m pytest tests/python -q``.
"""
import faulthandler
import os
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

ROOT = Path(__file__).resolve().parents[2]
# The scipy reference models live in tests/reference (imported as tests.reference.*).
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))
HERE = str(Path(__file__).resolve().parent)
if HERE not in sys.path:
    sys.path.insert(0, HERE)

import stridemap as sm  # noqa: E402

from sandbox import Sandbox  # noqa: E402

# Hypothesis: "ci" (default) is derandomised, so every run explores the same examples
# and the run time is stable; it writes no example database. "fuzz" explores afresh:
# HYPOTHESIS_PROFILE=fuzz.
settings.register_profile("ci", derandomize=True, database=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("fuzz", derandomize=False, database=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

#: Wall-clock limit of a single test run in this process. Calls that might not return
#: run in the sandbox worker under their own, shorter limits; this is the last
#: resort against a hang of the suite (tracebacks of all threads, then exit).
TEST_TIME_LIMIT = 300.0


_TERMINAL_FD = None


def pytest_configure(config):
    # The watchdog writes to the terminal's stderr, not to pytest's capture (lost on exit).
    global _TERMINAL_FD
    capman = config.pluginmanager.getplugin("capturemanager")
    if capman is None:
        _TERMINAL_FD = os.dup(2)
    else:
        with capman.global_and_fixture_disabled():
            _TERMINAL_FD = os.dup(2)


@pytest.fixture(autouse=True)
def _hang_guard():
    faulthandler.dump_traceback_later(TEST_TIME_LIMIT, exit=True, file=_TERMINAL_FD)
    yield
    faulthandler.cancel_dump_traceback_later()


@pytest.fixture(scope="session")
def sandbox():
    """The session's worker process for calls that may hang or crash (see sandbox.py)."""
    box = Sandbox()
    yield box
    box.close()


# -- reference points --------------------------------------------------------------

#: Passive bounding fixed point, touchdown (gamma_a, gamma_p) = (0.20, 0.26), xd = 1.2,
#: computed with the scipy reference at rtol = atol = 1e-12
#: (tests/reference/test_scipy_models.py, FP_Z).
BOUNDING_TD = (0.20, 0.26)
BOUNDING_Z = np.array([0.322965936451375, -0.023206545975564, 1.2,
                       -0.048585848929677, -4.685648620654215])

#: Tight integration for comparisons with the scipy reference (which runs at 1e-12).
TIGHT = dict(rtol=1e-12, atol=1e-12)


@pytest.fixture(scope="session")
def bounding():
    return sm.models.Bounding()


@pytest.fixture(scope="session")
def slip():
    return sm.models.SLIP()


@pytest.fixture(scope="session")
def bounding_map(bounding):
    return sm.ReturnMap(bounding, sm.policies.FixedTouchdown(anterior=BOUNDING_TD[0],
                                                             posterior=BOUNDING_TD[1]))


@pytest.fixture(scope="session")
def slip_map(slip):
    return sm.ReturnMap(slip, sm.policies.FixedTouchdown(angle=0.3))


def pytest_terminal_summary(terminalreporter):
    """For each fuzz target: how many drawn inputs reached the computation (see
    test_robustness.check)."""
    mod = sys.modules.get("test_robustness")
    reached = getattr(mod, "REACHED", None)
    if not reached:
        return
    terminalreporter.section("fuzz targets: inputs past the argument checks")
    for name, v in sorted(reached.items()):
        terminalreporter.write_line(f"{sum(v):5d}/{len(v):<5d} {100 * sum(v) / len(v):5.1f} %  {name}")


def strides_lasting(P, seconds, jacobian=False):
    """The number of strides P.batch(..., jacobian=jacobian) makes in about ``seconds`` on one
    thread on this machine (measured on 20 strides, at least 1000): the batch of an interrupt
    test must outlast the alarm on a fast machine as on a slow one."""
    Z = np.tile(BOUNDING_Z, (20, 1))
    t0 = time.perf_counter()
    P.batch(Z, jacobian=jacobian, threads=1)
    return max(1000, int(seconds * 20 / (time.perf_counter() - t0)))


def samples_lasting(record, seconds):
    """The trajectory samples a recording call makes in about ``seconds`` on this machine:
    ``record()`` (a short run of the same call) returns its samples, timed here. Every step
    and event of a recorded trajectory is a sample, so an interrupt test of a recording
    call sets its max_samples to this (for 5 s: far past the alarm's DELAY + LATENCY, and a
    bounded memory when the interrupt is missed) and asks for more work than that."""
    t0 = time.perf_counter()
    n = record()
    return max(10 ** 4, int(seconds * n / (time.perf_counter() - t0)))
