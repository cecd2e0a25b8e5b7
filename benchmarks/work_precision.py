#!/usr/bin/env python3
"""Work-precision diagram of the Scout II bounding stride: stridemap, heyoka and scipy.

The problem is that of ``bench_peers.py`` (``sm.models.Bounding()``, touchdown angles
(0.20, 0.26), anterior-touchdown section, z = Z_STAR). Each backend is swept over its
tolerance:

* stridemap, every integrator that ``sm.ReturnMap`` accepts of "dop853", "cvodes",
  "arkode": rtol = atol from 1e-6 to 1e-13;
* heyoka (the stride of ``bench_peers.py``: Taylor stances, closed-form flights): tol from
  1e-6 to 2.2e-16 (its default);
* scipy (``tests/reference/scipy_models.py``, ``solve_ivp`` DOP853): rtol = atol from 1e-6
  to 1e-13; its DP by central differences (11 strides) with the step h = 3e-7 of
  ``bench_strides.py`` at every tolerance. A scan of h from 1e-8 to 3e-5 puts the error
  minimum at h = 3e-7 for every rtol from 1e-10 to 1e-13 (the noise of the map's
  differences is then its rounding, not its tolerance). At 1e-6 and 1e-8 the error is
  that of the numerical map itself (3e-7 to 6e-7 for any h up to 3e-6), and the best h
  (1e-5) lowers it by less than 2x.

Left panel: one stride P(z). x = max |P(z) - z_ref|, y = time per stride. Right panel: the
stride with its Jacobian. x = max |DP - DP_ref| / max |DP_ref| (the largest absolute
error of an entry, relative to the largest entry: entries near zero make entrywise
relative errors meaningless), y = time per stride + DP. The reference is heyoka in
80-bit extended precision (tol = 1.1e-19, ``bench_peers.make_reference``). Times are medians
of repeated ``time.perf_counter`` loops, GC off, after a warm-up call.

Usage::

    python benchmarks/work_precision.py [--quick] [--json out.json] [--png out.png]

Saves benchmarks/work_precision.png and prints the data as a Markdown table. The full run
takes about 1-2 minutes, ``--quick`` about 10-30 s. heyoka's compiles (up to 7 s for
the variational integrator at tol = 2.2e-16) dominate a first run; heyoka keeps compiled
code in its on-disk cache (its default, left on here), so later runs compile faster.
"""
import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_peers as bp  # noqa: E402  (imports heyoka, stridemap and the scipy reference)
from bench_peers import EPS, TOUCHDOWN, Z_STAR, HeyokaBounding, sm  # noqa: E402
from bench_strides import OtherLoad, ScipyMap, load_banner, machine_info, require_idle, timed, uptime  # noqa: E402

HERE = Path(__file__).resolve().parent
FULL = dict(cpp=[1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12, 1e-13],
            heyoka=[1e-6, 1e-8, 1e-10, 1e-12, 1e-14, EPS],
            scipy=[1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12, 1e-13],
            repeats=7, scipy_repeats=3, budget=0.1)
QUICK = dict(cpp=[1e-6, 1e-8, 1e-10, 1e-12, 1e-13], heyoka=[1e-6, 1e-10, EPS],
             scipy=[1e-6, 1e-9, 1e-12], repeats=3, scipy_repeats=1, budget=0.02)
FD_STEP = 3e-7            #: central-difference step of the scipy DP (as in bench_strides.py)
ERR_FLOOR = 1e-17          #: errors below this are drawn at this value (log axes)


def log(msg):
    print(msg, file=sys.stderr, flush=True)


def time_per_call(fn, repeats, budget):
    """Median seconds per call of fn: the loop length is set so that a repeat takes about
    ``budget`` seconds (at least one call). Returns (seconds, last result)."""
    t0 = time.perf_counter()
    out = fn()                                  # warm-up, and a first estimate
    once = time.perf_counter() - t0
    iters = max(1, int(budget / max(once, 1e-9)))
    stats, out = timed(fn, iters, repeats, warmup=0)
    return stats["median"], out


def errors(z1, J, refs):
    e_p = bp.max_err(z1, refs["z1"])
    e_j = None if J is None else bp.max_err(J, refs["jacobian"]) / refs["jacobian_scale"]
    return e_p, e_j


def sweep_stridemap(name, tols, model, policy, cfg, refs):
    points = []
    for tol in tols:
        try:
            P = sm.ReturnMap(model, policy, integrator=name, rtol=tol, atol=tol)
        except ValueError as exc:
            log(f"stridemap {name}: skipped ({exc})")
            return None
        try:
            t_p, z1 = time_per_call(lambda: P(Z_STAR), cfg["repeats"], cfg["budget"])
            t_j, (_, J) = time_per_call(lambda: P.jacobian(Z_STAR), cfg["repeats"], cfg["budget"])
        except Exception as exc:                # a stride that fails at a loose tolerance
            log(f"stridemap {name} at {tol:g}: failed ({exc})")
            continue
        points.append(dict(tol=tol, stride_time=t_p, jacobian_time=t_j, **dict(zip(
            ("stride_error", "jacobian_error"), errors(z1, J, refs)))))
    return points


def sweep_heyoka(tols, cfg, refs):
    points = []
    for tol in tols:
        log(f"heyoka tol = {tol:.3g} (compiling) ...")
        hb = HeyokaBounding(tol=tol, jacobian=True, cold=False)
        t_p, z1 = time_per_call(lambda: hb.stride(Z_STAR), cfg["repeats"], cfg["budget"])
        t_j, (_, J) = time_per_call(lambda: hb.stride_jacobian(Z_STAR), cfg["repeats"], cfg["budget"])
        points.append(dict(tol=tol, order=hb.order, stride_time=t_p, jacobian_time=t_j, jit=hb.jit, **dict(zip(
            ("stride_error", "jacobian_error"), errors(z1, J, refs)))))
    return points


def sweep_scipy(tols, cfg, refs):
    points = []
    for tol in tols:
        log(f"scipy tol = {tol:g} ...")
        P = ScipyMap(tol)
        h = FD_STEP
        t_p, z1 = time_per_call(lambda: P(Z_STAR), cfg["scipy_repeats"], 0.0)
        t_j, (_, J) = time_per_call(lambda: P.jacobian(Z_STAR, h=h), cfg["scipy_repeats"], 0.0)
        points.append(dict(tol=tol, fd_step=h, stride_time=t_p, jacobian_time=t_j, **dict(zip(
            ("stride_error", "jacobian_error"), errors(z1, J, refs)))))
    return points


def plot(curves, path, note):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(13, 5.4), constrained_layout=True)
    styles = {"stridemap dop853": ("C0", "o"), "stridemap cvodes": ("C1", "s"), "stridemap arkode": ("C2", "^"),
              "heyoka": ("C3", "D"), "scipy DOP853": ("C7", "v")}
    panels = (("stride_error", "stride_time", "stride P(z)", "error  max |P(z) − z_ref|", "time per stride (s)"),
              ("jacobian_error", "jacobian_time", "stride + Jacobian DP",
               "error  max |DP − DP_ref| / max |DP_ref|", "time per stride + DP (s)"))
    for ax, (ek, tk, title, xl, yl) in zip(axes, panels):
        for name, pts in curves.items():
            if not pts:
                continue
            color, marker = styles.get(name, ("k", "x"))
            label = name + (" (central differences)" if name.startswith("scipy") and ek == "jacobian_error" else "")
            x = [max(p[ek], ERR_FLOOR) for p in pts]
            y = [p[tk] for p in pts]
            ax.plot(x, y, marker=marker, color=color, label=label, lw=1.5, ms=5)
            for i in (0, len(pts) - 1):
                ax.annotate(f"{pts[i]['tol']:.0e}", (x[i], y[i]), textcoords="offset points", xytext=(4, 4),
                            fontsize=7, color=color)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.invert_xaxis()
        ax.set_xlabel(xl + "   (← less accurate, more accurate →)")
        ax.set_ylabel(yl)
        ax.set_title(title)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("Work–precision, Scout II bounding stride at the passive fixed point (labels: tolerance)",
                 fontsize=11)
    fig.text(0.5, -0.01, note, ha="center", va="top", fontsize=7, wrap=True)
    fig.savefig(path, dpi=130, bbox_inches="tight")
    plt.close(fig)


def render(curves):
    head = ("backend", "tolerance", "time / stride", "error P(z)", "time / stride + DP", "error DP (rel. to max\\|DP\\|)")
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join([":---", "---:", "---:", "---:", "---:", "---:"]) + "|"]
    for name, pts in curves.items():
        for p in pts or []:
            lines.append(f"| {name} | {p['tol']:.3g} | {bp.fmt_t(p['stride_time'])} | {p['stride_error']:.1e} | "
                         f"{bp.fmt_t(p['jacobian_time'])} | {p['jacobian_error']:.1e} |")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer tolerances and repeats (under 1 min)")
    ap.add_argument("--json", metavar="FILE", help="also write the data to FILE")
    ap.add_argument("--png", metavar="FILE", default=str(HERE / "work_precision.png"),
                    help="where to save the diagram (default: benchmarks/work_precision.png)")
    ap.add_argument("--allow-load", action="store_true",
                    help="measure even when the 1-minute load is >= 0.5 (the diagram is then marked)")
    args = ap.parse_args(argv)
    start = require_idle(args.allow_load, "work_precision.py")
    other_load = OtherLoad()
    cfg = QUICK if args.quick else FULL
    t_start = time.perf_counter()
    model = sm.models.Bounding()
    policy = sm.policies.FixedTouchdown(anterior=TOUCHDOWN[0], posterior=TOUCHDOWN[1])

    log("reference (heyoka, long double) ...")
    R = bp.make_reference()
    z_ref, D_ref = R.stride_jacobian(Z_STAR)
    refs = dict(z1=z_ref.astype(float), jacobian=D_ref.astype(float))
    refs["jacobian_scale"] = float(np.max(np.abs(refs["jacobian"])))
    check = sm.ReturnMap(model, policy, integrator="cvodes", rtol=1e-13, atol=1e-13).jacobian(Z_STAR)
    refs["check_cvodes_1e-13"] = dict(stride=bp.max_err(check[0], refs["z1"]),
                                      jacobian=bp.max_err(check[1], refs["jacobian"]) / refs["jacobian_scale"])

    curves = {}
    for name in bp.INTEGRATORS:
        log(f"stridemap {name} ...")
        pts = sweep_stridemap(name, cfg["cpp"], model, policy, cfg, refs)
        if pts is not None:
            curves[f"stridemap {name}"] = pts
    curves["heyoka"] = sweep_heyoka(cfg["heyoka"], cfg, refs)
    curves["scipy DOP853"] = sweep_scipy(cfg["scipy"], cfg, refs)

    m = machine_info()
    m.update(heyoka=bp.hy.__version__, **start)
    after = dict(other_load=other_load.cores())
    after["uptime_end"], after["load_end"] = uptime()
    banner = load_banner(m, after)
    c = refs["check_cvodes_1e-13"]
    note = (f"Reference: heyoka in 80-bit long double, tol = 1.1e-19 (differs from stridemap CVODES at 1e-13 by "
            f"{c['stride']:.1e} in P, {c['jacobian']:.1e} relative in DP). Errors below {ERR_FLOOR:g} are drawn at "
            f"{ERR_FLOOR:g}. stridemap: rtol = atol; heyoka: tol (Taylor stances, closed-form flights, Python glue); "
            f"scipy: solve_ivp DOP853, rtol = atol, DP by central differences. heyoka watches only the events of "
            f"the expected phase sequence, stridemap and scipy every guard. {m['cpu']}, {m['cores']} cores, "
            f"{m['date']}{', --quick' if args.quick else ''}. {banner}.")
    plot(curves, args.png, note)
    log(f"saved {args.png}")

    print(render(curves))
    print()
    print(note)
    print(f"\nMachine: {m['cpu']}, {m['cores']} cores, {m['system']}; Python {m['python']}, numpy {m['numpy']}, "
          f"scipy {m['scipy']}, heyoka {m['heyoka']}, stridemap {m['stridemap']} ({m['revision']}; {m['core_build']}).")
    elapsed = time.perf_counter() - t_start
    print(f"\n(total {elapsed:.0f} s)", flush=True)
    if args.json:
        out = dict(quick=args.quick, settings=cfg, curves=curves, references=refs, machine=m, after=after,
                   elapsed_s=elapsed)
        Path(args.json).write_text(json.dumps(out, indent=2, default=bp._json_default) + "\n")
        log(f"wrote {args.json}")


if __name__ == "__main__":
    main()
