#!/usr/bin/env python3
"""Benchmarks of the other models and of two analysis tools, native backend against CVODES.

Everything runs in one process, at the default settings of ``sm.ReturnMap`` (rtol = atol
= 1e-10) unless stated:

* one stride P(z) and one stride with its exact Jacobian for the SLIP (apex map of the
  3.0 m/s gait, touchdown 0.3 rad), the pronking model (``PronkPitchControl(0.8, 0.29)``
  at its steady gait) and the Minitaur (``VirtualPivot`` at the passive fixed point of
  the README), with ``dop853`` (the default) and ``cvodes``; errors against CVODES at
  rtol = atol = 1e-12;
* a continuation of notebook 01 (``sm.continue_family`` of the 1.2 m/s bounding gait in
  ``touchdown_posterior``), seconds per family point, with each backend;
* a basin-of-attraction sampling run of the Minitaur (``sm.basin.sampling_estimate`` on
  the DLQR-stabilised 2.25 m/s gait, as in the README): 10^6 samples on 2 threads with
  dop853 (5000 with ``--quick``), and both backends on a common subset.

Usage (from the repository root)::

    python benchmarks/bench_models.py [--quick] [--json out.json] [--basin-samples N]

``--quick`` takes about 1 min; the full run is dominated by the 10^6-sample basin run
(tens of minutes on a 2-core machine). See benchmarks/README.md.
"""
import argparse
import collections
import json
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_strides import (  # noqa: E402  (also puts stridemap on the path)
    MAX_LOAD,
    OtherLoad,
    after_run,
    fmt_time,
    load_banner,
    log,
    machine_info,
    max_err,
    require_idle,
    sm,
    timed,
    timed_for,
)
from stridemap import basin  # noqa: E402
from stridemap.studies.pronking import scenarios as ps  # noqa: E402

INTEGRATORS = ("dop853", "cvodes")
DEFAULT_INTEGRATOR = "dop853"     #: the integrator of sm.ReturnMap(model, policy)
TOL_REF = 1e-12                   #: rtol = atol of the CVODES reference of the model strides
TOL_CHECK = 1e-13                 #: rtol = atol of the dop853 results that check the reference
BASIN_SPEED = 2.25                #: m/s, the gait of the README's basin snippet
BASIN_THREADS = 2
CONTINUATION = dict(parameter="touchdown_posterior", direction=-1, step=0.01, max_step=0.05)


@dataclass(frozen=True)
class Settings:
    repeats: int              #: repeats of every timing loop (the median is reported)
    repeat_s: float           #: target duration of one repeat, s
    continuation_points: int  #: max_points of the continuation (notebook 01: 70)
    continuation_repeats: int
    basin_samples: int        #: samples of the dop853 basin run
    basin_common: int         #: samples of the run made with both backends


FULL = Settings(repeats=7, repeat_s=0.15, continuation_points=70, continuation_repeats=3,
                basin_samples=10**6, basin_common=2000)
QUICK = Settings(repeats=5, repeat_s=0.04, continuation_points=12, continuation_repeats=1,
                 basin_samples=5000, basin_common=500)


def return_map(model, policy, integrator, **options):
    """``sm.ReturnMap(model, policy)`` for the default integrator, else with ``integrator=``."""
    if integrator == DEFAULT_INTEGRATOR:
        return sm.ReturnMap(model, policy, **options)
    return sm.ReturnMap(model, policy, integrator=integrator, **options)


# -- the models --------------------------------------------------------------------------------
def slip():
    """The README's SLIP gait: apex map z = (y, xd) at 3.0 m/s, touchdown angle 0.3 rad."""
    model = sm.models.SLIP()
    g = sm.find_gait(model, forward_speed=3.0, touchdown=0.3)
    return model, g.return_map.policy, g.z, "apex section, gait at 3.0 m/s, touchdown 0.3 rad"


def pronking():
    """The README's (seed 000) controlled pronk: PronkPitchControl(0.8, 0.29) at its steady gait."""
    model = sm.models.Pronking()
    policy = sm.policies.PronkPitchControl(0.8, 0.29)
    z, _, _ = ps.steady_gait(model, policy, [0.29, 0, 0.8, 0, 0.15, 0.15], strides=150)
    return model, policy, z, "apex section, PronkPitchControl(0.8, 0.29), steady gait of ps.steady_gait"


def minitaur():
    """The README's (seed 002, part 1) Minitaur: VirtualPivot at its passive fixed point."""
    model = sm.models.Minitaur()
    policy = sm.policies.VirtualPivot(k_p=2300, k_a=2300, d_p=0, d_a=0, l_p=0.2, theta_td_p=1.8294, symmetric=True)
    P = sm.ReturnMap(model, policy, rtol=1e-12, atol=1e-12)
    fp = sm.fixed_point(P, np.array([3.1784, 0.1305, 0.0288, -16.6392, 12.4912, -6.7321]), tol=1e-10)
    return model, policy, fp.z, "posterior-liftoff section, VirtualPivot (alpha_3 preset), fixed point to 1e-10"


MODELS = dict(SLIP=slip, Pronking=pronking, Minitaur=minitaur)


def bench_model(name, s):
    log(f"{name} ...")
    model, policy, z, description = MODELS[name]()
    Pref = sm.ReturnMap(model, policy, integrator="cvodes", rtol=TOL_REF, atol=TOL_REF)
    z_ref, J_ref = Pref(z), Pref.jacobian(z)[1]
    scale = float(np.max(np.abs(J_ref)))
    Pchk = sm.ReturnMap(model, policy, integrator="dop853", rtol=TOL_CHECK, atol=TOL_CHECK)
    r = dict(description=description, z=z.tolist(), jacobian_scale=scale,
             check_stride_dop853=max_err(Pchk(z), z_ref),
             check_jacobian_dop853=max_err(Pchk.jacobian(z)[1], J_ref) / scale)
    for integrator in INTEGRATORS:
        P = return_map(model, policy, integrator)
        q = {}
        q["stride"], z1 = timed_for(lambda: P(z), s.repeat_s, s.repeats)
        q["jacobian"], (_, J) = timed_for(lambda: P.jacobian(z), s.repeat_s, s.repeats)
        q["stride_error"] = max_err(z1, z_ref)
        q["jacobian_rel_error"] = max_err(J, J_ref) / scale
        r[integrator] = q
    return r


# -- continuation --------------------------------------------------------------------------------
def bench_continuation(s):
    """Seconds per point of notebook 01's continuation from the 1.2 m/s gait."""
    log("continuation ...")
    model = sm.models.Bounding()
    g = sm.find_gait(model, 1.2, (0.2, 0.26), tol=1e-10, rtol=1e-12, atol=1e-12)
    r, fams = {}, {}
    for integrator in INTEGRATORS:
        opts = {} if integrator == DEFAULT_INTEGRATOR else dict(integrator=integrator)
        call = lambda: sm.continue_family(g, max_points=s.continuation_points, **CONTINUATION, **opts)  # noqa: E731
        stats, fam = timed(call, 1, s.continuation_repeats, warmup=0)
        fams[integrator] = fam
        r[integrator] = dict(total=stats, points=len(fam.values), per_point=stats["median"] / len(fam.values),
                             folds=[f["parameter"] for f in fam.folds], stop_reason=fam.stop_reason,
                             max_residual=float(np.max(fam.residual)))
    a, b = (fams[n] for n in INTEGRATORS)
    r["same_points"] = len(a.values) == len(b.values)
    if r["same_points"]:
        r["max_z_difference"] = max_err(a.z, b.z)
        r["max_value_difference"] = max_err(a.values, b.values)
    return r


# -- basin sampling --------------------------------------------------------------------------------
class _Controller:
    """A copy of a DLQR controller with another return map (``basin.ClosedLoop`` reads these)."""

    def __init__(self, c, P):
        self.P, self.z_star, self.K, self.columns, self.r = P, c.z_star, c.K, c.columns, c.r


def status_counts(smp):
    """{"converged": n, "not converged": n (completed strides), <failure status>: n}."""
    counts = collections.Counter()
    for conv, st in zip(smp.converged, smp.status):
        counts["converged" if conv else ("not converged" if st == 0 else sm.STATUS[int(st)])] += 1
    return dict(counts.most_common())


def sampling_run(controller, est, samples, seed=0):
    t0 = time.perf_counter()
    smp = basin.sampling_estimate(controller, est.S, 8 * est.rho, samples=samples, seed=seed,
                                  threads=BASIN_THREADS)
    seconds = time.perf_counter() - t0
    strides = int(smp.strides.sum())
    return dict(samples=samples, seconds=seconds, strides=strides, strides_per_s=strides / seconds,
                status=status_counts(smp), rho_ratio=smp.rho / est.rho), smp


def bench_basin(s):
    """``basin.sampling_estimate(C, est.S, 8 * est.rho, samples=N)`` on 2 threads, as in the README."""
    log("basin: controller and SOS estimate (not timed) ...")
    C = sm.studies.minitaur.table_controller(BASIN_SPEED)
    t0 = time.perf_counter()
    _, _, est = sm.studies.minitaur.minitaur_estimate(C)
    r = dict(speed=BASIN_SPEED, threads=BASIN_THREADS, setup_s=time.perf_counter() - t0, rho_sos=est.rho,
             integrator=C.P.integrator)
    # both backends on the same samples (map settings of table_controller: rtol = atol = 1e-12)
    opts = dict(rtol=1e-12, atol=1e-12)
    common = {}
    for integrator in INTEGRATORS:
        log(f"basin: {s.basin_common} samples with {integrator} ...")
        Ci = C if integrator == C.P.integrator else _Controller(C, sm.ReturnMap(C.P.model, C.P.policy,
                                                                                 integrator=integrator, **opts))
        r[f"common_{integrator}"], common[integrator] = sampling_run(Ci, est, s.basin_common, seed=1)
    a, b = (common[n] for n in INTEGRATORS)
    r["common_disagreements"] = int(np.count_nonzero(a.converged != b.converged))
    log(f"basin: {s.basin_samples} samples with {C.P.integrator} ...")
    r["run"], _ = sampling_run(C, est, s.basin_samples)
    return r


# -- report ------------------------------------------------------------------------------------------
def fmt_counts(counts, n):
    return ", ".join(f"{k} {100 * v / n:.3g}%" for k, v in counts.items())


def render(results):
    s, m = results["settings"], results["machine"]
    head = ("quantity", "C++ dop853", "C++ CVODES", "CVODES / dop853", "error dop853", "error CVODES")
    lines = [load_banner(m, results["after"]), ""]
    lines += ["| " + " | ".join(head) + " |", "|" + "|".join([":---"] + ["---:"] * (len(head) - 1)) + "|"]

    def add(*cells):
        lines.append("| " + " | ".join(str(c) for c in cells) + " |")

    for name in MODELS:
        r = results["models"][name]
        d, c = r["dop853"], r["cvodes"]
        add(f"{name}: stride P(z), time", fmt_time(d["stride"]["median"]), fmt_time(c["stride"]["median"]),
            f"{c['stride']['median'] / d['stride']['median']:.3g}×", f"{d['stride_error']:.1e}",
            f"{c['stride_error']:.1e}")
        add(f"{name}: stride + exact DP, time (error relative to max \\|DP\\|)", fmt_time(d["jacobian"]["median"]),
            fmt_time(c["jacobian"]["median"]), f"{c['jacobian']['median'] / d['jacobian']['median']:.3g}×",
            f"{d['jacobian_rel_error']:.1e}", f"{c['jacobian_rel_error']:.1e}")
    ct = results["continuation"]
    d, c = ct["dop853"], ct["cvodes"]
    add(f"continuation (notebook 01, touchdown_posterior), time per point ({d['points']} / {c['points']} points)",
        fmt_time(d["per_point"]), fmt_time(c["per_point"]), f"{c['per_point'] / d['per_point']:.3g}×",
        "—", "—")
    b = results["basin"]
    run, cd, cc = b["run"], b["common_dop853"], b["common_cvodes"]
    add(f"Minitaur basin sampling, {run['samples']:,} samples, {b['threads']} threads: time (strides/s)",
        f"{fmt_time(run['seconds'])} ({run['strides_per_s']:,.0f} /s)", "—", "—", "—", "—")
    add(f"Minitaur basin sampling, {cd['samples']:,} common samples: time (strides/s)",
        f"{fmt_time(cd['seconds'])} ({cd['strides_per_s']:,.0f} /s)",
        f"{fmt_time(cc['seconds'])} ({cc['strides_per_s']:,.0f} /s)",
        f"{cd['strides_per_s'] / cc['strides_per_s']:.3g}× (strides/s)", "—", "—")

    notes = [
        "",
        f"Default settings: `sm.ReturnMap(model, policy)` (dop853, rtol = atol = 1e-10) and the same with "
        f"`integrator=\"cvodes\"`. Medians of {s['repeats']} repeats{' (--quick)' if results['quick'] else ''}, "
        f"each a loop of about {s['repeat_s']:g} s. Errors: max \\|P(z) − z_ref\\| and max \\|DP − DP_ref\\| / "
        f"max \\|DP_ref\\| against CVODES at rtol = atol = {TOL_REF:g}.",
        "",
        "Models: " + "; ".join(
            f"{name}: {r['description']}, z = {np.array2string(np.array(r['z']), precision=5)}, "
            f"max \\|DP_ref\\| = {r['jacobian_scale']:.3g}; dop853 at {TOL_CHECK:g} differs from the reference by "
            f"{r['check_stride_dop853']:.1e} in P(z) and {r['check_jacobian_dop853']:.1e} (relative) in DP"
            for name, r in results["models"].items()) + ".",
        "",
        f"Continuation: `sm.continue_family(g, \"touchdown_posterior\", direction=-1, step=0.01, max_step=0.05, "
        f"max_points={s['continuation_points']})` of g = `sm.find_gait(m, 1.2, (0.2, 0.26), tol=1e-10, "
        f"rtol=1e-12, atol=1e-12)`, the map at its default rtol = atol = 1e-12; median of "
        f"{s['continuation_repeats']} run(s) / points; total {fmt_time(d['total']['median'])} (dop853), "
        f"{fmt_time(c['total']['median'])} (CVODES); folds at {d['folds']} / {c['folds']}; "
        + (f"the two families differ by {ct['max_z_difference']:.1e} in z and {ct['max_value_difference']:.1e} "
           "in the angle." if ct["same_points"] else "the two families have different points."),
        "",
        f"Basin: `C = sm.studies.minitaur.table_controller({b['speed']})`, `est` from `sm.studies.minitaur.minitaur_estimate(C)` "
        f"(rho = {b['rho_sos']:.4g}; {b['setup_s']:.0f} s, not timed), then "
        f"`basin.sampling_estimate(C, est.S, 8 * est.rho, samples=N, threads={b['threads']})` (tol 1e-4, at most "
        f"300 strides per sample; the map at rtol = atol = 1e-12). Time = the whole call; strides/s = the strides "
        f"it made / time. Main run ({b['integrator']}, seed 0): {run['strides']:,} strides, "
        f"{fmt_counts(run['status'], run['samples'])}; sampled rho / rho_SOS = {run['rho_ratio']:.3g}. "
        f"Common run (seed 1): dop853 {fmt_counts(cd['status'], cd['samples'])}; CVODES "
        f"{fmt_counts(cc['status'], cc['samples'])}; {b['common_disagreements']} samples classified differently."
        + (f" (--quick: {run['samples']:,} samples instead of 10^6.)" if results["quick"] else ""),
        "",
        f"Machine ({m['date']}): {m['cpu']}, {m['cores']} cores ({m['usable_cores']} usable), {m['system']}; "
        f"Python {m['python']}, numpy {m['numpy']}, stridemap {m['stridemap']} ({m['module']}, {m['core_build']}; "
        f"repository at {m['revision']}). GIL-free 2-thread / 1-thread baseline (hashlib): {m['parallel_baseline']:.2f} before, "
        f"{results['after']['parallel_baseline']:.2f} after the run; CPU used by other processes during the run: "
        f"{results['after']['other_load']:.2f} cores on average.",
    ]
    for warning in results["warnings"]:
        notes += ["", warning]
    return "\n".join(lines + notes)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats and samples (about 1 min)")
    ap.add_argument("--json", metavar="FILE", help="also write every sample and setting to FILE")
    ap.add_argument("--basin-samples", type=int, metavar="N",
                    help=f"samples of the basin run (default {FULL.basin_samples:,}; {QUICK.basin_samples:,} with --quick)")
    ap.add_argument("--allow-load", action="store_true",
                    help=f"measure even when the 1-minute load is >= {MAX_LOAD} (the results are then marked)")
    args = ap.parse_args(argv)
    load = require_idle(args.allow_load, "bench_models.py")
    settings = QUICK if args.quick else FULL
    if args.basin_samples is not None:
        if args.basin_samples < 1:
            ap.error("--basin-samples: must be positive")
        settings = Settings(**{**asdict(settings), "basin_samples": args.basin_samples})
    t_start = time.perf_counter()
    other_load = OtherLoad()
    for integrator in INTEGRATORS:   # fail early on a build without one of them
        sm.ReturnMap(sm.models.SLIP(), sm.policies.FixedTouchdown(angle=0.3), integrator=integrator)

    results = dict(quick=args.quick, settings=asdict(settings), machine=machine_info() | load)
    results["models"] = {name: bench_model(name, settings) for name in MODELS}
    results["continuation"] = bench_continuation(settings)
    results["basin"] = bench_basin(settings)
    results["elapsed_s"] = time.perf_counter() - t_start
    results["after"], results["warnings"] = after_run(results["machine"], other_load.cores())

    print(render(results))
    print(f"\n(total {results['elapsed_s']:.0f} s)", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2) + "\n")
        log(f"wrote {args.json}")


if __name__ == "__main__":
    main()
