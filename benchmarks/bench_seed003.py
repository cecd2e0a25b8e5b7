#!/usr/bin/env python3
"""Benchmarks of the seed-003 analysis tools, each against a baseline in the same process.

- continuation: seconds per family point of ``continue_family`` (exact Jacobians from
  the core) against the same pseudo-arclength loop fed by central-difference
  Jacobians of the same map (2 n + 1 strides per Jacobian);
- root locus: ``root_locus`` over 301 gains (two exact Jacobians, the affine relation)
  against 301 direct closed-loop Jacobians;
- determinant: the analytic (31) against det of the exact Jacobian of the full map.

Usage: ``PYTHONPATH=python python3 benchmarks/bench_seed003.py [--quick]``.
"""
import sys
import time

import numpy as np

import stridemap as sm
from stridemap import continuation as cont
from stridemap.studies.bounding.closed_loop import closed_loop_jacobian
from stridemap.studies.bounding.determinant import flight_map_determinant, symmetric_law


def best(fn, repeats):
    ts = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return float(np.median(ts))


class _FDMap:
    """A ReturnMap whose parameter_jacobian is replaced by central differences."""

    def __init__(self, P, h=1e-6):
        self.P, self.h = P, h

    def __getattr__(self, name):
        return getattr(self.P, name)

    def parameter_jacobian(self, z, alpha=None):
        a = self.P.alpha if alpha is None else np.asarray(alpha, dtype=float)
        z1 = self.P(z, a)
        A = np.zeros((5, 5))
        B = np.zeros((5, len(a)))
        for i in range(5):
            e = np.zeros(5)
            e[i] = self.h
            A[:, i] = (self.P(z + e, a) - self.P(z - e, a)) / (2 * self.h)
        return z1, A, B

    def jacobian(self, z, alpha=None):
        z1, A, _ = self.parameter_jacobian(z, alpha)
        return z1, A


def main(quick):
    m = sm.models.Bounding()
    g = sm.find_gait(m, 1.2, (0.2, 0.26))
    n = 10 if quick else 30
    reps = 1 if quick else 3
    t_exact = best(lambda: sm.continue_family(g, "speed", max_points=n, step=0.01), reps) / n

    orig = cont._Problem.__init__

    def patched(self, *a, **k):
        orig(self, *a, **k)
        self.P = self.eq.P = _FDMap(self.P)  # the equations evaluate the map they hold

    cont._Problem.__init__ = patched
    try:
        t_fd = best(lambda: sm.continue_family(g, "speed", max_points=n, step=0.01), reps) / n
    finally:
        cont._Problem.__init__ = orig

    c = np.linspace(-1.5, 1.5, 301)
    t_rl = best(lambda: sm.studies.bounding.root_locus(g, c, check=False), reps)
    nd = 30 if quick else 301
    t_direct = best(lambda: [closed_loop_jacobian(g, ci) for ci in c[:nd]], 1) * 301 / nd

    w0 = [e for e in g.events if e["guard"] == "liftoff_posterior"][0]["x"][1:]
    law = symmetric_law(m, g.touchdown[0], g.liftoff[1], 0.5)
    k = 50
    t_an = best(lambda: [flight_map_determinant(m, w0, law) for _ in range(k)], reps) / k
    P = sm.ReturnMap(m, sm.policies.SymmetricTouchdown(g, 0.5))
    t_num = best(lambda: [np.linalg.det(P.jacobian(g.z)[1]) for _ in range(10)], reps) / 10

    print("| quantity | stridemap | baseline (same process) | ratio |")
    print("|---|---|---|---|")
    print(f"| continuation, per family point | {1e3 * t_exact:.1f} ms (exact Jacobians) | "
          f"{1e3 * t_fd:.1f} ms (central differences) | {t_fd / t_exact:.1f}× |")
    print(f"| root locus, 301 gains | {1e3 * t_rl:.1f} ms (affine in c) | "
          f"{1e3 * t_direct:.0f} ms (301 Jacobians) | {t_direct / t_rl:.0f}× |")
    print(f"| det DP at a gait | {1e6 * t_an:.0f} µs (analytic, eq. 31) | "
          f"{1e3 * t_num:.2f} ms (exact Jacobian) | {t_num / t_an:.0f}× |")


if __name__ == "__main__":
    main("--quick" in sys.argv)
