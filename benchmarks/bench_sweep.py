#!/usr/bin/env python3
"""Throughput of ``sm.sweep`` on its two engines: the in-process thread pool versus a
``dask.distributed.LocalCluster`` of 2 worker processes (one thread each), and the
overhead per chunk.

* gaits, points/s      ``sm.sweep.gaits(sm.models.Bounding, grid)`` over forward speed x
                       gamma_a near the seed (1.2 m/s, 0.20, 0.26), ``chunks`` points a chunk
                       (each warm-started from its predecessor)
* strides, strides/s   ``sm.sweep.run(fn, grid)`` where ``fn`` iterates the passive return
                       map ``STRIDES`` strides from the fixed point (the work of a basin
                       sample or a simulation); points/s x STRIDES
* overhead per chunk   ``sm.sweep.run`` of a function that returns at once, one point per
                       chunk: the engine's cost of a chunk (submit, run, gather, store)
                       without and with a zarr store (the store's lock is taken once per
                       sweep; each chunk writes its arrays and its flag)
* resume per chunk     the same call again on the complete store: the lock, the checks of
                       the fingerprint and the verification of every stored chunk (each
                       array's chunk present and readable), nothing computed

Times are medians over repeats of ``time.perf_counter``; the cluster is started once
(its start-up time is reported apart). Usage (from the repository root)::

    python benchmarks/bench_sweep.py [--quick] [--json out.json]

``--quick`` takes about 1 min, the full run about 3 min on an idle 2-core machine.
"""
import argparse
import datetime
import json
import os
import platform
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
try:
    import stridemap as sm
except ImportError:  # not installed: the in-tree package
    sys.path.insert(0, str(ROOT / "python"))
    import stridemap as sm

STRIDES = 50
Z_STAR = np.array([0.322965936451375, -0.023206545975564, 1.2, -0.048585848929677, -4.685648620654215])


def strides(a, b):
    """``STRIDES`` strides of the passive map from the fixed point (a, b: grid values,
    unused by the work, so that every point costs the same)."""
    P = sm.ReturnMap(sm.models.Bounding(), sm.policies.FixedTouchdown(anterior=0.20, posterior=0.26))
    z = Z_STAR.copy()
    for _ in range(STRIDES):
        z = P(z)
    return {"y": z[0]}


def nothing(a, b):
    return {"value": a}


def timed(f, repeats):
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--json")
    args = ap.parse_args()
    from dask.distributed import Client, LocalCluster
    repeats = 3 if args.quick else 5
    n_gait = (4, 4) if args.quick else (6, 6)
    gait_grid = {"forward_speed": np.linspace(1.1, 1.3, n_gait[0]),
                 "touchdown_anterior": np.linspace(0.19, 0.21, n_gait[1]), "touchdown_posterior": [0.26]}
    stride_grid = {"a": np.arange(8 if args.quick else 16, dtype=float), "b": [0.0, 1.0]}
    over_grid = {"a": np.arange(40 if args.quick else 100, dtype=float), "b": [0.0]}
    n_stride_points = stride_grid["a"].size * 2
    n_over = over_grid["a"].size
    tmp = Path(tempfile.mkdtemp())
    t0 = time.perf_counter()
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                           silence_logs=40)
    client = Client(cluster)
    t_start = time.perf_counter() - t0
    rows = {}
    try:
        for engine, kw in (("threads (2)", dict(threads=2)), ("LocalCluster (2 processes)", dict(client=client))):
            r = {}
            n = gait_grid["forward_speed"].size * gait_grid["touchdown_anterior"].size
            t = timed(lambda: sm.sweep.gaits(sm.models.Bounding, gait_grid, chunks=n // 4, progress=False, **kw),
                      repeats)
            r["gaits points/s"] = n / t
            t = timed(lambda: sm.sweep.run(strides, stride_grid, chunks=4, progress=False, **kw), repeats)
            r["strides/s"] = n_stride_points * STRIDES / t
            r["stride points/s"] = n_stride_points / t
            t = timed(lambda: sm.sweep.run(nothing, over_grid, chunks=1, progress=False, **kw), repeats)
            r["overhead per chunk, s"] = t / n_over

            def stored():
                path = tmp / "bench.zarr"
                shutil.rmtree(path, ignore_errors=True)
                sm.sweep.run(nothing, over_grid, chunks=1, progress=False, store=path, **kw)
            r["overhead per chunk with a store, s"] = timed(stored, repeats) / n_over
            path = tmp / "bench.zarr"
            r["resume per chunk (verify), s"] = timed(
                lambda: sm.sweep.run(nothing, over_grid, chunks=1, progress=False, store=path, **kw), repeats) / n_over
            rows[engine] = r
            print(engine, {k: f"{v:.4g}" for k, v in r.items()}, flush=True)
    finally:
        client.close()
        cluster.close()
        shutil.rmtree(tmp, ignore_errors=True)
    print(f"LocalCluster start-up: {t_start:.2f} s")
    out = dict(date=datetime.date.today().isoformat(), machine=platform.machine(), cpus=os.cpu_count(),
               python=platform.python_version(), quick=args.quick, strides_per_point=STRIDES,
               gait_grid=list(n_gait), cluster_startup_s=t_start, results=rows)
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
