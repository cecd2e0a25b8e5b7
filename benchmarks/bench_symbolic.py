#!/usr/bin/env python3
"""Generated (stridemap.symbolic) against hand-written models: stride times side by side.

The Scout II bounding model declared symbolically (tests/models/symbolic/bounding.py)
and the hand-written C++ model (``sm.models.Bounding()``), with fixed touchdown angles
(0.20, 0.26) rad at the passive fixed point ``Z_STAR`` of benchmarks/bench_strides.py,
at the default settings of ``sm.ReturnMap`` (dop853, rtol = atol = 1e-10); the SLIP
(tests/models/symbolic/slip.py) likewise at its seed gait:

* one stride P(z)                     ``P(z)``
* one stride with the Jacobian         ``P.jacobian(z)`` (P + DP)
* the generated model's first build   ``build()`` in a fresh process with an empty cache
                                       (generate, compile, load; the toolchain's pybind11
                                       host module included), and a second model's build
                                       in a cache that has the host module
* its cached load                     ``build()`` in a second process on that cache, with
                                       ``STRIDEMAP_SYMBOLIC_NO_COMPILE=1`` (a compile would fail)

Stride times are thread-CPU times (``time.thread_time``: the stride runs in the calling
thread), per call, medians over repetitions in which the two models alternate (the order
swapped every repetition), so that a change of the machine's load hits both alike. The
ratios (generated / hand-written) are the result; the target is <= 1.1. The
absolute times depend on the machine and its load: ``uptime`` and the CPU model are
printed with them. Usage (from the repository root)::

    python benchmarks/bench_symbolic.py [--quick] [--allow-load] [--json out.json]

Like bench_strides.py it refuses to measure while the 1-minute load is 0.5 or more, unless
``--allow-load`` (every table is then marked as measured under load).
"""
import argparse
import gc
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
try:
    import stridemap as sm
except ImportError:  # not installed and no PYTHONPATH: use the in-tree package
    sys.path.insert(0, str(ROOT / "python"))
    import stridemap as sm
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))
# the same problem and the same load policy as bench_strides.py
from bench_strides import TOUCHDOWN, Z_STAR, OtherLoad, cpu_model, load_banner, require_idle, uptime  # noqa: E402

TARGET_RATIO = 1.1          #: generated / hand-written stride time, the most a generated model may cost
TARGET_BUILD_S = 30.0       #: first build
TARGET_LOAD_S = 0.3         #: cached load

#: The child process that builds a declaration and prints the seconds build() took.
CHILD = r"""
import json, sys, time
sys.path[:0] = {paths!r}
import stridemap  # imported before the clock starts: the build is timed, not the import
from tests.models.symbolic import {module} as decl
t0 = time.perf_counter()
builder = decl.declare()
t1 = time.perf_counter()
cls = builder.build()
t2 = time.perf_counter()
cls()
print(json.dumps(dict(declare=t1 - t0, build=t2 - t1)))
"""


def log(msg):
    print(msg, file=sys.stderr, flush=True)


def build_in_child(module, cache_dir, no_compile):
    """Seconds of ``decl.declare()`` and of its ``build()`` in a new process with the cache
    in ``cache_dir``, as a dict (declare, build)."""
    env = dict(os.environ, STRIDEMAP_CACHE_DIR=str(cache_dir))
    if no_compile:
        env["STRIDEMAP_SYMBOLIC_NO_COMPILE"] = "1"
    paths = [str(Path(sm.__file__).resolve().parents[1]), str(ROOT)]  # the stridemap this process uses
    out = subprocess.run([sys.executable, "-c", CHILD.format(paths=paths, module=module)], env=env,
                         capture_output=True, text=True, timeout=600)
    if out.returncode != 0:
        raise RuntimeError(f"building {module} in a child process failed:\n{out.stderr[-3000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def interleaved(fns, iters, repeats):
    """Thread-CPU seconds per call of each of ``fns`` (a dict name -> callable): ``repeats``
    rounds, each running every function ``iters`` times, the order reversed every other
    round; garbage collection off. Returns name -> list of per-call times."""
    names = list(fns)
    for f in fns.values():  # warm-up
        f()
    samples = {n: [] for n in names}
    was = gc.isenabled()
    gc.disable()
    try:
        for r in range(repeats):
            for n in (names if r % 2 == 0 else names[::-1]):
                f = fns[n]
                t0 = time.thread_time()
                for _ in range(iters):
                    f()
                samples[n].append((time.thread_time() - t0) / iters)
    finally:
        if was:
            gc.enable()
    return samples


def calibrate(fn, seconds):
    """Calls of ``fn`` that take about ``seconds`` of thread-CPU time."""
    n, t0 = 0, time.thread_time()
    while True:
        fn()
        n += 1
        dt = time.thread_time() - t0
        if dt >= 0.02:
            return max(1, round(seconds * n / dt))


def compare(label, hw_map, gen_map, z, repeats, seconds):
    """Rows for P(z) and P + DP of the two maps at z."""
    z = np.asarray(z, dtype=float)
    dz = float(np.max(np.abs(gen_map(z) - hw_map(z))))
    rows = []
    for what, h, g in (("P(z)", lambda: hw_map(z), lambda: gen_map(z)),
                       ("P+DP", lambda: hw_map.jacobian(z), lambda: gen_map.jacobian(z))):
        iters = calibrate(h, seconds)
        s = interleaved({"hand-written": h, "generated": g}, iters, repeats)
        th, tg = statistics.median(s["hand-written"]), statistics.median(s["generated"])
        paired = statistics.median([b / a for a, b in zip(s["hand-written"], s["generated"])])
        rows.append(dict(model=label, quantity=what, hand_written_s=th, generated_s=tg, ratio=tg / th,
                         paired_ratio=paired, iters=iters, repeats=repeats, max_abs_dP=dz))
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer, shorter repetitions")
    ap.add_argument("--allow-load", action="store_true",
                    help="measure although the machine is loaded (the tables are then marked)")
    ap.add_argument("--json", help="write the results to this file")
    args = ap.parse_args(argv)
    repeats, seconds = (7, 0.05) if args.quick else (15, 0.15)

    try:
        from stridemap import symbolic  # noqa: F401
    except ImportError as err:
        sys.exit(f"bench_symbolic.py: stridemap.symbolic not available ({err})")
    start = require_idle(args.allow_load, "bench_symbolic.py")
    start.update(cpu=cpu_model(), cores=os.cpu_count())
    results = dict(machine=start, strides=[], builds=[])
    with tempfile.TemporaryDirectory(prefix="stridemap-bench-symbolic-") as tmp:
        for module in ("bounding", "slip"):
            # each from an empty cache of its own: the first build also compiles the
            # toolchain's pybind11 host module (once per cache; a second model reuses it)
            cache = Path(tmp) / module
            log(f"first build of the symbolic {module} (empty cache) ...")
            first = build_in_child(module, cache, no_compile=False)
            log(f"cached load of the symbolic {module} (second process) ...")
            loads = [build_in_child(module, cache, no_compile=True) for _ in range(3)]
            results["builds"].append(dict(model=module, declare_s=first["declare"], first_build_s=first["build"],
                                          cached_load_s=statistics.median(t["build"] for t in loads),
                                          cached_load_samples=[t["build"] for t in loads]))
        log("a second model's build (the host module cached) ...")
        second = build_in_child("slip", Path(tmp) / "bounding", no_compile=False)
        results["builds"].append(dict(model="slip, after bounding", declare_s=second["declare"],
                                      first_build_s=second["build"], cached_load_s=float("nan"),
                                      cached_load_samples=[]))
        cache = Path(tmp) / "bounding"

        os.environ["STRIDEMAP_CACHE_DIR"] = str(cache)
        from tests.models.symbolic import bounding as bounding_decl
        from tests.models.symbolic import slip as slip_decl

        # other processes' CPU during the stride timings (the builds' compilers are child
        # processes and would count as other load)
        other_load = OtherLoad()
        policy = sm.policies.FixedTouchdown(anterior=TOUCHDOWN[0], posterior=TOUCHDOWN[1])
        log("Scout II bounding strides ...")
        results["strides"] += compare("Scout II bounding", sm.ReturnMap(sm.models.Bounding(), policy),
                                      sm.ReturnMap(bounding_decl.build()(), policy), Z_STAR, repeats, seconds)
        policy = sm.policies.FixedTouchdown(angle=slip_decl.SEED_TOUCHDOWN)
        log("SLIP strides ...")
        results["strides"] += compare("SLIP", sm.ReturnMap(sm.models.SLIP(), policy),
                                      sm.ReturnMap(slip_decl.build()(), policy), slip_decl.SEED_Z, repeats, seconds)
    line, load = uptime()
    after = dict(uptime_end=line, load_end=load, other_load=other_load.cores())
    results["machine"].update(after)
    banner = load_banner(start, after)

    print(banner)
    print(f"\n{start['cores']} cores. Stride times: thread-CPU medians per call over {repeats} interleaved "
          "repetitions (compare the ratios; the times depend on the load). ratio = median(generated) / "
          "median(hand-written); paired = median over repetitions of their ratio.\n")
    print("| model | quantity | hand-written | generated | ratio | paired | target | max abs dP |")
    print("|:---|:---|---:|---:|---:|---:|---:|---:|")
    for r in results["strides"]:
        print(f"| {r['model']} | {r['quantity']} | {r['hand_written_s'] * 1e6:.2f} us "
              f"| {r['generated_s'] * 1e6:.2f} us | {r['ratio']:.3f} | {r['paired_ratio']:.3f} | <= {TARGET_RATIO} | {r['max_abs_dP']:.1e} |")
    print("\nbuild(): wall-clock seconds in a new process; the declaration itself (sympy) apart. First build: from "
          "an empty cache (generate, compile the model and the toolchain's pybind11 host module, load); 'slip, after "
          "bounding': a second model in a cache that has the host module.\n")
    print("| model | declare | first build | target | cached load (median of 3) | target |")
    print("|:---|---:|---:|---:|---:|---:|")
    for b in results["builds"]:
        load = f"{b['cached_load_s']:.3f} s" if b["cached_load_samples"] else "-"
        print(f"| {b['model']} | {b['declare_s']:.2f} s | {b['first_build_s']:.2f} s | <= {TARGET_BUILD_S:g} s "
              f"| {load} | <= {TARGET_LOAD_S:g} s |")
    print("\n" + banner)
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
