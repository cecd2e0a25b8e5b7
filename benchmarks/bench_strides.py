#!/usr/bin/env python3
"""Stride benchmarks of stridemap against the independent scipy implementation.

Everything runs in one process, for the Scout II bounding model
(``sm.models.Bounding()``) with fixed touchdown angles (0.20, 0.26) rad, at the
passive fixed point ``Z_STAR`` (forward speed 1.2 m/s), at rtol = atol = 1e-10:

* one stride P(z)                   C++ CVODES / ARKODE  vs  scipy ``bounding_return_map``
* one stride with the Jacobian       ``P.jacobian`` (exact)  vs  central differences (2*5 + 1 strides)
* a fixed-point solve, xd = 1.2      ``sm.fixed_point``  vs  ``scipy.optimize.least_squares``
* batch throughput of N strides      ``P.batch`` (1 and 2 threads)  vs  a serial loop
* the error of each result against a reference computed at rtol = atol = 1e-13,
  so that the timings are compared at (roughly) equal accuracy.

Times are medians over repeats of ``time.perf_counter`` loops, garbage collection
off. Usage::

    PYTHONPATH=python python3 benchmarks/bench_strides.py [--quick] [--json out.json]   # from the repository root

``--quick`` (fewer iterations and repeats) takes about 15-25 s, the full run about 60-90 s
on an idle 2-core machine. See benchmarks/README.md.
"""
import argparse
import datetime
import gc
import hashlib
import json
import os
import platform
import statistics
import subprocess
import sys
import threading
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import scipy
from scipy.optimize import least_squares

ROOT = Path(__file__).resolve().parents[1]
try:
    import stridemap as sm
except ImportError:  # not installed and no PYTHONPATH: use the in-tree package
    sys.path.insert(0, str(ROOT / "python"))
    import stridemap as sm
sys.path.insert(0, str(ROOT))
from tests.reference import scipy_models as ref  # noqa: E402  (the independent implementation)

# -- problem ------------------------------------------------------------------------------
#: Passive bounding fixed point on the anterior-touchdown section, z = (y, th, xd, yd, thd).
Z_STAR = np.array([0.322965936451375, -0.023206545975564, 1.2, -0.048585848929677, -4.685648620654215])
TOUCHDOWN = (0.20, 0.26)          #: (anterior, posterior) touchdown angles, rad
SPEED = 1.2                       #: xd fixed in the fixed-point solves, m/s
TOL = 1e-10                       #: rtol = atol of every benchmarked integration
TOL_REF = 1e-13                   #: rtol = atol of the reference results
PERTURBATION = 1e-3               #: size of the perturbations around Z_STAR
FD_STEP = 3e-7                    #: central-difference step of the scipy Jacobian (see README)
LSQ_TOL = 1e-10                   #: xtol = ftol = gtol of least_squares
SEED = 0                          #: seed of the batch states
INTEGRATORS = ("cvodes", "arkode")


@dataclass(frozen=True)
class Settings:
    """How many calls each measurement makes: ``iters`` calls per repeat, median of ``repeats``."""

    repeats: int            #: repeats of every timing loop
    stride_iters: int       #: C++ P(z) calls per repeat
    jacobian_iters: int     #: C++ P.jacobian calls per repeat
    fixed_point_iters: int  #: C++ fixed-point solves per repeat
    batch_n: int            #: states per C++ batch
    scipy_stride_iters: int
    scipy_jacobian_iters: int
    scipy_fixed_point_iters: int
    scipy_batch_n: int      #: states of the scipy serial loop (the first rows of the C++ batch)


FULL = Settings(repeats=7, stride_iters=300, jacobian_iters=60, fixed_point_iters=6, batch_n=2000,
                scipy_stride_iters=10, scipy_jacobian_iters=1, scipy_fixed_point_iters=1, scipy_batch_n=100)
QUICK = Settings(repeats=5, stride_iters=60, jacobian_iters=15, fixed_point_iters=2, batch_n=400,
                 scipy_stride_iters=3, scipy_jacobian_iters=1, scipy_fixed_point_iters=1, scipy_batch_n=20)


def log(msg):
    print(msg, file=sys.stderr, flush=True)


# -- timing -------------------------------------------------------------------------------
def timed(fn, iters, repeats, warmup=1):
    """Seconds per call of ``fn()``: median, min and max over ``repeats`` loops of ``iters`` calls.

    ``warmup`` untimed calls come first; the garbage collector is off while timing
    (as in :mod:`timeit`). Returns ``(stats, last result of fn)``.
    """
    out = None
    for _ in range(warmup):
        out = fn()
    samples = []
    gc_was_enabled = gc.isenabled()
    gc.disable()
    try:
        for _ in range(repeats):
            t0 = time.perf_counter()
            for _ in range(iters):
                out = fn()
            samples.append((time.perf_counter() - t0) / iters)
    finally:
        if gc_was_enabled:
            gc.enable()
    return summary(samples, iters), out


def summary(samples, iters):
    return dict(median=statistics.median(samples), min=min(samples), max=max(samples),
                iters=iters, samples=samples)


def max_err(a, b):
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))))


# -- states -------------------------------------------------------------------------------
def on_section(z, model):
    """``z`` with y set so that the anterior leg touches down at TOUCHDOWN[0]:
    y + L sin(th) = l0 cos(gamma_a). The lift accepts any y, but a y off this
    constraint is a different touchdown angle, and 1e-3 of it makes the robot fall."""
    par = dict(zip(model.parameter_names, model.parameter_values))
    z = np.array(z, dtype=float)
    z[0] = par["leg_length"] * np.cos(TOUCHDOWN[0]) - par["hip_to_com"] * np.sin(z[1])
    return z


def batch_states(n, model):
    """``n`` states around Z_STAR: (th, xd, yd, thd) + PERTURBATION * N(0, 1), y on the section."""
    rng = np.random.default_rng(SEED)
    Z = np.tile(Z_STAR, (n, 1))
    Z[:, 1:] += PERTURBATION * rng.standard_normal((n, 4))
    return np.array([on_section(z, model) for z in Z])


def fixed_point_guess(model):
    """Z_STAR moved by PERTURBATION along (th, xd, yd, thd) = (+, -, +, -), y on the section."""
    return on_section(Z_STAR + PERTURBATION * np.array([0.0, 1.0, -1.0, 1.0, -1.0]), model)


# -- the scipy implementation ---------------------------------------------------------------
class ScipyMap:
    """The scipy (DOP853) return map at one tolerance, counting its strides."""

    def __init__(self, tol):
        self.tol = tol
        self.strides = 0

    def __call__(self, z):
        self.strides += 1
        return ref.bounding_return_map(z, *TOUCHDOWN, rtol=self.tol, atol=self.tol)

    def jacobian(self, z, h=FD_STEP):
        """(P(z), dP/dz) by central differences: 2 * 5 + 1 strides."""
        z = np.asarray(z, dtype=float)
        J = np.empty((z.size, z.size))
        for j in range(z.size):
            e = np.zeros(z.size)
            e[j] = h
            J[:, j] = (self(z + e) - self(z - e)) / (2.0 * h)
        return self(z), J

    def fixed_point(self, z0):
        """z with P(z) = z and xd = SPEED by least_squares on [P(z) - z; xd - SPEED]
        (trust-region reflective, its default forward-difference Jacobian)."""
        def residual(z):
            return np.concatenate((self(z) - z, [z[2] - SPEED]))
        return least_squares(residual, z0, xtol=LSQ_TOL, ftol=LSQ_TOL, gtol=LSQ_TOL)

    def batch(self, Z):
        """Serial loop over the rows of Z."""
        return np.array([self(z) for z in Z])


# -- measurements ---------------------------------------------------------------------------
def references(model, policy, Z_batch):
    """Results at TOL_REF: C++ CVODES is the reference; the independent scipy implementation
    and ARKODE at the same tolerance check it."""
    log("references at rtol = atol = 1e-13 ...")
    P = sm.ReturnMap(model, policy, integrator="cvodes", rtol=TOL_REF, atol=TOL_REF)
    Pa = sm.ReturnMap(model, policy, integrator="arkode", rtol=TOL_REF, atol=TOL_REF)
    z1, J = P.jacobian(Z_STAR)
    Z1, status = P.batch(Z_batch, threads=0)
    if np.any(status != 0):
        raise RuntimeError(f"reference batch: {np.count_nonzero(status)} strides failed")
    z1_scipy = ScipyMap(TOL_REF)(Z_STAR)
    return dict(
        z1=z1, jacobian=J, batch=Z1,
        fixed_point_residual=max_err(z1, Z_STAR),           # Z_STAR is the fixed-point reference
        check_stride_scipy=max_err(z1, z1_scipy),
        check_jacobian_arkode=max_err(J, Pa.jacobian(Z_STAR)[1]),
        check_batch_arkode=max_err(Z1, Pa.batch(Z_batch, threads=0)[0]),
        jacobian_scale=float(np.max(np.abs(J))),
    )


def bench_cpp(integrator, model, policy, s, Z_batch, refs):
    """C++ timings and errors for one integrator."""
    log(f"C++ {integrator} ...")
    P = sm.ReturnMap(model, policy, integrator=integrator, rtol=TOL, atol=TOL)
    guess = fixed_point_guess(model)
    r = {}
    r["stride"], z1 = timed(lambda: P(Z_STAR), s.stride_iters, s.repeats)
    r["stride_error"] = max_err(z1, refs["z1"])
    r["jacobian"], (_, J) = timed(lambda: P.jacobian(Z_STAR), s.jacobian_iters, s.repeats)
    r["jacobian_error"] = max_err(J, refs["jacobian"])
    r["fixed_point"], fp = timed(lambda: sm.fixed_point(P, guess, fix={"xd": SPEED}),
                                 s.fixed_point_iters, s.repeats)
    r["fixed_point_error"] = max_err(fp.z, Z_STAR)
    r["fixed_point_iterations"] = int(fp.iterations)

    # Batch: 1 and 2 threads interleaved in every repeat, so that a drift of the machine
    # affects both alike.
    P.batch(Z_batch[:10], threads=2)
    samples = {1: [], 2: []}
    for _ in range(s.repeats):
        for threads in (1, 2):
            t0 = time.perf_counter()
            Z1, status = P.batch(Z_batch, threads=threads)
            samples[threads].append(time.perf_counter() - t0)
            if np.any(status != 0):
                raise RuntimeError(f"C++ {integrator} batch: {np.count_nonzero(status)} strides failed")
    n = len(Z_batch)
    for threads in (1, 2):
        r[f"batch_{threads}"] = summary([n / t for t in samples[threads]], n)   # strides/s
    r["batch_scaling"] = r["batch_2"]["median"] / r["batch_1"]["median"]
    r["batch_error"] = max_err(Z1, refs["batch"])
    return r


def bench_scipy(s, model, Z_batch, refs):
    """scipy timings and errors (same quantities as :func:`bench_cpp`)."""
    log("scipy ...")
    P = ScipyMap(TOL)
    guess = fixed_point_guess(model)
    r = {}
    r["stride"], z1 = timed(lambda: P(Z_STAR), s.scipy_stride_iters, s.repeats)
    r["stride_error"] = max_err(z1, refs["z1"])
    r["jacobian"], (_, J) = timed(lambda: P.jacobian(Z_STAR), s.scipy_jacobian_iters, s.repeats)
    r["jacobian_error"] = max_err(J, refs["jacobian"])
    r["jacobian_strides"] = 2 * Z_STAR.size + 1
    P.strides = 0
    r["fixed_point"], sol = timed(lambda: P.fixed_point(guess), s.scipy_fixed_point_iters, s.repeats, warmup=0)
    if not sol.success:
        raise RuntimeError(f"scipy fixed point: {sol.message}")
    r["fixed_point_error"] = max_err(sol.x, Z_STAR)
    r["fixed_point_iterations"] = int(sol.njev)
    r["fixed_point_strides"] = P.strides // (s.repeats * s.scipy_fixed_point_iters)
    Zs = Z_batch[:s.scipy_batch_n]
    stats, Z1 = timed(lambda: P.batch(Zs), 1, s.repeats, warmup=0)
    r["batch_1"] = summary([len(Zs) / t for t in stats["samples"]], len(Zs))
    r["batch_error"] = max_err(Z1, refs["batch"][:len(Zs)])
    return r


# -- machine --------------------------------------------------------------------------------
def cpu_model():
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def debian_versions(packages=("libsundials-dev", "libnlopt-cxx-dev", "libeigen3-dev")):
    try:
        out = subprocess.run(["dpkg-query", "-W", "-f=${Package} ${Version}\\n", *packages],
                             capture_output=True, text=True, timeout=10).stdout
    except (OSError, subprocess.SubprocessError):
        return {}
    return dict(line.split(" ", 1) for line in out.splitlines() if " " in line)


def parallel_baseline(seconds=0.3):
    """2-thread / 1-thread throughput of a GIL-free stdlib workload (sha256 of 8 MiB):
    what this machine gives to two threads, to read the batch scaling against."""
    buf = bytes(8 << 20)

    def rate(nthreads):
        count = [0] * nthreads
        stop = time.perf_counter() + seconds

        def work(i):
            while time.perf_counter() < stop:
                hashlib.sha256(buf).digest()
                count[i] += 1
        pool = [threading.Thread(target=work, args=(i,)) for i in range(nthreads)]
        t0 = time.perf_counter()
        for t in pool:
            t.start()
        for t in pool:
            t.join()
        return sum(count) / (time.perf_counter() - t0)
    rate(1)
    return statistics.median(rate(2) / rate(1) for _ in range(3))


def git_revision():
    """Commit of the working tree, with "+dirty" when tracked files are modified."""
    try:
        rev = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"],
                             capture_output=True, text=True, timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(ROOT), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return (rev + ("+dirty" if dirty else "")) if rev else "unknown"


def core_build():
    """sha256 prefix and modification time of the compiled module, to identify the build."""
    path = Path(sm._core.__file__)
    digest = hashlib.sha256(path.read_bytes()).hexdigest()[:12]
    mtime = datetime.datetime.fromtimestamp(path.stat().st_mtime).isoformat(timespec="seconds")
    return f"{path.name} {digest}, built {mtime}"


def machine_info():
    affinity = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    info = dict(
        date=datetime.date.today().isoformat(),
        cpu=cpu_model(), cores=os.cpu_count(), usable_cores=affinity,
        system=f"{platform.system()} {platform.release()} {platform.machine()}",
        python=platform.python_version(), numpy=np.__version__, scipy=scipy.__version__,
        stridemap=sm.__version__, revision=git_revision(), core_build=core_build(), libraries=debian_versions(),
        parallel_baseline=parallel_baseline(),
    )
    return info


class OtherLoad:
    """CPU time that *other* processes used while the benchmark ran, in cores on average:
    the machine's busy time (/proc/stat) minus this process's own CPU time (all threads).
    Near 0 on an idle machine; 1 means another process kept one core busy throughout."""

    def __init__(self):
        self.start = self._sample()

    @staticmethod
    def _sample():
        try:
            fields = [int(v) for v in Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:]]
        except (OSError, ValueError):
            return None
        busy = sum(fields[:8]) - fields[3] - fields[4]          # all but idle and iowait
        return busy / os.sysconf("SC_CLK_TCK"), time.process_time(), time.perf_counter()

    def cores(self):
        end = self._sample()
        if self.start is None or end is None:
            return float("nan")
        (b0, own0, t0), (b1, own1, t1) = self.start, end
        return max(0.0, (b1 - b0) - (own1 - own0)) / (t1 - t0)


def after_run(machine, other_load):
    """The parallel baseline and the build after the run, and warnings: when other work shared
    the CPUs (times are then pessimistic, thread scaling unreliable), or when the compiled
    module was replaced while the benchmark ran."""
    after = dict(other_load=other_load, parallel_baseline=parallel_baseline(), core_build=core_build())
    warnings = []
    baselines = (machine["parallel_baseline"], after["parallel_baseline"])
    if min(baselines) < 1.6 or not other_load < 0.1:
        warnings.append(f"WARNING: the machine was busy (other processes used {other_load:.2f} cores on average "
                        f"during the run; hashlib 2-thread baseline {baselines[0]:.2f} before, "
                        f"{baselines[1]:.2f} after): times are pessimistic, the thread scaling is unreliable.")
    if after["core_build"] != machine["core_build"]:
        warnings.append(f"WARNING: the compiled module was replaced during the run (now {after['core_build']}); "
                        "the results mix two builds.")
    return after, warnings


# -- report ---------------------------------------------------------------------------------
def fmt_ms(x):
    return f"{1e3 * x:.3g} ms" if x < 1 else f"{x:.3g} s"


def fmt_rate(x):
    return f"{x:,.0f} /s" if x >= 100 else f"{x:.3g} /s"


def fmt_err(x):
    return f"{x:.1e}"


def render(results):
    """The Markdown table and the notes under it."""
    c, a, s = results["cvodes"], results["arkode"], results["scipy"]
    refs, m = results["references"], results["machine"]

    def speedup(key, rate=False):
        def one(r):
            x = r[key]["median"] / s[key]["median"] if rate else s[key]["median"] / r[key]["median"]
            return f"{x:.3g}×"
        return f"{one(c)} / {one(a)}"

    def batch2_speedup():
        return " / ".join(f"{r['batch_2']['median'] / s['batch_1']['median']:.3g}×" for r in (c, a))

    rows = [
        ("stride P(z), time", *(fmt_ms(r["stride"]["median"]) for r in (c, a, s)), speedup("stride")),
        ("stride + Jacobian, time (scipy: central differences, 11 strides)",
         *(fmt_ms(r["jacobian"]["median"]) for r in (c, a, s)), speedup("jacobian")),
        ("fixed-point solve from a 1e-3 guess, time",
         *(fmt_ms(r["fixed_point"]["median"]) for r in (c, a, s)), speedup("fixed_point")),
        ("fixed-point solve, iterations (scipy: Jacobians, strides)",
         str(c["fixed_point_iterations"]), str(a["fixed_point_iterations"]),
         f"{s['fixed_point_iterations']} ({s['fixed_point_strides']} strides)", "—"),
        (f"batch, 1 thread (scipy: serial loop), N = {c['batch_1']['iters']} / {s['batch_1']['iters']}",
         *(fmt_rate(r["batch_1"]["median"]) for r in (c, a, s)), speedup("batch_1", rate=True)),
        ("batch, 2 threads", fmt_rate(c["batch_2"]["median"]), fmt_rate(a["batch_2"]["median"]),
         "— (serial)", f"{batch2_speedup()} (vs serial scipy)"),
        ("batch, 2 threads / 1 thread", f"{c['batch_scaling']:.2f}", f"{a['batch_scaling']:.2f}", "—", "—"),
        ("error of P(z): max \\|P(z) − z_ref\\|", *(fmt_err(r["stride_error"]) for r in (c, a, s)), "—"),
        ("error of DP: max \\|DP − DP_ref\\|", *(fmt_err(r["jacobian_error"]) for r in (c, a, s)), "—"),
        ("error of the fixed point: max \\|z* − z_ref*\\|",
         *(fmt_err(r["fixed_point_error"]) for r in (c, a, s)), "—"),
        ("error of the batch: max over rows \\|P(z_i) − ref_i\\|",
         *(fmt_err(r["batch_error"]) for r in (c, a, s)), "—"),
    ]
    head = ("quantity", "C++ CVODES", "C++ ARKODE", "scipy (DOP853)", "speed-up C++ vs scipy (CVODES / ARKODE)")
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join([":---"] + ["---:"] * (len(head) - 1)) + "|"]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    libs = ", ".join(f"{k} {v}" for k, v in m["libraries"].items()) or "unknown"
    notes = [
        "",
        f"Bounding model (Scout II), touchdown angles {TOUCHDOWN}, fixed point z* at xd = {SPEED} m/s; "
        f"rtol = atol = {TOL:g} everywhere; medians of {results['settings']['repeats']} repeats"
        f"{' (--quick)' if results['quick'] else ''}. Speed-up = scipy time / C++ time "
        f"(for throughputs C++ / scipy).",
        "",
        f"References at rtol = atol = {TOL_REF:g} (C++ CVODES): z_ref = P(z*), DP_ref (max \\|DP_ref\\| = "
        f"{refs['jacobian_scale']:.3g}), ref_i = P(z_i); z_ref* = z*, whose residual at {TOL_REF:g} is "
        f"{refs['fixed_point_residual']:.1e}. Checks of the references: scipy at {TOL_REF:g} differs by "
        f"{refs['check_stride_scipy']:.1e} in P(z*); ARKODE at {TOL_REF:g} by {refs['check_jacobian_arkode']:.1e} "
        f"in DP and {refs['check_batch_arkode']:.1e} in the batch.",
        "",
        f"Machine ({m['date']}): {m['cpu']}, {m['cores']} cores ({m['usable_cores']} usable), {m['system']}; "
        f"Python {m['python']}, numpy {m['numpy']}, scipy {m['scipy']}, "
        f"stridemap {m['stridemap']} ({m['revision']}; {m['core_build']}); {libs}. "
        f"GIL-free 2-thread / 1-thread baseline (hashlib): {m['parallel_baseline']:.2f} before, "
        f"{results['after']['parallel_baseline']:.2f} after the run; CPU used by other processes during the run: "
        f"{results['after']['other_load']:.2f} cores on average.",
    ]
    for warning in results["warnings"]:
        notes += ["", warning]
    return "\n".join(lines + notes)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer iterations and repeats (< 1 min)")
    ap.add_argument("--json", metavar="FILE", help="also write every sample and setting to FILE")
    args = ap.parse_args(argv)
    settings = QUICK if args.quick else FULL
    t_start = time.perf_counter()
    other_load = OtherLoad()

    model = sm.models.Bounding()
    policy = sm.policies.FixedTouchdown(anterior=TOUCHDOWN[0], posterior=TOUCHDOWN[1])
    Z_batch = batch_states(settings.batch_n, model)
    results = dict(quick=args.quick, settings=asdict(settings), machine=machine_info())
    refs = references(model, policy, Z_batch)
    for integrator in INTEGRATORS:
        results[integrator] = bench_cpp(integrator, model, policy, settings, Z_batch, refs)
    results["scipy"] = bench_scipy(settings, model, Z_batch, refs)
    results["references"] = {k: v for k, v in refs.items() if not isinstance(v, np.ndarray)}
    results["elapsed_s"] = time.perf_counter() - t_start
    results["after"], results["warnings"] = after_run(results["machine"], other_load.cores())

    print(render(results))
    print(f"\n(total {results['elapsed_s']:.0f} s)", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2) + "\n")
        log(f"wrote {args.json}")


if __name__ == "__main__":
    main()
