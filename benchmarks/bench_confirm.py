#!/usr/bin/env python3
"""The cost of confirming failed strides (``ReturnMap(confirm_failures=...)``) on a basin run.

A failed stride is run a second time before it is reported: on the same backend at
tolerances / 100 (``"tighter"``, the default) or on the other backend (``"other_backend"``).
Falls are rare in a gait and common in a basin, so the basin run is where the cost shows:
``sm.basin.sampling_estimate`` of the Minitaur's DLQR-stabilised 2.25 m/s gait (the README's
basin), the same samples with each setting, in one process, interleaved over ``--repeats``
rounds. Printed per setting: the median wall time, its ratio to ``"none"``, the strides, the
failed samples and the failures the confirming run refuted (the first run failed, the second
completed the stride).

Usage (from the repository root)::

    python benchmarks/bench_confirm.py [--samples N] [--repeats R] [--threads T]
"""
import argparse
import os
import platform
import statistics
import time

import numpy as np

import stridemap as sm
from stridemap import basin

SETTINGS = ("none", "tighter", "other_backend")


class _Controller:
    """A copy of a DLQR controller on another return map (``basin.ClosedLoop`` reads these)."""

    def __init__(self, c, P):
        self.P, self.z_star, self.K, self.columns, self.r = P, c.z_star, c.K, c.columns, c.r


def _cpu():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--samples", type=int, default=2000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--speed", type=float, default=2.25)
    ap.add_argument("--rho", type=float, default=64.0,
                    help="the sampled level set, in units of the SOS estimate's rho (8: the README's; "
                         "64: most samples fail)")
    args = ap.parse_args()
    load = os.getloadavg()
    print(f"CPU: {_cpu()}, {os.cpu_count()} cores; load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}"
          + ("  (machine busy: load >= 0.5, timings are indicative only)" if load[0] >= 0.5 else ""))
    C = sm.studies.minitaur.table_controller(args.speed)
    _, _, est = sm.studies.minitaur.minitaur_estimate(C)
    opts = dict(rtol=1e-12, atol=1e-12)   # the map settings of table_controller
    controllers = {s: _Controller(C, sm.ReturnMap(C.P.model, C.P.policy, confirm_failures=s, **opts))
                   for s in SETTINGS}
    dx0 = basin.sample_ellipsoid(est.S, args.rho * est.rho, args.samples, 0, distribution="level")
    times = {s: [] for s in SETTINGS}
    stats = {}
    for _ in range(args.repeats):
        for s in SETTINGS:
            F = basin.ClosedLoop(controllers[s])
            t0 = time.perf_counter()
            conv, status, strides, _ = basin.iterate(F, F.z_star + dx0, S=est.S, threads=args.threads)
            times[s].append(time.perf_counter() - t0)
            stats[s] = dict(converged=int(conv.sum()), failed=int(np.count_nonzero(status)),
                            strides=int(strides.sum()),
                            by_status={sm.STATUS[int(k)]: int(v) for k, v in zip(*np.unique(status, return_counts=True))
                                       if k})
    # the refutations, counted on the first stride of every sample (batch with refuted=True)
    for s in SETTINGS:
        F = basin.ClosedLoop(controllers[s])
        Z0 = F.z_star + dx0
        _, st, ref = F.P.batch(Z0, F.alpha(Z0), threads=args.threads, refuted=True)
        stats[s].update(first_stride_failed=int(np.count_nonzero(st)), first_stride_refuted=int(ref.sum()))
    base = statistics.median(times["none"])
    print(f"Minitaur basin at {args.speed} m/s, {args.samples} samples on the level set {args.rho:g} rho, "
          f"{args.threads} threads, {args.repeats} interleaved rounds (median):")
    print(f"{'confirm_failures':>18} {'time (s)':>9} {'ratio':>6} {'strides':>8} {'failed':>7} {'converged':>9} "
          f"{'1st-stride fails':>16} {'refuted':>8}")
    for s in SETTINGS:
        t = statistics.median(times[s])
        d = stats[s]
        print(f"{s:>18} {t:9.2f} {t / base:6.2f} {d['strides']:8d} {d['failed']:7d} {d['converged']:9d} "
              f"{d['first_stride_failed']:16d} {d['first_stride_refuted']:8d}  {d['by_status']}")


if __name__ == "__main__":
    main()
