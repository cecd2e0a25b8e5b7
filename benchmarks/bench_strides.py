#!/usr/bin/env python3
"""Stride benchmarks of stridemap against the independent scipy implementation.

Everything runs in one process, for the Scout II bounding model
(``sm.models.Bounding()``) with fixed touchdown angles (0.20, 0.26) rad, at the
passive fixed point ``Z_STAR`` (forward speed 1.2 m/s). The C++ return map runs with
each backend, ``dop853`` (native, the default), ``cvodes`` and ``arkode`` (SUNDIALS),
at the default settings of ``sm.ReturnMap`` (rtol = atol = 1e-10); scipy runs at
the same tolerance:

* one stride P(z)                   C++  vs  scipy ``bounding_return_map``
* one stride at tight settings       dop853 at the loosest rtol = atol of TIGHT_TOLS
                                     whose stride error is <= TIGHT_ERROR
* P(z) at the stride error target    dop853 at the loosest rtol = atol of LOOSE_TOLS
                                     whose stride error is <= TARGETS['stride_error'] at z*
                                     and every batch state (the floor of the 12 us target)
* P + DP at a DP error target        dop853 at the loosest rtol = atol of LOOSE_TOLS
                                     whose DP error is <= LOOSE_JAC_ERROR at z* and at
                                     LOOSE_JAC_STATES batch states
* one stride with the Jacobian       ``P.jacobian`` (exact)  vs  central differences (2*5 + 1 strides)
* a fixed-point solve, xd = 1.2      ``sm.fixed_point``  vs  ``scipy.optimize.least_squares``
* batch throughput of N strides      ``P.batch`` (1 and 2 threads)  vs  a serial loop
* the error of each result against a reference computed at rtol = atol = 1e-13 (C++
  CVODES), so that the timings are compared at (roughly) equal accuracy; the tight stride's
  against heyoka in 80-bit long double when heyoka is installed, else dop853 at 1e-14 (the
  CVODES reference is itself about 1e-12 off);
* the Python overhead: ``P(z)`` and ``P.jacobian(z)`` from Python minus the same core call
  made in a C++ loop of the same module (``_core._repeat_stride``), and minus the same call
  made by the ``bench_core`` executable (benchmarks/cpp), when it is built.

Times are medians over repeats of ``time.perf_counter`` loops, garbage collection
off. Usage (from the repository root)::

    python benchmarks/bench_strides.py [--quick] [--json out.json] [--bench-core PATH]

``--quick`` (fewer repeats, shorter loops) takes about 30 s, the full run about 1-2 min
on an idle 2-core machine. See benchmarks/README.md.
"""
import argparse
import datetime
import gc
import hashlib
import importlib.util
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
TOL = 1e-10                       #: rtol = atol of scipy; the default of sm.ReturnMap (checked)
TOL_REF = 1e-13                   #: rtol = atol of the reference results
#: rtol = atol of the scipy stride that cross-checks the reference of the tight stride (just
#: above scipy's floor of 2.2e-14; its own error is about 1e-13).
TOL_TIGHT_CHECK = 2.3e-14
TIGHT_TOLS = (1e-10, 3e-11, 1e-11, 3e-12, 1e-12, 3e-13, 1e-13)   #: candidates of the tight dop853 setting
TIGHT_ERROR = 1e-12               #: stride error the tight setting must reach
LOOSE_TOLS = (1e-8, 3e-9, 1e-9, 3e-10, 1e-10)   #: candidates of the settings at an error target (P, P + DP)
LOOSE_JAC_ERROR = 1e-9            #: max |DP - DP_ref| / max |DP_ref| that setting must reach, at z* and
LOOSE_JAC_STATES = 10             #: ... at the first this many batch states (their own references)
PERTURBATION = 1e-3               #: size of the perturbations around Z_STAR
FD_STEP = 3e-7                    #: central-difference step of the scipy Jacobian (see README)
LSQ_TOL = 1e-10                   #: xtol = ftol = gtol of least_squares
SEED = 0                          #: seed of the batch states
INTEGRATORS = ("dop853", "cvodes", "arkode")
DEFAULT_INTEGRATOR = "dop853"     #: the integrator of sm.ReturnMap(model, policy) (checked)

#: The project's targets (for the default integrator unless stated), shown beside the results.
TARGETS = dict(
    stride=12e-6,                 #: s, default settings (faster than heyoka's compiled stances)
    stride_error=3e-9,
    stride_tight=25e-6,           #: s, at a stride error <= TIGHT_ERROR
    jacobian=40e-6,               #: s, default settings (heyoka, bench_peers.py: about 230 us)
    jacobian_error=1e-8,          #: max |DP - DP_ref| / max |DP_ref|
    jacobian_loose=40e-6,         #: s, P + DP at a DP error <= LOOSE_JAC_ERROR
    fixed_point=1e-3,             #: s
    batch_1=1e5,                  #: strides/s, one thread
    batch_scaling=1.9,            #: 2 threads / 1 thread
    speedup_stride=1000.0,        #: scipy time / C++ time, one stride
    overhead=1e-6,                #: s, P(z) from Python minus the same call in a C++ loop of the module
)


@dataclass(frozen=True)
class Settings:
    """How long each measurement runs. C++ loops are calibrated to ``repeat_s`` seconds per
    repeat (the number of calls is recorded); scipy loops make a fixed number of calls."""

    repeats: int            #: repeats of every timing loop (the median is reported)
    repeat_s: float         #: target duration of one repeat of a C++ loop, s
    batch_n: int            #: states per C++ batch
    scipy_stride_iters: int
    scipy_jacobian_iters: int
    scipy_fixed_point_iters: int
    scipy_batch_n: int      #: states of the scipy serial loop (the first rows of the C++ batch)
    overhead_rounds: int    #: alternations of bench_core and the same Python loop
    overhead_iters: int     #: P(z) calls per repeat in each of them (P.jacobian: a quarter)


FULL = Settings(repeats=7, repeat_s=0.15, batch_n=2000, scipy_stride_iters=10, scipy_jacobian_iters=1,
                scipy_fixed_point_iters=1, scipy_batch_n=100, overhead_rounds=7, overhead_iters=2000)
QUICK = Settings(repeats=5, repeat_s=0.04, batch_n=400, scipy_stride_iters=3, scipy_jacobian_iters=1,
                 scipy_fixed_point_iters=1, scipy_batch_n=20, overhead_rounds=3, overhead_iters=500)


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


def calibrated_iters(fn, seconds, probe_s=0.01):
    """Number of calls of ``fn()`` that take about ``seconds``, from calls made for at least
    ``probe_s`` (the first of them is also the warm-up)."""
    n, t0 = 0, time.perf_counter()
    while True:
        fn()
        n += 1
        elapsed = time.perf_counter() - t0
        if elapsed >= probe_s:
            return max(1, round(seconds * n / elapsed))


def timed_for(fn, seconds, repeats):
    """:func:`timed` with the number of calls per repeat calibrated to ``seconds``."""
    return timed(fn, calibrated_iters(fn, seconds), repeats)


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
def available_integrators(model, policy):
    """The integrators of INTEGRATORS that this build of sm.ReturnMap accepts."""
    names = []
    for name in INTEGRATORS:
        try:
            sm.ReturnMap(model, policy, integrator=name)
        except ValueError as err:
            log(f"skipping integrator {name!r}: {err}")
            continue
        names.append(name)
    return names


def return_map(model, policy, integrator):
    """The map at the default settings: ``sm.ReturnMap(model, policy)`` for the default
    integrator, else the same with ``integrator=``."""
    if integrator == DEFAULT_INTEGRATOR:
        return sm.ReturnMap(model, policy)
    return sm.ReturnMap(model, policy, integrator=integrator)


def check_defaults(model, policy, integrators):
    """``sm.ReturnMap(model, policy)`` must be the default integrator at rtol = atol = TOL:
    the same P(z*), bit for bit, as the map with these settings given explicitly."""
    if DEFAULT_INTEGRATOR not in integrators:
        return f"{DEFAULT_INTEGRATOR} is not available: the default settings were not checked"
    explicit = sm.ReturnMap(model, policy, integrator=DEFAULT_INTEGRATOR, rtol=TOL, atol=TOL)
    d = max_err(sm.ReturnMap(model, policy)(Z_STAR), explicit(Z_STAR))
    if d != 0.0:
        raise RuntimeError(f"sm.ReturnMap(model, policy) is not {DEFAULT_INTEGRATOR} at rtol = atol = {TOL:g} "
                           f"(P(z*) differs by {d:.1e}): the defaults changed, update the script")
    return None


def references(model, policy, Z_batch, integrators):
    """Results at TOL_REF: C++ CVODES is the reference; the independent scipy implementation,
    ARKODE and DOP853 at the same tolerance check it. The reference strides are those that
    CVODES integrates with the variational equations: CVODES puts them under error control,
    which makes the stride more accurate than a plain one at the same tolerance (for P(z*),
    about 8e-13 against 2e-11, measured against dop853 at 1e-14)."""
    log("references at rtol = atol = 1e-13 ...")
    P = sm.ReturnMap(model, policy, integrator="cvodes", rtol=TOL_REF, atol=TOL_REF)
    z1, J = P.jacobian(Z_STAR)
    Z1, _, status = P.batch(Z_batch, jacobian=True, threads=0)
    if np.any(status != 0):
        raise RuntimeError(f"reference batch: {np.count_nonzero(status)} strides failed")
    refs = dict(
        z1=z1, jacobian=J, batch=Z1,
        fixed_point_residual=max_err(z1, Z_STAR),           # Z_STAR is the fixed-point reference
        check_stride_scipy=max_err(z1, ScipyMap(TOL_REF)(Z_STAR)),
        jacobian_scale=float(np.max(np.abs(J))),
    )
    for name in ("arkode", "dop853"):
        if name in integrators:
            Q = sm.ReturnMap(model, policy, integrator=name, rtol=TOL_REF, atol=TOL_REF)
            refs[f"check_stride_{name}"] = max_err(z1, Q(Z_STAR))
            refs[f"check_jacobian_{name}"] = max_err(J, Q.jacobian(Z_STAR)[1])
            refs[f"check_batch_{name}"] = max_err(Z1, Q.batch(Z_batch, threads=0)[0])
    refs.update(tight_reference(model, policy, z1))
    return refs


def tight_reference(model, policy, z_cvodes):
    """The reference of the tight stride. Errors near TIGHT_ERROR = 1e-12 need a reference
    far below it, which the CVODES one at TOL_REF is not (it is about 1e-12 off). With heyoka
    installed (the ``bench`` extra): heyoka in 80-bit long double at tol 1.1e-19, the
    reference of bench_peers.py and work_precision.py. Without it: dop853 at rtol = atol =
    1e-14 (at 1e-13 it is within 1e-14 of the heyoka reference, work_precision.py). Both
    are cross-checked against the independent scipy stride at TOL_TIGHT_CHECK."""
    if importlib.util.find_spec("heyoka") is not None:
        log("reference of the tight stride (heyoka, 80-bit long double) ...")
        import bench_peers as bp
        z = np.asarray(bp.make_reference().stride(Z_STAR), dtype=float)
        what = "heyoka in 80-bit long double at tol 1.1e-19 (bench_peers.py)"
    else:
        log("reference of the tight stride (dop853 at rtol = atol = 1e-14; heyoka not installed) ...")
        z = sm.ReturnMap(model, policy, integrator="dop853", rtol=1e-14, atol=1e-14)(Z_STAR)
        what = "dop853 at rtol = atol = 1e-14 (heyoka is not installed)"
    return dict(z1_tight=z, tight_reference=what,
                check_tight_scipy=max_err(z, ScipyMap(TOL_TIGHT_CHECK)(Z_STAR)),
                check_tight_cvodes=max_err(z, z_cvodes))


def time_batch(P, Z, s, label):
    """Strides per second of ``P.batch(Z, threads=1)`` and ``threads=2``: the two alternate in
    every repeat, so that a drift of the machine affects both alike; each sample is a loop of
    batches calibrated to ``s.repeat_s`` at one thread."""
    P.batch(Z[:10], threads=2)
    t0 = time.perf_counter()
    P.batch(Z, threads=1)
    calls = max(1, round(s.repeat_s / (time.perf_counter() - t0)))
    samples = {1: [], 2: []}
    Z1 = None
    for _ in range(s.repeats):
        for threads in (1, 2):
            t0 = time.perf_counter()
            for _ in range(calls):
                Z1, status = P.batch(Z, threads=threads)
            samples[threads].append(calls * len(Z) / (time.perf_counter() - t0))
            if np.any(status != 0):
                raise RuntimeError(f"{label} batch: {np.count_nonzero(status)} strides failed")
    out = {f"batch_{t}": summary(samples[t], len(Z)) for t in (1, 2)}
    out["batch_calls"] = calls
    out["batch_scaling"] = out["batch_2"]["median"] / out["batch_1"]["median"]
    return out, Z1


def bench_cpp(integrator, model, policy, s, Z_batch, refs):
    """C++ timings and errors for one integrator, at the default settings."""
    log(f"C++ {integrator} ...")
    P = return_map(model, policy, integrator)
    guess = fixed_point_guess(model)
    r = {}
    r["stride"], z1 = timed_for(lambda: P(Z_STAR), s.repeat_s, s.repeats)
    r["stride_error"] = max_err(z1, refs["z1"])
    r["jacobian"], (_, J) = timed_for(lambda: P.jacobian(Z_STAR), s.repeat_s, s.repeats)
    r["jacobian_error"] = max_err(J, refs["jacobian"])
    r["jacobian_rel_error"] = r["jacobian_error"] / refs["jacobian_scale"]
    r["fixed_point"], fp = timed_for(lambda: sm.fixed_point(P, guess, fix={"xd": SPEED}),
                                     s.repeat_s, s.repeats)
    r["fixed_point_error"] = max_err(fp.z, Z_STAR)
    r["fixed_point_iterations"] = int(fp.iterations)
    batch, Z1 = time_batch(P, Z_batch, s, f"C++ {integrator}")
    r.update(batch)
    r["batch_error"] = max_err(Z1, refs["batch"])
    return r


def bench_tight(model, policy, s, refs):
    """dop853 at the loosest rtol = atol of TIGHT_TOLS whose stride error is <= TIGHT_ERROR
    (the error of every candidate is measured; the chosen one is timed)."""
    log("C++ dop853, tight settings ...")
    scan = []
    for tol in TIGHT_TOLS:
        P = sm.ReturnMap(model, policy, integrator="dop853", rtol=tol, atol=tol)
        scan.append(dict(tol=tol, stride_error=max_err(P(Z_STAR), refs["z1_tight"])))
        if scan[-1]["stride_error"] <= TIGHT_ERROR:
            break
    r = dict(scan=scan, tol=scan[-1]["tol"], stride_error=scan[-1]["stride_error"],
             reached=scan[-1]["stride_error"] <= TIGHT_ERROR)
    r["stride"], _ = timed_for(lambda: P(Z_STAR), s.repeat_s, s.repeats)
    return r


def loosest_tolerance(model, policy, errors, target):
    """The loosest rtol = atol of LOOSE_TOLS at which dop853 meets ``target``: ``errors(P)``
    gives (the error at z*, the largest error over the checked states) of the map P at a
    candidate. Returns (that map, or the tightest when none meets it; its record with every
    candidate's errors)."""
    scan = []
    for tol in LOOSE_TOLS:
        P = sm.ReturnMap(model, policy, integrator="dop853", rtol=tol, atol=tol)
        e_star, e_max = errors(P)
        scan.append(dict(tol=tol, error_at_z_star=e_star, max_error=e_max))
        if e_max <= target:
            break
    last = scan[-1]
    return P, dict(scan=scan, tol=last["tol"], error_at_z_star=last["error_at_z_star"],
                   max_error=last["max_error"], reached=last["max_error"] <= target)


def bench_loose_stride(model, policy, s, refs, Z_batch):
    """dop853 P(z) at the loosest tolerance whose stride error is <= TARGETS['stride_error'] at
    z* and at every batch state (against the references), timed at z*: the floor of a stride
    at the error target."""
    log("C++ dop853, P(z) at the stride error target ...")

    def errors(P):
        Z1, status = P.batch(Z_batch, threads=0)
        e_star = max_err(P(Z_STAR), refs["z1"])
        return e_star, (max(e_star, max_err(Z1, refs["batch"])) if not np.any(status) else np.inf)
    P, r = loosest_tolerance(model, policy, errors, TARGETS["stride_error"])
    r["stride"], _ = timed_for(lambda: P(Z_STAR), s.repeat_s, s.repeats)
    return r


def bench_loose_jacobian(model, policy, s, refs, Z_batch):
    """dop853 P + DP at the loosest tolerance whose DP error (relative to max |DP_ref|) is <=
    LOOSE_JAC_ERROR at z* and at each of the first LOOSE_JAC_STATES batch states, against
    their own references (CVODES at TOL_REF), timed at z*."""
    log("C++ dop853, P + DP at a DP error target ...")
    R = sm.ReturnMap(model, policy, integrator="cvodes", rtol=TOL_REF, atol=TOL_REF)
    states = [Z_STAR] + list(Z_batch[:LOOSE_JAC_STATES])
    ref_J = [refs["jacobian"]] + [R.jacobian(z)[1] for z in Z_batch[:LOOSE_JAC_STATES]]

    def errors(P):
        errs = [max_err(P.jacobian(z)[1], J) / float(np.max(np.abs(J))) for z, J in zip(states, ref_J)]
        return errs[0], max(errs)
    P, r = loosest_tolerance(model, policy, errors, LOOSE_JAC_ERROR)
    r["jacobian"], _ = timed_for(lambda: P.jacobian(Z_STAR), s.repeat_s, s.repeats)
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
    r["jacobian_rel_error"] = r["jacobian_error"] / refs["jacobian_scale"]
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


# -- the Python overhead ------------------------------------------------------------------------
BUILD_BENCH_CORE = ("cmake -S . -B build-bench -DSTRIDEMAP_BUILD_PYTHON=OFF -DSTRIDEMAP_BUILD_BENCHMARKS=ON "
                    "&& cmake --build build-bench --target bench_core")


def find_bench_core(path=None):
    """The ``bench_core`` executable: ``path`` if given, else the newest ``build*/bench_core``
    (or one level deeper) under the repository root; None if there is none."""
    if path is not None:
        p = Path(path)
        if not (p.is_file() and os.access(p, os.X_OK)):
            raise SystemExit(f"--bench-core: {path} is not an executable file")
        return p
    found = [p for pattern in ("build*/bench_core", "build*/*/bench_core") for p in ROOT.glob(pattern)
             if p.is_file() and os.access(p, os.X_OK)]
    return max(found, key=lambda p: p.stat().st_mtime) if found else None


def run_bench_core(exe, integrator, iters, repeats):
    out = subprocess.run([str(exe), "--only", integrator, "--iters", str(iters), "--repeats", str(repeats)],
                         capture_output=True, text=True, timeout=600)
    if out.returncode != 0:
        raise RuntimeError(f"{exe} failed ({out.returncode}): {out.stderr.strip()}")
    return json.loads(out.stdout)[integrator]


def bench_overhead(exe, model, policy, s, integrator=DEFAULT_INTEGRATOR):
    """P(z*) and P.jacobian(z*) from Python minus the same calls in C++ (``bench_core``), at the
    default settings. ``s.overhead_rounds`` rounds alternate the executable and the Python
    loops (the same numbers of calls and repeats), so that both see the same machine; the
    overhead is the median over the rounds of the difference of the two medians."""
    log(f"Python overhead ({integrator}, {exe.relative_to(ROOT) if exe.is_relative_to(ROOT) else exe}) ...")
    P = return_map(model, policy, integrator)
    n_stride, n_jac, reps = s.overhead_iters, max(1, s.overhead_iters // 4), s.repeats
    rounds = []
    for _ in range(s.overhead_rounds):
        cpp = run_bench_core(exe, integrator, n_stride, reps)
        py_stride, z1 = timed(lambda: P(Z_STAR), n_stride, reps)
        py_jac, (_, J) = timed(lambda: P.jacobian(Z_STAR), n_jac, reps)
        rounds.append(dict(cpp_stride=cpp["stride_s"], cpp_stride_min=cpp["stride_min_s"],
                           cpp_jacobian=cpp["jacobian_s"], cpp_jacobian_min=cpp["jacobian_min_s"],
                           py_stride=py_stride["median"], py_stride_min=py_stride["min"],
                           py_jacobian=py_jac["median"], py_jacobian_min=py_jac["min"]))
    med = lambda key: statistics.median(r[key] for r in rounds)
    r = dict(executable=str(exe), executable_built=datetime.datetime.fromtimestamp(exe.stat().st_mtime)
             .isoformat(timespec="seconds"), integrator=integrator, rounds=rounds,
             same_result=max(max_err(cpp["z"], z1), max_err(cpp["jacobian"], J)),
             module_built=datetime.datetime.fromtimestamp(Path(sm._core.__file__).stat().st_mtime)
             .isoformat(timespec="seconds"))
    for q in ("stride", "jacobian"):
        r[f"cpp_{q}"], r[f"py_{q}"] = med(f"cpp_{q}"), med(f"py_{q}")
        r[f"overhead_{q}"] = statistics.median(x[f"py_{q}"] - x[f"cpp_{q}"] for x in rounds)
        r[f"overhead_{q}_min"] = (min(x[f"py_{q}_min"] for x in rounds) - min(x[f"cpp_{q}_min"] for x in rounds))
    return r


def bench_overhead_in_process(model, policy, s, integrator=DEFAULT_INTEGRATOR):
    """P(z*) and P.jacobian(z*) from Python minus the same core calls made in a C++ loop of the
    same module (``_core._repeat_stride``: one call, the GIL released once, the same thread
    Workspace the direct calls use and a result object of its own, reused). Same binary, same process: the
    difference is the cost of the Python call alone (argument checks, the method's dispatch,
    the GIL, the new array). ``s.overhead_rounds`` rounds alternate the two loops; the overhead
    is the median over the rounds of the difference of the two medians."""
    log(f"Python overhead in process ({integrator}) ...")
    P = return_map(model, policy, integrator)
    z = np.array(Z_STAR, dtype=float)
    n_stride, n_jac, reps = s.overhead_iters, max(1, s.overhead_iters // 4), s.repeats
    rounds = []
    for _ in range(s.overhead_rounds):
        cpp_stride, z_cpp = timed(lambda: sm._core._repeat_stride(P._map, z, n_stride), 1, reps)
        py_stride, z1 = timed(lambda: P(z), n_stride, reps)
        cpp_jac, _ = timed(lambda: sm._core._repeat_stride(P._map, z, n_jac, True), 1, reps)
        py_jac, _ = timed(lambda: P.jacobian(z), n_jac, reps)
        rounds.append(dict(cpp_stride=cpp_stride["median"] / n_stride, py_stride=py_stride["median"],
                           cpp_jacobian=cpp_jac["median"] / n_jac, py_jacobian=py_jac["median"]))
    r = dict(integrator=integrator, rounds=rounds, same_result=max_err(z_cpp, z1))
    for q in ("stride", "jacobian"):
        r[f"cpp_{q}"] = statistics.median(x[f"cpp_{q}"] for x in rounds)
        r[f"py_{q}"] = statistics.median(x[f"py_{q}"] for x in rounds)
        r[f"overhead_{q}"] = statistics.median(x[f"py_{q}"] - x[f"cpp_{q}"] for x in rounds)
    return r


# -- machine --------------------------------------------------------------------------------
#: The 1-minute load average (``uptime``) from which timings are not figures to publish: with
#: two cores, 0.5 means another process had a quarter of the machine on average.
MAX_LOAD = 0.5


def uptime():
    """``uptime``'s line (its load averages over 1, 5 and 15 minutes) and the 1-minute load."""
    load1 = os.getloadavg()[0]
    try:
        line = subprocess.run(["uptime"], capture_output=True, text=True, timeout=5).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        line = ""
    return line or "load average: " + ", ".join(f"{x:.2f}" for x in os.getloadavg()), load1


def require_idle(allow_load, script):
    """Prints ``uptime`` and the CPU model; exits unless the 1-minute load is below MAX_LOAD
    or ``allow_load`` (``--allow-load``) is set, in which case the results are marked."""
    line, load = uptime()
    log(f"{script}: CPU {cpu_model()}; uptime: {line}")
    if load >= MAX_LOAD and not allow_load:
        sys.exit(f"{script}: refusing to measure: the 1-minute load is {load:.2f} (>= {MAX_LOAD}); timings "
                 f"taken now are not figures to publish. Re-run on an idle machine, or pass --allow-load to "
                 f"measure anyway (every table is then marked as measured under load).")
    return dict(uptime_start=line, load_start=load)


def under_load(machine, after):
    """Whether the run's timings are not figures to publish: the 1-minute load was MAX_LOAD or
    more at the start, or other processes used 0.1 core or more during the run. The load at
    the end counts the benchmark's own threads (a minute of a 2-thread batch alone lifts it
    to about 1), so it decides only where the other processes' CPU time was not measured."""
    start = machine.get("load_start", float("nan"))
    other = after.get("other_load")
    if other is None:
        return not max(start, after.get("load_end", float("nan"))) < MAX_LOAD
    return not (start < MAX_LOAD and other < 0.1)


def load_banner(machine, after):
    """The line printed above and below the results: the CPU, ``uptime`` at the start and the
    end, the CPU other processes used, and a loud mark when under_load()."""
    loads = (machine.get("load_start", float("nan")), after.get("load_end", float("nan")))
    text = (f"CPU {machine['cpu']}; uptime at the start: {machine.get('uptime_start', '?')}; at the end: "
            f"{after.get('uptime_end', '?')}")
    if after.get("other_load") is not None:
        text += f"; other processes used {after['other_load']:.2f} cores on average during the run"
    if under_load(machine, after):
        text = (f"**MEASURED UNDER LOAD (1-minute load {loads[0]:.2f} at the start, {loads[1]:.2f} at the end, "
                f"limit {MAX_LOAD}; other processes' CPU limit 0.1 core): NOT FIGURES TO PUBLISH.** " + text)
    return text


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


def module_location():
    """Whether stridemap was imported from this repository's python/ or from elsewhere."""
    path = Path(sm.__file__).resolve()
    return "in-tree python/" if path.is_relative_to(ROOT / "python") else "installed package"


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
        stridemap=sm.__version__, module=module_location(), revision=git_revision(), core_build=core_build(), libraries=debian_versions(),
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
    after["uptime_end"], after["load_end"] = uptime()
    warnings = []
    baselines = (machine["parallel_baseline"], after["parallel_baseline"])
    if min(baselines) < 1.6 or not other_load < 0.1:
        warnings.append(f"WARNING: the machine was busy (other processes used {other_load:.2f} cores on average "
                        f"during the run; hashlib 2-thread baseline {baselines[0]:.2f} before, "
                        f"{baselines[1]:.2f} after): times are pessimistic, the thread scaling is unreliable.")
    if under_load(machine, after):
        warnings.append("WARNING: " + load_banner(machine, after))
    if after["core_build"] != machine["core_build"]:
        warnings.append(f"WARNING: the compiled module was replaced during the run (now {after['core_build']}); "
                        "the results mix two builds.")
    return after, warnings


# -- report ---------------------------------------------------------------------------------
LABELS = dict(dop853="C++ dop853", cvodes="C++ CVODES", arkode="C++ ARKODE")


def fmt_time(x):
    if not np.isfinite(x):
        return "—"
    if abs(x) < 1e-3:
        return f"{1e6 * x:.3g} µs"
    return f"{1e3 * x:.3g} ms" if abs(x) < 1 else f"{x:.3g} s"


def fmt_rate(x):
    return f"{x:,.0f} /s" if x >= 100 else f"{x:.3g} /s"


def fmt_err(x):
    return f"{x:.1e}"


def met(ok):
    return "yes" if ok else "**no**"


def render(results):
    """The Markdown table and the notes under it."""
    names = results["integrators"]
    s, refs, m = results["scipy"], results["references"], results["machine"]
    tight, ov = results.get("tight"), results.get("overhead")
    d = results.get(DEFAULT_INTEGRATOR)
    T = TARGETS

    def cells(fn):
        return [fn(results[n]) for n in names]

    def speedups(key, rate=False):
        def one(r):
            x = r[key]["median"] / s[key]["median"] if rate else s[key]["median"] / r[key]["median"]
            return f"{x:,.4g}×"
        return " / ".join(cells(one))

    def default_only(text):
        return [text if n == DEFAULT_INTEGRATOR else "—" for n in names]

    def row(label, cpp, scipy_cell, speedup, target="—", ok=None):
        return (label, *cpp, scipy_cell, speedup, target, "—" if ok is None else met(ok))

    speedup_stride = s["stride"]["median"] / d["stride"]["median"] if d else float("nan")
    rows = [
        row("stride P(z), default settings, time", cells(lambda r: fmt_time(r["stride"]["median"])),
            fmt_time(s["stride"]["median"]), speedups("stride"),
            f"≤ {fmt_time(T['stride'])}; ≥ {T['speedup_stride']:.0f}× vs scipy",
            d and d["stride"]["median"] <= T["stride"] and speedup_stride >= T["speedup_stride"]),
        row("error of P(z): max \\|P(z) − z_ref\\|", cells(lambda r: fmt_err(r["stride_error"])),
            fmt_err(s["stride_error"]), "—", f"≤ {T['stride_error']:g}", d and d["stride_error"] <= T["stride_error"]),
    ]
    ls, lj = results.get("loose_stride"), results.get("loose_jacobian")

    def loose_rows(r, what, key, target, error_target, states):
        """The time and error rows of a setting at an error target (loosest_tolerance)."""
        return [row(f"{what} (dop853 at rtol = atol = {r['tol']:g}), time",
                    default_only(fmt_time(r[key]["median"])), "—", "—",
                    f"≤ {fmt_time(target)}", r[key]["median"] <= target),
                row(f"its error at z* / the largest at z* and {states}",
                    default_only(f"{fmt_err(r['error_at_z_star'])} / {fmt_err(r['max_error'])}"), "—", "—",
                    f"≤ {error_target:g}", r["reached"])]

    if ls:
        rows += loose_rows(ls, "stride P(z) at the error target", "stride", T["stride"], T["stride_error"],
                           f"the {results['settings']['batch_n']} batch states")
    if tight:
        rows += [
            row(f"stride P(z), tight settings (dop853 at rtol = atol = {tight['tol']:g}), time",
                default_only(fmt_time(tight["stride"]["median"])), "—", "—",
                f"≤ {fmt_time(T['stride_tight'])}", tight["stride"]["median"] <= T["stride_tight"]),
            row("error of the tight stride", default_only(fmt_err(tight["stride_error"])), "—", "—",
                f"≤ {TIGHT_ERROR:g}", tight["reached"]),
        ]
    rows += [
        row("stride + exact DP, default settings, time (scipy: central differences, 11 strides)",
            cells(lambda r: fmt_time(r["jacobian"]["median"])), fmt_time(s["jacobian"]["median"]),
            speedups("jacobian"), f"≤ {fmt_time(T['jacobian'])}",
            d and d["jacobian"]["median"] <= T["jacobian"]),
        row("error of DP: max \\|DP − DP_ref\\| / max \\|DP_ref\\|", cells(lambda r: fmt_err(r["jacobian_rel_error"])),
            fmt_err(s["jacobian_rel_error"]), "—", f"≤ {T['jacobian_error']:g}",
            d and d["jacobian_rel_error"] <= T["jacobian_error"]),
    ]
    if lj:
        rows += loose_rows(lj, f"stride + exact DP at a DP error ≤ {LOOSE_JAC_ERROR:g}", "jacobian",
                           T["jacobian_loose"], LOOSE_JAC_ERROR, f"{LOOSE_JAC_STATES} batch states")
    rows += [
        row("fixed-point solve from a 1e-3 guess, time", cells(lambda r: fmt_time(r["fixed_point"]["median"])),
            fmt_time(s["fixed_point"]["median"]), speedups("fixed_point"), f"≤ {fmt_time(T['fixed_point'])}",
            d and d["fixed_point"]["median"] <= T["fixed_point"]),
        row("fixed-point solve, iterations (scipy: Jacobians, strides)",
            cells(lambda r: str(r["fixed_point_iterations"])),
            f"{s['fixed_point_iterations']} ({s['fixed_point_strides']} strides)", "—"),
        row("error of the fixed point: max \\|z* − z_ref*\\|", cells(lambda r: fmt_err(r["fixed_point_error"])),
            fmt_err(s["fixed_point_error"]), "—"),
        row(f"batch, 1 thread (scipy: serial loop), N = {results['settings']['batch_n']} / {s['batch_1']['iters']}",
            cells(lambda r: fmt_rate(r["batch_1"]["median"])), fmt_rate(s["batch_1"]["median"]),
            speedups("batch_1", rate=True), f"≥ {T['batch_1']:,.0f} /s", d and d["batch_1"]["median"] >= T["batch_1"]),
        row("batch, 2 threads", cells(lambda r: fmt_rate(r["batch_2"]["median"])), "— (serial)",
            " / ".join(cells(lambda r: f"{r['batch_2']['median'] / s['batch_1']['median']:,.4g}×")) + " (vs serial scipy)"),
        row("batch, 2 threads / 1 thread", cells(lambda r: f"{r['batch_scaling']:.2f}"), "—", "—",
            f"≥ {T['batch_scaling']}", d and d["batch_scaling"] >= T["batch_scaling"]),
        row("error of the batch: max over rows \\|P(z_i) − ref_i\\|", cells(lambda r: fmt_err(r["batch_error"])),
            fmt_err(s["batch_error"]), "—"),
    ]
    ip = results.get("overhead_in_process")
    if ip:
        rows += [
            row("P(z) and P(z) + DP in a C++ loop of the module, time",
                default_only(f"{fmt_time(ip['cpp_stride'])}, {fmt_time(ip['cpp_jacobian'])}"), "—", "—"),
            row("Python overhead of P(z): Python − the module's C++ loop", default_only(fmt_time(ip["overhead_stride"])),
                "—", "—", f"≤ {fmt_time(T['overhead'])}",
                ip["overhead_stride"] <= T["overhead"] if ip["same_result"] == 0.0 else None),
            row("Python overhead of P.jacobian(z): Python − the module's C++ loop",
                default_only(fmt_time(ip["overhead_jacobian"])), "—", "—"),
        ]
    if ov:
        rows += [
            row("P(z) and P(z) + DP in C++ (bench_core), time",
                default_only(f"{fmt_time(ov['cpp_stride'])}, {fmt_time(ov['cpp_jacobian'])}"), "—", "—"),
            row("P(z) from Python − bench_core (another binary)", default_only(fmt_time(ov["overhead_stride"])),
                "—", "—"),
            row("P.jacobian(z) from Python − bench_core (another binary)",
                default_only(fmt_time(ov["overhead_jacobian"])), "—", "—"),
        ]
    else:
        rows += [row("P(z) from Python − bench_core (another binary)", default_only("not measured (no bench_core)"),
                     "—", "—")]
    head = ("quantity", *(LABELS[n] for n in names), "scipy (DOP853)",
            f"speed-up C++ vs scipy ({' / '.join(LABELS[n][4:] for n in names)})", f"target ({DEFAULT_INTEGRATOR})",
            "met")
    lines = [load_banner(m, results["after"]), ""]
    lines += ["| " + " | ".join(head) + " |", "|" + "|".join([":---"] + ["---:"] * (len(head) - 1)) + "|"]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]

    libs = ", ".join(f"{k} {v}" for k, v in m["libraries"].items()) or "unknown"
    checks = "; ".join(f"{name.upper() if name != 'dop853' else name} at {TOL_REF:g} by "
                       f"{refs[f'check_stride_{name}']:.1e} in P(z*), {refs[f'check_jacobian_{name}']:.1e} in DP "
                       f"and {refs[f'check_batch_{name}']:.1e} in the batch"
                       for name in ("dop853", "arkode") if f"check_stride_{name}" in refs)
    notes = [
        "",
        f"Bounding model (Scout II), touchdown angles {TOUCHDOWN}, fixed point z* at xd = {SPEED} m/s. "
        f"Default settings: `sm.ReturnMap(model, policy)` ({DEFAULT_INTEGRATOR}, rtol = atol = {TOL:g}); "
        f"CVODES and ARKODE at the same tolerances, scipy `solve_ivp` DOP853 at rtol = atol = {TOL:g}. "
        f"Medians of {results['settings']['repeats']} repeats{' (--quick)' if results['quick'] else ''}, "
        f"each C++ repeat a loop of about {results['settings']['repeat_s']:g} s. Speed-up = scipy time / C++ time "
        f"(for throughputs C++ / scipy). Targets are for {DEFAULT_INTEGRATOR}; "
        f"heyoka's figures are those of bench_peers.py (tol = 2.2e-16 for the stride, error ≈ 1e-14).",
        "",
        f"References at rtol = atol = {TOL_REF:g} (C++ CVODES, strides integrated with their variational "
        f"equations): z_ref = P(z*), DP_ref (max \\|DP_ref\\| = "
        f"{refs['jacobian_scale']:.3g}), ref_i = P(z_i); z_ref* = z*, whose residual at {TOL_REF:g} is "
        f"{refs['fixed_point_residual']:.1e}. Checks of the references: scipy at {TOL_REF:g} differs by "
        f"{refs['check_stride_scipy']:.1e} in P(z*); {checks}.",
    ]
    if tight:
        scan = ", ".join(f"{x['tol']:g} → {x['stride_error']:.1e}" for x in tight["scan"])
        notes += ["", f"Tight settings: the loosest rtol = atol of {', '.join(f'{t:g}' for t in TIGHT_TOLS)} whose "
                      f"dop853 stride error is ≤ {TIGHT_ERROR:g}, against {refs['tight_reference']} (it differs "
                      f"from the scipy stride at rtol = atol = {TOL_TIGHT_CHECK:g} by {refs['check_tight_scipy']:.1e} "
                      f"and from the CVODES reference above by {refs['check_tight_cvodes']:.1e}); errors measured "
                      f"(rtol → error): {scan}."
                      + ("" if tight["reached"] else " None reached it: the row shows the tightest.")]
    def loose_note(r, what, condition):
        scan = ", ".join(f"{x['tol']:g} → {x['error_at_z_star']:.1e} / {x['max_error']:.1e}" for x in r["scan"])
        return ["", f"{what}: the loosest rtol = atol of {', '.join(f'{t:g}' for t in LOOSE_TOLS)} whose "
                    f"{condition}; errors measured (rtol → at z* / largest): {scan}."
                    + ("" if r["reached"] else " None reached it: the row shows the tightest.")]

    if ls:
        notes += loose_note(ls, "P(z) at the error target",
                            f"dop853 stride error is ≤ {T['stride_error']:g} at z* and at every batch state "
                            f"(the default settings are rtol = atol = {TOL:g}, far inside it)")
    if lj:
        notes += loose_note(lj, "P + DP at a DP error target",
                            f"dop853 DP error (relative to max \\|DP_ref\\|) is ≤ {LOOSE_JAC_ERROR:g} at z* and at "
                            f"the first {LOOSE_JAC_STATES} batch states, each against its own reference at {TOL_REF:g}")
    if ip:
        notes += ["", f"Python overhead in process: {len(ip['rounds'])} rounds alternate "
                      f"{results['settings']['overhead_iters']} P(z) and "
                      f"{max(1, results['settings']['overhead_iters'] // 4)} P.jacobian calls from Python with the "
                      "same numbers of the same core calls in one C++ loop of the module (`_core._repeat_stride`, the "
                      f"GIL released once), × {results['settings']['repeats']} repeats; the overhead is the median over "
                      "the rounds of Python − C++ per call: the Python call alone (dispatch, argument check, GIL, the "
                      f"new array), same binary. The two loops' results differ by {ip['same_result']:.1e}. The target "
                      "is judged on this row: the difference to bench_core (below) also holds the two binaries' "
                      "differences of code generation and layout."]
    if ov:
        exe = Path(ov["executable"])
        exe = exe.relative_to(ROOT) if exe.is_relative_to(ROOT) else exe
        notes += ["", f"Python overhead: `{exe}` (built {ov['executable_built']}) and the same Python loops alternate "
                      f"in {len(ov['rounds'])} rounds of {results['settings']['overhead_iters']} P(z) and "
                      f"{max(1, results['settings']['overhead_iters'] // 4)} P.jacobian calls × "
                      f"{results['settings']['repeats']} repeats; the overhead is the median over the rounds of "
                      f"Python − C++. Python {fmt_time(ov['py_stride'])} and {fmt_time(ov['py_jacobian'])}, C++ "
                      f"{fmt_time(ov['cpp_stride'])} and {fmt_time(ov['cpp_jacobian'])} (medians over the rounds); the "
                      f"fastest repeats of all rounds differ by {fmt_time(ov['overhead_stride_min'])} and "
                      f"{fmt_time(ov['overhead_jacobian_min'])}. On a busy machine both differences are noise. "
                      f"bench_core's P(z*) and DP differ from the module's by {ov['same_result']:.1e}"
                      + (" (the same results; that does not prove the same build)." if ov["same_result"] == 0.0 else
                         ": they are not built from the same sources or flags, the overhead is unreliable.")
                      + (f" bench_core is older than the module (built {ov['module_built']}): rebuild it if the "
                         "sources changed." if ov["executable_built"] < ov["module_built"] else "")]
    else:
        notes += ["", "Python overhead not measured: `bench_core` is not built. Build it from the repository root "
                      f"with `{BUILD_BENCH_CORE}` (or pass `--bench-core PATH`)."]
    notes += [
        "",
        f"Machine ({m['date']}): {m['cpu']}, {m['cores']} cores ({m['usable_cores']} usable), {m['system']}; "
        f"Python {m['python']}, numpy {m['numpy']}, scipy {m['scipy']}, "
        f"stridemap {m['stridemap']} ({m['module']}, {m['core_build']}; repository at {m['revision']}); {libs}. "
        f"GIL-free 2-thread / 1-thread baseline (hashlib): {m['parallel_baseline']:.2f} before, "
        f"{results['after']['parallel_baseline']:.2f} after the run; CPU used by other processes during the run: "
        f"{results['after']['other_load']:.2f} cores on average.",
    ]
    for warning in results["warnings"]:
        notes += ["", warning]
    return "\n".join(lines + notes)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats, shorter loops (about 30 s)")
    ap.add_argument("--json", metavar="FILE", help="also write every sample and setting to FILE")
    ap.add_argument("--bench-core", metavar="PATH",
                    help="the bench_core executable (default: the newest build*/bench_core of the repository)")
    ap.add_argument("--allow-load", action="store_true",
                    help=f"measure even when the 1-minute load is >= {MAX_LOAD} (the results are then marked)")
    args = ap.parse_args(argv)
    load = require_idle(args.allow_load, "bench_strides.py")
    settings = QUICK if args.quick else FULL
    exe = find_bench_core(args.bench_core)
    t_start = time.perf_counter()
    other_load = OtherLoad()

    model = sm.models.Bounding()
    policy = sm.policies.FixedTouchdown(anterior=TOUCHDOWN[0], posterior=TOUCHDOWN[1])
    integrators = available_integrators(model, policy)
    warnings = [w for w in (check_defaults(model, policy, integrators),) if w]
    Z_batch = batch_states(settings.batch_n, model)
    results = dict(quick=args.quick, settings=asdict(settings), targets=TARGETS, integrators=integrators,
                   machine=machine_info() | load)
    refs = references(model, policy, Z_batch, integrators)
    for integrator in integrators:
        results[integrator] = bench_cpp(integrator, model, policy, settings, Z_batch, refs)
    if "dop853" in integrators:
        results["tight"] = bench_tight(model, policy, settings, refs)
        results["loose_jacobian"] = bench_loose_jacobian(model, policy, settings, refs, Z_batch)
        results["loose_stride"] = bench_loose_stride(model, policy, settings, refs, Z_batch)
    if DEFAULT_INTEGRATOR in integrators:
        results["overhead_in_process"] = bench_overhead_in_process(model, policy, settings)
    if exe is not None and DEFAULT_INTEGRATOR in integrators:
        results["overhead"] = bench_overhead(exe, model, policy, settings)
    elif exe is None:
        log(f"bench_core not found: build it with `{BUILD_BENCH_CORE}`; skipping the Python overhead")
    results["scipy"] = bench_scipy(settings, model, Z_batch, refs)
    results["references"] = {k: v for k, v in refs.items() if not isinstance(v, np.ndarray)}
    results["elapsed_s"] = time.perf_counter() - t_start
    results["after"], more = after_run(results["machine"], other_load.cores())
    results["warnings"] = warnings + more

    print(render(results))
    print(f"\n(total {results['elapsed_s']:.0f} s)", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2) + "\n")
        log(f"wrote {args.json}")


if __name__ == "__main__":
    main()
