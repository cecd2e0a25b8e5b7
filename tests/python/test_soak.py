"""Soak test: long runs of every kind of call leave the resident memory where it was.

A fresh interpreter (so that nothing else in the test session allocates) runs each
workload once at a tenth of its size (warm-up: the SUNDIALS solvers of the thread
workspaces, numpy's and matplotlib's caches, the allocator's arenas), reads its resident
set size from /proc/self/statm, runs the full workload and reads it again:

- 10^5 strides (SLIP, P(z));
- 10^4 exact Jacobians (bounding, P.jacobian);
- 10^2 batches of 10^3 rows (SLIP, two threads);
- 10^3 failing strides (bounding, a FallError raised and caught each time);
- 10^2 notebook-sized figures (a three-stride trajectory and an eigenvalue plot, closed).

Bound: each workload may grow the resident set by at most 2 MiB, all of them by 4 MiB.
A leak of one small vector per stride (48 bytes) would show as 4.6 MiB over 10^5 strides,
one SUNDIALS solver per call (tens of KiB) as hundreds of MiB; what remains is the
allocators' slack (measured: under 0.5 MiB in all).
"""
import json
import os
import subprocess
import sys

import pytest

pytestmark = pytest.mark.skipif(not os.path.exists("/proc/self/statm"), reason="needs /proc/self/statm (Linux)")

#: Largest growth of the resident set per workload and in all, bytes.
PER_WORKLOAD = 2 << 20
TOTAL = 4 << 20

SCRIPT = r"""
import json, os, sys
import numpy as np
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import stridemap as sm

PAGE = os.sysconf("SC_PAGE_SIZE")


def rss():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * PAGE


slip = sm.ReturnMap(sm.models.SLIP(), sm.policies.FixedTouchdown(angle=0.3))
z_slip = np.array([1.0, 2.9907541507601008])
bound = sm.ReturnMap(sm.models.Bounding(), sm.policies.FixedTouchdown(anterior=0.2, posterior=0.26))
z_bound = np.array(%(z)r)
falling = np.array([0.05, 0.0, 1.0, -1.0, 0.0])
rows = np.tile(z_slip, (1000, 1)) + 1e-4 * np.random.default_rng(0).standard_normal((1000, 2))
traj = bound.simulate(z_bound, strides=3)
eig = bound.jacobian(z_bound)[1]


def strides(n):
    for _ in range(n):
        slip(z_slip)


def jacobians(n):
    for _ in range(n):
        bound.jacobian(z_bound)


def batches(n):
    for _ in range(n):
        Z1, status = slip.batch(rows, threads=2)
        assert (status == 0).all()


def failures(n):
    for _ in range(n):
        try:
            bound(falling)
        except sm.FallError:
            pass
        else:
            raise AssertionError("the stride did not fall")


def figures(n):
    for _ in range(n):
        sm.plotting.plot_trajectory(traj)
        sm.plotting.plot_eigenvalues(np.linalg.eigvals(eig))
        plt.close("all")


out = {}
for name, fn, n in (("strides", strides, 10 ** 5), ("jacobians", jacobians, 10 ** 4), ("batches", batches, 10 ** 2),
                    ("failures", failures, 10 ** 3), ("figures", figures, 10 ** 2)):
    fn(max(1, n // 10))
    before = rss()
    fn(n)
    out[name] = rss() - before
print(json.dumps(out))
"""


def test_resident_memory_stays_flat():
    from conftest import BOUNDING_Z
    run = subprocess.run([sys.executable, "-c", SCRIPT % {"z": BOUNDING_Z.tolist()}], capture_output=True, text=True,
                         timeout=1200, env=dict(os.environ, MPLBACKEND="Agg"))
    assert run.returncode == 0, run.stdout + run.stderr
    growth = json.loads(run.stdout.strip().splitlines()[-1])
    print({k: f"{v / 2**20:+.2f} MiB" for k, v in growth.items()})   # shown with pytest -s
    for name, g in growth.items():
        assert g <= PER_WORKLOAD, f"{name}: resident memory grew by {g / 2**20:.2f} MiB"
    assert sum(max(g, 0) for g in growth.values()) <= TOTAL, growth
