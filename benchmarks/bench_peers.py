#!/usr/bin/env python3
"""The Scout II bounding stride computed with heyoka, timed beside stridemap.

Everything runs in one process, for the bounding model (``sm.models.Bounding()``,
Table I parameters) with fixed touchdown angles (0.20, 0.26) rad, on the anterior
touchdown section z = (y, th, xd, yd, thd), at the passive fixed point ``Z_STAR`` of
``bench_strides.py``. One stride is anterior stance, flight, posterior stance, flight.

The heyoka stride follows the scipy reference (``tests/reference/scipy_models.py``):

* stance: a ``taylor_adaptive`` integrator of the one-leg stance equations with the toe at
  the origin (the leg is a parameter, s = +1 anterior, -1 posterior) and a terminal event
  at liftoff, l0 - |H - T| = 0 crossed from + to -. The integrators are compiled once and
  reused (``ta.time = 0; ta.state[:] = ...``);
* flight: ballistic, in closed form. The touchdown time solves
  y + s L sin(th) - l0 cos(gamma) = 0 along the parabola to machine precision, with
  steps bounded by the guard's curvature (so that no earlier crossing is skipped) that
  become Newton steps near the root;
* the Jacobian: the order-1 variational equations of the stances (``hy.var_ode_sys``),
  the closed-form flight Jacobian, and at each event the event-time correction
  dx+/dz = Phi dx0/dz + f dt*/dz with dt*/dz = -(grad h . Phi dx0/dz) / (grad h . f),
  chained with the lift and the posterior-touchdown reset into the 5 x 5 DP.

Checks that stop the script when they fail: heyoka's P(z) against scipy DOP853 at
rtol = atol = 1e-13 (to 1e-9), and heyoka's DP against fourth-order central
differences of the scipy map (to 1e-7 of max|DP|, see ``check_against_scipy``).

Measured (medians of ``time.perf_counter`` loops, GC off, after a warm-up):

* heyoka at tol = 1e-10 (stridemap's default rtol = atol) and at its default tol = 2.2e-16:
  compile (JIT) times, one stride, stride + DP, N strides in a Python loop, N strides in
  batch mode (``taylor_adaptive_batch``, SIMD lanes) on one core;
* stridemap, each integrator that ``sm.ReturnMap`` accepts of "dop853", "cvodes",
  "arkode", at its default tolerance and at rtol = atol = 1e-13: ``P(z)``,
  ``P.jacobian(z)``, ``P.batch(Z, threads=1)``;
* the error of every result against a reference computed by heyoka in extended
  precision (80-bit long double, tol = 1.1e-19), cross-checked against heyoka in double
  precision at tol = 2.2e-16 and against stridemap CVODES at rtol = atol = 1e-13.

The two sides do not do the same work. stridemap watches every guard of each phase (the
other leg's touchdown, double stance, liftoff, apex, the falls of both hips and of the
CoM) and would follow any phase sequence; the heyoka stride watches only the liftoff
event in stance and solves only the touchdown it expects in flight, so it assumes the
sequence A, F, P, F (the checks confirm it on Z_STAR with scipy). heyoka's glue (lift,
flights, resets, the Jacobian chain) is Python; stridemap's is C++.

Usage::

    python benchmarks/bench_peers.py [--quick] [--json out.json]

heyoka is an optional benchmark dependency: ``pip install heyoka`` (or the ``bench``
extra). The full run takes about 1-2 minutes, ``--quick`` about 30 s. See
benchmarks/README.md.
"""
import argparse
import inspect
import json
import math
import sys
import time
import types
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

try:
    import heyoka as hy
except ImportError:  # pragma: no cover - benchmark-only dependency
    sys.exit("bench_peers.py needs heyoka: pip install heyoka  (or pip install '.[bench]')")

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_strides import (  # noqa: E402  (also puts stridemap and tests.reference on the path)
    MAX_LOAD,
    TOUCHDOWN,
    Z_STAR,
    OtherLoad,
    batch_states,
    core_build,
    load_banner,
    max_err,
    machine_info,
    parallel_baseline,
    ref,
    require_idle,
    sm,
    summary,
    timed,
    under_load,
    uptime,
)

# -- settings -------------------------------------------------------------------------------
TOL_DEFAULT = 1e-10        #: stridemap's default rtol = atol; heyoka's matched tolerance
TOL_TIGHT = 1e-13          #: stridemap's tight setting
TOL_CHECK = 1e-13          #: rtol = atol of the scipy runs that check heyoka
CHECK_P = 1e-9             #: heyoka P(z) vs scipy, max abs
CHECK_DP = 1e-7            #: heyoka DP vs scipy central differences, max abs / max|DP|
FD_STEP = 1e-5             #: step of the fourth-order central differences of the scipy map
EPS = float(np.finfo(float).eps)
EPS_LD = np.finfo(np.longdouble).eps
INTEGRATORS = ("dop853", "cvodes", "arkode")
PHASE_MAX_TIME = 5.0       #: longest stance or flight, s (as in the scipy reference)


def log(msg):
    print(msg, file=sys.stderr, flush=True)


# -- the heyoka stride ------------------------------------------------------------------------
class HeyokaStrideError(RuntimeError):
    """The heyoka stride did not follow anterior stance, flight, posterior stance, flight."""


_NP_MATH = types.SimpleNamespace(sin=np.sin, cos=np.cos, sqrt=np.sqrt)


def stance_system(p):
    """One-leg stance of the bounding model with the toe at the origin, and the liftoff guard.

    State (x, y, th, xd, yd, thd) with x relative to the toe; ``par[0]`` = s, +1 for the
    anterior leg (hip at C + L (cos th, sin th)), -1 for the posterior one. With
    d = H - T, l = |d|, f = k (l0 - l) / l:  m xdd = f d_x,  m ydd = f d_y - m g,
    J thdd = (H - C) x (f d) = s L f (y cos th - x sin th).
    """
    x, y, th, xd, yd, thd = hy.make_vars("x", "y", "th", "xd", "yd", "thd")
    s = hy.par[0]
    dx = x + s * p.L * hy.cos(th)
    dy = y + s * p.L * hy.sin(th)
    l = hy.sqrt(dx ** 2 + dy ** 2)
    f = p.k * (p.l0 - l) / l
    sys_ = [(x, xd), (y, yd), (th, thd), (xd, f * dx / p.m), (yd, f * dy / p.m - p.g),
            (thd, s * p.L * f * (y * hy.cos(th) - x * hy.sin(th)) / p.J)]
    return sys_, p.l0 - l


def _compile(build, cold):
    """Run ``build()`` and time it: (result, seconds, seconds of a second, cached build).

    With ``cold``, heyoka's in-memory JIT cache is cleared first, so the first time is a
    full compile (with the on-disk cache switched off), and ``build()`` runs a second time
    to time the construction from the in-memory cache. Without it: (result, seconds, None).
    """
    if cold:
        hy.llvm_state.clear_memcache()
    t0 = time.perf_counter()
    out = build()
    t_first = time.perf_counter() - t0
    if not cold:
        return out, t_first, None
    t0 = time.perf_counter()
    out = build()
    return out, t_first, time.perf_counter() - t0


class HeyokaBounding:
    """The bounding return map on the anterior-touchdown section, stances by heyoka.

    ``tol``: heyoka's tolerance (None: its default, the machine epsilon of ``fp_type``).
    ``fp_type``: float or np.longdouble (80-bit extended precision, for the reference).
    ``jacobian``: also build the variational stance integrator (for :meth:`stride_jacobian`).
    ``batch``: also build a ``taylor_adaptive_batch`` stance integrator (for :meth:`batch`).
    ``jit`` holds the construction time of each integrator, s. With ``cold``, heyoka's
    in-memory JIT cache is cleared before each one (switch its disk cache off too for cold
    times) and ``jit_cached`` holds the time of a second construction, from that cache.
    """

    def __init__(self, touchdown=TOUCHDOWN, tol=None, *, params=None, fp_type=float, jacobian=True,
                 batch=False, compact_mode=False, high_accuracy=False, cold=True):
        p = ref.BoundingParams() if params is None else params
        self.p = p
        self.ld = fp_type is not float
        self.fp = np.longdouble if self.ld else float
        self.M = _NP_MATH if self.ld else math
        self.eps = EPS_LD if self.ld else EPS
        self.tol = self.eps if tol is None else self.fp(tol)
        one = self.fp(1)
        gam = tuple(one * g_ for g_ in touchdown)
        self.l0cos = tuple(p.l0 * self.M.cos(g_) for g_ in gam)
        self.l0sin = tuple(p.l0 * self.M.sin(g_) for g_ in gam)
        self.compact_mode, self.high_accuracy = compact_mode, high_accuracy
        self.jit, self.jit_cached = {}, {}
        self._eye = np.eye(6, dtype=self.fp).ravel()
        self._t0 = self.fp(0)
        self._tmax = self.fp(PHASE_MAX_TIME)

        sys_, h = stance_system(p)
        kw = dict(tol=self.tol, compact_mode=compact_mode, high_accuracy=high_accuracy)
        ekw = {}
        if self.ld:
            kw["fp_type"] = ekw["fp_type"] = np.longdouble

        def scalar(system):
            return hy.taylor_adaptive(system, np.zeros(6, dtype=self.fp), pars=np.ones(1, dtype=self.fp),
                                      t_events=[hy.t_event(h, direction=hy.event_direction.negative, **ekw)],
                                      **kw)

        def compile_(name, build):
            ta, self.jit[name], self.jit_cached[name] = _compile(build, cold)
            return ta

        self.ta = compile_("stance", lambda: scalar(sys_))
        self.ta_var = None
        if jacobian:
            vsys = hy.var_ode_sys(sys_, hy.var_args.vars, order=1)
            self.ta_var = compile_("stance_variational", lambda: scalar(vsys))
        self.ta_batch = None
        if batch:
            if self.ld:
                raise ValueError("batch mode is double precision only")
            self.batch_size = hy.recommended_simd_size()

            def batched():
                b = self.batch_size
                return hy.taylor_adaptive_batch(
                    sys_, np.zeros((6, b)), pars=np.ones((1, b)),
                    t_events=[hy.t_event_batch(h, direction=hy.event_direction.negative)], **kw)

            self.ta_batch = compile_("stance_batch", batched)
        self.order = self.ta.order

    def __repr__(self):
        return (f"HeyokaBounding(tol={float(self.tol):.3g}, {'long double' if self.ld else 'double'}, "
                f"order {self.order}, compact_mode={self.compact_mode}, high_accuracy={self.high_accuracy})")

    # -- pieces ---------------------------------------------------------------------------
    def lift(self, z):
        """Seed eq. 13: the anterior toe at the origin, the leg at its rest length."""
        M, L, l0 = self.M, self.p.L, self.p.l0
        X = np.empty(6, dtype=self.fp)
        X[1:] = z
        hy_ = X[1] + L * M.sin(X[2])
        w = M.sqrt(l0 * l0 - hy_ * hy_)
        X[0] = -L * M.cos(X[2]) - w
        return X, hy_, w

    def stance_rhs(self, X, s):
        M, p = self.M, self.p
        x, y, th = X[0], X[1], X[2]
        c, sn = M.cos(th), M.sin(th)
        dx, dy = x + s * p.L * c, y + s * p.L * sn
        l = M.sqrt(dx * dx + dy * dy)
        f = p.k * (p.l0 - l) / l
        F = np.empty(6, dtype=self.fp)
        F[:3] = X[3:]
        F[3] = f * dx / p.m
        F[4] = f * dy / p.m - p.g
        F[5] = s * p.L * f * (y * c - x * sn) / p.J
        return F

    def liftoff_gradient(self, X, s):
        """Gradient of the liftoff guard l0 - |H - T| with respect to the state."""
        M, L = self.M, self.p.L
        x, y, th = X[0], X[1], X[2]
        c, sn = M.cos(th), M.sin(th)
        dx, dy = x + s * L * c, y + s * L * sn
        l = M.sqrt(dx * dx + dy * dy)
        G = np.zeros(6, dtype=self.fp)
        G[0], G[1], G[2] = -dx / l, -dy / l, -s * L * (y * c - x * sn) / l
        return G

    def stance(self, X, s, variational=False):
        """Integrate the stance of leg s from X to liftoff: X at liftoff (and Phi)."""
        ta = self.ta_var if variational else self.ta
        ta.time = self._t0
        ta.pars[0] = s
        st = ta.state
        st[:6] = X
        if variational:
            st[6:] = self._eye
        ta.reset_cooldowns()
        res = ta.propagate_until(self._tmax)
        if int(res[0]) != -1:       # -1 - i: terminal event i
            raise HeyokaStrideError(f"stance of leg {s:+d}: no liftoff ({res[0]})")
        if variational:
            return st[:6].copy(), st[6:].reshape(6, 6).copy()
        return st[:6].copy()

    def touchdown_time(self, X, s, leg):
        """First t > 0 at which G(t) = y + yd t - g t^2/2 + s L sin(th + thd t) - l0 cos(gamma)
        crosses zero from + to -, to machine precision.

        From a point where G > 0, the step dt solves G + G' dt - C dt^2 / 2 = 0 with
        C = g + L thd^2 >= |G''|: G stays positive over the whole step, so no crossing is
        skipped, and near a simple root the step is Newton's.
        """
        M, L, g = self.M, self.p.L, self.p.g
        y, th, yd, thd = X[1], X[2], X[4], X[5]
        c, sL = self.l0cos[leg], s * L
        curv = g + L * thd * thd
        t = self._t0
        G = y + sL * M.sin(th) - c
        if not G > 0:
            raise HeyokaStrideError(f"flight: touchdown guard of leg {s:+d} is not positive at liftoff")
        for _ in range(200):
            dG = yd - g * t + sL * thd * M.cos(th + thd * t)
            root = M.sqrt(dG * dG + 2 * curv * G)
            dt = 2 * G / (root - dG) if dG < 0 else (dG + root) / curv
            t_new = t + dt
            if t_new > self._tmax:
                raise HeyokaStrideError(f"flight: no touchdown of leg {s:+d} within {PHASE_MAX_TIME} s")
            if dt <= self.eps * t_new:
                return t_new
            t = t_new
            G = y + yd * t - 0.5 * g * t * t + sL * M.sin(th + thd * t) - c
            if not G > 0:
                return t
        raise HeyokaStrideError("flight: the touchdown time did not converge")

    def flight(self, X, t):
        Y = X.copy()
        Y[0] += X[3] * t
        Y[1] += X[4] * t - 0.5 * self.p.g * t * t
        Y[2] += X[5] * t
        Y[4] -= self.p.g * t
        return Y

    def posterior_toe(self, X):
        """Posterior touchdown: x relative to the new toe, x = L cos th - l0 sin gamma_p."""
        X[0] = self.p.L * self.M.cos(X[2]) - self.l0sin[1]

    # -- strides --------------------------------------------------------------------------
    def stride(self, z):
        """P(z)."""
        X, _, _ = self.lift(z)
        X = self.stance(X, 1)
        X = self.flight(X, self.touchdown_time(X, -1, 1))
        self.posterior_toe(X)
        X = self.stance(X, -1)
        X = self.flight(X, self.touchdown_time(X, 1, 0))
        return X[1:]

    def stride_jacobian(self, z):
        """(P(z), DP(z)) with the variational equations and the event-time corrections."""
        M, L, g = self.M, self.p.L, self.p.g
        X, hy_, w = self.lift(z)
        D = np.zeros((6, 5), dtype=self.fp)         # dX/dz
        D[1:] = np.eye(5)
        D[0, 0] = hy_ / w
        D[0, 1] = L * M.sin(X[2]) + hy_ * L * M.cos(X[2]) / w
        for s, leg_next in ((1, 1), (-1, 0)):
            X, Phi = self.stance(X, s, variational=True)
            A = Phi @ D
            f, gh = self.stance_rhs(X, s), self.liftoff_gradient(X, s)
            D = A + np.outer(f, -(gh @ A) / (gh @ f))
            s_next = -s
            t = self.touchdown_time(X, s_next, leg_next)
            A = D.copy()
            A[:3] += t * D[3:]                      # flight flow: positions += t * velocities
            X = self.flight(X, t)
            f = np.array([X[3], X[4], X[5], 0, -g, 0], dtype=self.fp)
            gh = np.zeros(6, dtype=self.fp)
            gh[1], gh[2] = 1, s_next * L * M.cos(X[2])
            D = A + np.outer(f, -(gh @ A) / (gh @ f))
            if s == 1:
                self.posterior_toe(X)
                D[0] = -L * M.sin(X[2]) * D[2]
        return X[1:], D[1:]

    def loop(self, Z):
        """P on each row of Z, one stride after the other."""
        return np.array([self.stride(z) for z in Z])

    # -- batch mode -------------------------------------------------------------------------
    def _stance_batch(self, X, s):
        ta, b = self.ta_batch, self.batch_size
        n = len(X)
        out = np.empty_like(X)
        ta.pars[0, :] = s
        zeros = np.zeros(b)
        for i0 in range(0, n, b):
            chunk = X[i0:i0 + b]
            m = len(chunk)
            if m < b:                               # pad the last chunk
                chunk = np.vstack([chunk, np.repeat(chunk[-1:], b - m, axis=0)])
            ta.set_time(zeros)
            ta.state[:] = chunk.T
            ta.reset_cooldowns()
            t_lim = np.full(b, PHASE_MAX_TIME)
            done = np.zeros(b, dtype=bool)
            res = np.empty((6, b))
            while True:
                ta.propagate_until(t_lim)            # stops every lane when one lane's event fires
                for j, r in enumerate(ta.propagate_res):
                    if done[j]:
                        continue
                    code = int(r[0])
                    if code == -1:
                        done[j] = True
                        t_lim[j] = ta.time[j]        # this lane stays where it is from now on
                        res[:, j] = ta.state[:, j]
                    elif r[0] != hy.taylor_outcome.success:
                        raise HeyokaStrideError(f"batch stance of leg {s:+d}: no liftoff ({r[0]})")
                if done.all():
                    break
            out[i0:i0 + m] = res[:, :m].T
        return out

    def _touchdown_times(self, X, s, leg):
        """:meth:`touchdown_time` for every row of X at once (numpy)."""
        L, g = self.p.L, self.p.g
        y, th, yd, thd = X[:, 1], X[:, 2], X[:, 4], X[:, 5]
        c, sL = self.l0cos[leg], s * L
        curv = g + L * thd * thd
        t = np.zeros(len(X))
        G = y + sL * np.sin(th) - c
        if not np.all(G > 0):
            raise HeyokaStrideError(f"flight: touchdown guard of leg {s:+d} is not positive at liftoff")
        active = np.ones(len(X), dtype=bool)
        for _ in range(200):
            dG = yd - g * t + sL * thd * np.cos(th + thd * t)
            root = np.sqrt(dG * dG + 2 * curv * G)
            neg = dG < 0
            dt = np.where(neg, 2 * G / np.where(neg, root - dG, 1.0), (dG + root) / curv)
            t = np.where(active, t + dt, t)
            active &= ~(dt <= EPS * t)
            G = y + yd * t - 0.5 * g * t * t + sL * np.sin(th + thd * t) - c
            active &= G > 0
            if not active.any():
                break
        else:
            raise HeyokaStrideError("flight: the touchdown times did not converge")
        if np.any(t > PHASE_MAX_TIME):
            raise HeyokaStrideError(f"flight: no touchdown of leg {s:+d} within {PHASE_MAX_TIME} s")
        return t

    def _flights(self, X, t):
        g = self.p.g
        Y = X.copy()
        Y[:, 0] += X[:, 3] * t
        Y[:, 1] += X[:, 4] * t - 0.5 * g * t * t
        Y[:, 2] += X[:, 5] * t
        Y[:, 4] -= g * t
        return Y

    def batch(self, Z):
        """P on each row of Z: the stances in heyoka's batch mode (SIMD lanes), phase by phase
        over all rows, the flights vectorised with numpy."""
        L, l0 = self.p.L, self.p.l0
        Z = np.asarray(Z, dtype=float)
        X = np.empty((len(Z), 6))
        X[:, 1:] = Z
        hy_ = Z[:, 0] + L * np.sin(Z[:, 1])
        X[:, 0] = -L * np.cos(Z[:, 1]) - np.sqrt(l0 * l0 - hy_ * hy_)
        X = self._stance_batch(X, 1)
        X = self._flights(X, self._touchdown_times(X, -1, 1))
        X[:, 0] = L * np.cos(X[:, 2]) - self.l0sin[1]
        X = self._stance_batch(X, -1)
        X = self._flights(X, self._touchdown_times(X, 1, 0))
        return X[:, 1:]


# -- checks and references ----------------------------------------------------------------------
def scipy_map(z, tol=TOL_CHECK):
    return ref.bounding_return_map(z, *TOUCHDOWN, rtol=tol, atol=tol)


def scipy_jacobian_fd4(z, h=FD_STEP, tol=TOL_CHECK):
    """DP of the scipy map by fourth-order central differences (4 strides per column)."""
    z = np.asarray(z, dtype=float)
    J = np.empty((5, 5))
    for j in range(5):
        e = np.zeros(5)
        e[j] = h
        J[:, j] = (-scipy_map(z + 2 * e, tol) + 8 * scipy_map(z + e, tol)
                   - 8 * scipy_map(z - e, tol) + scipy_map(z - 2 * e, tol)) / (12 * h)
    return J


def check_against_scipy(hb, Z_check):
    """heyoka (double, tol = eps) against the independent scipy implementation; raises
    SystemExit when a check fails.

    * P(z): every state of ``Z_check`` agrees with scipy DOP853 at rtol = atol = 1e-13 to
      CHECK_P = 1e-9, and scipy visits the phases A, F, P, F that the heyoka stride assumes.
    * DP(Z_STAR) against fourth-order central differences of the scipy map, step h = 1e-5,
      20 strides at 1e-13. The estimate's own error is the truncation, about C h^4 = 1e-10
      here (a scan of h from 3e-4 to 1e-6 gives 1e-4, 1e-6, 1e-8 at h = 3e-4, 1e-4,
      3e-5), plus scipy's integration error amplified by 1/h, at most about
      1e-12 * 18/12 / h = 1.5e-7 (measured: 2e-9). CHECK_DP = 1e-7 of max|DP| (8e-6 here)
      is above both; an error in an event-time correction or in the lift or reset
      Jacobians changes entries by O(1).
    """
    out = dict(p_states=len(Z_check))
    errs = []
    for z in Z_check:
        zs, info = ref.bounding_return_map(z, *TOUCHDOWN, rtol=TOL_CHECK, atol=TOL_CHECK, return_info=True)
        if info["phases"] != ["A", "F", "P", "F"]:
            sys.exit(f"CHECK FAILED: scipy visits the phases {info['phases']} from {z}, not A, F, P, F")
        errs.append(max_err(hb.stride(z), zs))
    out["p_vs_scipy"] = max(errs)
    if not out["p_vs_scipy"] <= CHECK_P:
        sys.exit(f"CHECK FAILED: heyoka P(z) differs from scipy (rtol = atol = {TOL_CHECK:g}) by "
                 f"{out['p_vs_scipy']:.3e} > {CHECK_P:g}")
    _, D = hb.stride_jacobian(Z_STAR)
    Dfd = scipy_jacobian_fd4(Z_STAR)
    out["dp_vs_scipy_fd"] = max_err(D, Dfd)
    out["dp_vs_scipy_fd_normalised"] = out["dp_vs_scipy_fd"] / float(np.max(np.abs(Dfd)))
    if not out["dp_vs_scipy_fd_normalised"] <= CHECK_DP:
        sys.exit(f"CHECK FAILED: heyoka DP differs from scipy central differences by "
                 f"{out['dp_vs_scipy_fd']:.3e} = {out['dp_vs_scipy_fd_normalised']:.3e} of max|DP| > {CHECK_DP:g}")
    return out


def make_reference():
    """heyoka in 80-bit extended precision, tol = its epsilon (1.1e-19), compact mode and
    high accuracy: the reference P, DP of every benchmarked result."""
    return HeyokaBounding(tol=None, fp_type=np.longdouble, jacobian=True, compact_mode=True,
                          high_accuracy=True, cold=False)


def references(model, policy, Z_batch, hb_eps):
    """Reference results (extended precision) and their cross-checks."""
    log("reference (heyoka, long double) ...")
    R = make_reference()
    z_ref, D_ref = R.stride_jacobian(Z_STAR)
    z_ref, D_ref = z_ref.astype(float), D_ref.astype(float)
    z_ref_plain = R.stride(Z_STAR).astype(float)
    Z_ref = np.array([R.stride(z) for z in Z_batch]).astype(float)
    out = dict(z1=z_ref, jacobian=D_ref, batch=Z_ref, jacobian_scale=float(np.max(np.abs(D_ref))),
               reference=repr(R), reference_jit=R.jit)
    out["check_stride_vs_stride_jacobian"] = max_err(z_ref_plain, z_ref)
    # heyoka double at tol = eps
    z_d, D_d = hb_eps.stride_jacobian(Z_STAR)
    out["check_heyoka_double"] = dict(stride=max_err(z_d, z_ref), jacobian=max_err(D_d, D_ref),
                                      batch=max_err(hb_eps.loop(Z_batch), Z_ref))
    # stridemap CVODES at 1e-13
    log("stridemap CVODES at 1e-13 (cross-check of the reference) ...")
    P = sm.ReturnMap(model, policy, integrator="cvodes", rtol=TOL_TIGHT, atol=TOL_TIGHT)
    z_c, D_c = P.jacobian(Z_STAR)
    Z_c, status = P.batch(Z_batch, threads=0)
    if np.any(status != 0):
        raise RuntimeError(f"CVODES 1e-13 batch: {np.count_nonzero(status)} strides failed")
    out["check_cvodes_1e-13"] = dict(stride=max_err(z_c, z_ref), jacobian=max_err(D_c, D_ref),
                                     batch=max_err(Z_c, Z_ref))
    out["check_scipy_1e-13"] = dict(stride=max_err(scipy_map(Z_STAR), z_ref))
    if not out["check_scipy_1e-13"]["stride"] <= CHECK_P:
        sys.exit(f"CHECK FAILED: the reference differs from scipy by {out['check_scipy_1e-13']['stride']:.3e}")
    return out


# -- measurements ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class Settings:
    repeats: int               #: repeats of every timing loop (median reported)
    hy_stride_iters: int       #: heyoka strides per repeat
    hy_jacobian_iters: int
    cpp_stride_iters: int      #: stridemap strides per repeat
    cpp_jacobian_iters: int
    batch_n: int               #: states of the N-stride runs
    check_states: int          #: states checked against scipy (Z_STAR and the first batch states)


FULL = Settings(repeats=7, hy_stride_iters=500, hy_jacobian_iters=100, cpp_stride_iters=300,
                cpp_jacobian_iters=60, batch_n=2000, check_states=4)
QUICK = Settings(repeats=5, hy_stride_iters=100, hy_jacobian_iters=20, cpp_stride_iters=60,
                 cpp_jacobian_iters=15, batch_n=400, check_states=2)


def rate(stats, n):
    """Strides per second from per-call times of calls that do n strides each."""
    return summary([n / t for t in stats["samples"]], n)


def errors(z1, J, Zb, refs):
    e = dict(stride_error=max_err(z1, refs["z1"]))
    if J is not None:
        e["jacobian_error"] = max_err(J, refs["jacobian"])
        e["jacobian_error_normalised"] = e["jacobian_error"] / refs["jacobian_scale"]
    if Zb is not None:
        e["batch_error"] = max_err(Zb, refs["batch"])
    return e


def bench_heyoka(hb, s, Z_batch, refs):
    log(f"heyoka {hb!r} ...")
    r = dict(label=f"heyoka, tol = {float(hb.tol):.3g}", tol=float(hb.tol), order=hb.order, jit=dict(hb.jit),
             jit_cached=dict(hb.jit_cached))
    r["stride"], z1 = timed(lambda: hb.stride(Z_STAR), s.hy_stride_iters, s.repeats)
    r["jacobian"], (_, J) = timed(lambda: hb.stride_jacobian(Z_STAR), s.hy_jacobian_iters, s.repeats)
    n = len(Z_batch)
    stats, Zl = timed(lambda: hb.loop(Z_batch), 1, s.repeats)
    r["loop"] = rate(stats, n)
    stats, Zb = timed(lambda: hb.batch(Z_batch), 1, s.repeats)
    r["batch_mode"] = rate(stats, n)
    r["batch_size"] = hb.batch_size
    r.update(errors(z1, J, Zl, refs))
    r["batch_mode_error"] = max_err(Zb, refs["batch"])
    r["batch_mode_vs_loop"] = max_err(Zb, Zl)
    # where the stride's time goes: the two stance integrations alone (C++), the rest is Python
    X0 = hb.lift(Z_STAR)[0]
    X1 = hb.stance(X0, 1)
    X2 = hb.flight(X1, hb.touchdown_time(X1, -1, 1))
    hb.posterior_toe(X2)
    r["stances_only"], _ = timed(lambda: (hb.stance(X0, 1), hb.stance(X2, -1)), s.hy_stride_iters, s.repeats)
    return r


def stridemap_defaults():
    sig = inspect.signature(sm.ReturnMap.__init__).parameters
    return sig["rtol"].default, sig["atol"].default


def bench_stridemap(name, tol, model, policy, s, Z_batch, refs):
    """stridemap with integrator ``name``; tol None: the constructor's defaults.
    Returns None when the integrator does not exist (ValueError)."""
    kw = {} if tol is None else dict(rtol=tol, atol=tol)
    try:
        P = sm.ReturnMap(model, policy, integrator=name, **kw)
    except ValueError as exc:
        log(f"stridemap {name}: skipped ({exc})")
        return None
    rtol, atol = stridemap_defaults() if tol is None else (tol, tol)
    setting = "default" if tol is None else "tight"

    def g(v):
        return f"{v:g}" if isinstance(v, (int, float)) else repr(v)

    desc = f"rtol = atol = {g(rtol)}" if rtol == atol else f"rtol = {g(rtol)}, atol = {g(atol)}"
    log(f"stridemap {name}, {setting} ({desc}) ...")
    r = dict(label=f"stridemap {name}, {setting} {desc}", integrator=name, setting=setting, rtol=rtol, atol=atol)
    r["stride"], z1 = timed(lambda: P(Z_STAR), s.cpp_stride_iters, s.repeats)
    r["jacobian"], (_, J) = timed(lambda: P.jacobian(Z_STAR), s.cpp_jacobian_iters, s.repeats)
    P.batch(Z_batch[:10], threads=1)
    n = len(Z_batch)
    stats, (Zb, status) = timed(lambda: P.batch(Z_batch, threads=1), 1, s.repeats)
    if np.any(status != 0):
        raise RuntimeError(f"stridemap {name}: {np.count_nonzero(status)} strides of the batch failed")
    r["loop"] = rate(stats, n)
    r.update(errors(z1, J, Zb, refs))
    return r


# -- report -------------------------------------------------------------------------------------
def fmt_t(x):
    if x < 1e-3:
        return f"{1e6 * x:.3g} µs"
    return f"{1e3 * x:.3g} ms" if x < 1 else f"{x:.3g} s"


def fmt_rate(x):
    return f"{x:,.0f} /s"


def ratios(r, heyoka_results):
    """stridemap time / heyoka time, for one stridemap result."""
    h = heyoka_results[0] if r["setting"] == "default" else heyoka_results[-1]
    parts = [r["stride"]["median"] / h["stride"]["median"], r["jacobian"]["median"] / h["jacobian"]["median"],
             h["loop"]["median"] / r["loop"]["median"], h["batch_mode"]["median"] / r["loop"]["median"]]
    return f"{r['integrator']} {r['setting']} " + " / ".join(f"{x:.3g}×" for x in parts)


def render(res):
    refs, m = res["references"], res["machine"]
    n = res["settings"]["batch_n"]
    head = ("backend, setting", "compile (JIT)", "stride P(z)", "stride + DP",
            f"{n} strides, 1 core", "batch mode, 1 core",
            "error P(z)", "error DP (max abs / rel. to max\\|DP\\|)", f"error, {n} strides")
    lines = [load_banner(m, res["after"]), ""]
    lines += ["| " + " | ".join(head) + " |", "|" + "|".join([":---"] + ["---:"] * (len(head) - 1)) + "|"]
    for r in res["heyoka"]:
        jit = r["jit"]
        lines.append("| " + " | ".join([
            r["label"] + f" (order {r['order']})",
            f"{fmt_t(jit['stance'])} + {fmt_t(jit['stance_variational'])} (var.) + {fmt_t(jit['stance_batch'])} (batch)",
            fmt_t(r["stride"]["median"]), fmt_t(r["jacobian"]["median"]),
            fmt_rate(r["loop"]["median"]) + " (Python loop)",
            fmt_rate(r["batch_mode"]["median"]) + f" ({r['batch_size']} lanes)",
            f"{r['stride_error']:.1e}", f"{r['jacobian_error']:.1e} / {r['jacobian_error_normalised']:.1e}",
            f"{r['batch_error']:.1e} / {r['batch_mode_error']:.1e}"]) + " |")
    for r in res["stridemap"]:
        lines.append("| " + " | ".join([
            r["label"], "— (C++, ahead of time)",
            fmt_t(r["stride"]["median"]), fmt_t(r["jacobian"]["median"]),
            fmt_rate(r["loop"]["median"]) + " (`P.batch`, threads=1)", "—",
            f"{r['stride_error']:.1e}", f"{r['jacobian_error']:.1e} / {r['jacobian_error_normalised']:.1e}",
            f"{r['batch_error']:.1e}"]) + " |")

    ck, ch, cc = res["checks"], refs["check_heyoka_double"], refs["check_cvodes_1e-13"]
    h_eps = next(r for r in res["heyoka"] if r["tol"] == EPS)
    libs = ", ".join(f"{k} {v}" for k, v in m["libraries"].items()) or "unknown"
    skipped = ", ".join(res["skipped"]) or "none"
    notes = [
        "",
        f"Bounding model (Scout II), touchdown angles {TOUCHDOWN}, z* = Z_STAR of bench_strides.py; "
        f"medians of {res['settings']['repeats']} repeats{' (--quick)' if res['quick'] else ''}, GC off, "
        f"after a warm-up. N-stride runs: {n} states z* + 1e-3 N(0, 1) on (θ, ẋ, ẏ, θ̇), y on the section "
        f"(seed 0). heyoka: the stances are `taylor_adaptive` integrators (compact_mode off), the flights "
        f"and the Jacobian chain are Python. Batch mode: `taylor_adaptive_batch` with "
        f"{h_eps['batch_size']} SIMD lanes, flights vectorised with numpy; its error column is "
        f"loop / batch mode. stridemap integrators not available: {skipped}.",
        "",
        "Compile (JIT): construction of the heyoka stance integrators (plain, variational, batch) with the "
        "in-memory JIT cache cleared and the on-disk cache off, i.e. a cold compile. A second construction "
        "of the same integrators, served by heyoka's in-memory cache, takes "
        + "; ".join(f"{' + '.join(fmt_t(v) for v in r['jit_cached'].values())} at tol = {r['tol']:.3g}"
                    for r in res["heyoka"]) + ".",
        "",
        "Where heyoka's stride time goes: the two stance integrations alone take "
        + ", ".join(f"{fmt_t(r['stances_only']['median'])} of {fmt_t(r['stride']['median'])} (tol = {r['tol']:.3g})"
                    for r in res["heyoka"])
        + "; the rest is the Python lift, flights and resets.",
        "",
        "Time ratios stridemap / heyoka (default settings against heyoka at tol = 1e-10, tight ones against "
        "heyoka at 2.2e-16; stride, stride + DP, N strides against heyoka's loop and batch mode): "
        + "; ".join(ratios(r, res["heyoka"]) for r in res["stridemap"]) + ".",
        "",
        "Different work: stridemap watches every guard of each phase (the other leg's touchdown, double "
        "stance, liftoff, apex, the falls of both hips and of the CoM) and would follow any phase sequence; "
        "the heyoka stride watches only the liftoff in stance and solves only the touchdown it expects in "
        "flight (sequence A, F, P, F assumed).",
        "",
        f"Reference: {refs['reference']} (80-bit long double): z_ref = P(z*), DP_ref (max\\|DP_ref\\| = "
        f"{refs['jacobian_scale']:.3g}), ref_i = P(z_i). It differs from heyoka in double precision at "
        f"tol = 2.2e-16 by {ch['stride']:.1e} in P(z*), {ch['jacobian']:.1e} in DP and {ch['batch']:.1e} over "
        f"the {n} strides; from stridemap CVODES at rtol = atol = 1e-13 by {cc['stride']:.1e}, "
        f"{cc['jacobian']:.1e} and {cc['batch']:.1e}; from scipy DOP853 at 1e-13 by "
        f"{refs['check_scipy_1e-13']['stride']:.1e} in P(z*).",
        "",
        f"Checks of the heyoka stride (tol = 2.2e-16; the script stops if one fails): P(z) on "
        f"{ck['p_states']} states vs scipy DOP853 at rtol = atol = {TOL_CHECK:g}: {ck['p_vs_scipy']:.1e} "
        f"(limit {CHECK_P:g}); DP(z*) vs fourth-order central differences of the scipy map "
        f"(h = {FD_STEP:g}): {ck['dp_vs_scipy_fd']:.1e} = {ck['dp_vs_scipy_fd_normalised']:.1e} of max\\|DP\\| "
        f"(limit {CHECK_DP:g}).",
        "",
        f"Machine ({m['date']}): {m['cpu']}, {m['cores']} cores ({m['usable_cores']} usable), {m['system']}; "
        f"Python {m['python']}, numpy {m['numpy']}, scipy {m['scipy']}, heyoka {m['heyoka']} "
        f"(SIMD width {m['simd']} doubles), stridemap {m['stridemap']} ({m['revision']}; {m['core_build']}); "
        f"{libs}. GIL-free 2-thread / 1-thread baseline (hashlib): {m['parallel_baseline']:.2f} before, "
        f"{res['after']['parallel_baseline']:.2f} after the run; CPU used by other processes during the run: "
        f"{res['after']['other_load']:.2f} cores on average.",
    ]
    for w in res["warnings"]:
        notes += ["", w]
    return "\n".join(lines + notes)


def after_run(machine, other_load):
    after = dict(other_load=other_load, parallel_baseline=parallel_baseline(), core_build=core_build())
    after["uptime_end"], after["load_end"] = uptime()
    warnings = []
    if under_load(machine, after):
        warnings.append("WARNING: " + load_banner(machine, after))
    baselines = (machine["parallel_baseline"], after["parallel_baseline"])
    if min(baselines) < 1.6 or not other_load < 0.1:
        warnings.append(f"WARNING: the machine was busy (other processes used {other_load:.2f} cores on average "
                        f"during the run; hashlib 2-thread baseline {baselines[0]:.2f} before, "
                        f"{baselines[1]:.2f} after): times are pessimistic and noisy.")
    if after["core_build"] != machine["core_build"]:
        warnings.append(f"WARNING: the compiled stridemap module was replaced during the run (now "
                        f"{after['core_build']}); this process kept the one it had loaded.")
    return after, warnings


def _json_default(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, np.generic):
        return o.item()
    raise TypeError(type(o).__name__)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer iterations, repeats and states (about 30 s)")
    ap.add_argument("--json", metavar="FILE", help="also write every sample, setting and check to FILE")
    ap.add_argument("--allow-load", action="store_true",
                    help=f"measure even when the 1-minute load is >= {MAX_LOAD} (the results are then marked)")
    args = ap.parse_args(argv)
    load = require_idle(args.allow_load, "bench_peers.py")
    s = QUICK if args.quick else FULL
    t_start = time.perf_counter()
    other_load = OtherLoad()
    hy.llvm_state.set_diskcache_enabled(False)     # cold compile times, nothing written to disk

    model = sm.models.Bounding()
    policy = sm.policies.FixedTouchdown(anterior=TOUCHDOWN[0], posterior=TOUCHDOWN[1])
    p = ref.BoundingParams()
    if not np.allclose(model.parameter_values, [p.m, p.J, p.L, p.l0, p.k, p.g], rtol=0, atol=0):
        sys.exit("the scipy reference and sm.models.Bounding() have different parameters")
    Z_batch = batch_states(s.batch_n, model)

    machine = machine_info() | load
    machine.update(heyoka=hy.__version__, simd=hy.recommended_simd_size())
    res = dict(quick=args.quick, settings=asdict(s), machine=machine)

    log("compiling heyoka (tol = 1e-10 and 2.2e-16) ...")
    hbs = [HeyokaBounding(tol=TOL_DEFAULT, batch=True), HeyokaBounding(tol=None, batch=True)]

    log("checks against scipy ...")
    res["checks"] = check_against_scipy(hbs[1], [Z_STAR, *Z_batch[:s.check_states - 1]])
    refs = references(model, policy, Z_batch, hbs[1])

    res["heyoka"] = []
    for hb in hbs:
        r = bench_heyoka(hb, s, Z_batch, refs)
        res["heyoka"].append(r)
    res["stridemap"], res["skipped"], res["warnings"] = [], [], []
    for name in INTEGRATORS:
        for tol in (None, TOL_TIGHT):
            try:
                r = bench_stridemap(name, tol, model, policy, s, Z_batch, refs)
            except Exception as exc:        # a backend that fails here must not hide the others
                log(f"stridemap {name} failed: {exc!r}")
                res["warnings"].append(f"WARNING: stridemap {name} ({'default' if tol is None else 'tight'}) "
                                       f"failed: {exc!r}")
                continue
            if r is None:
                res["skipped"].append(name)
                break
            res["stridemap"].append(r)
    res["references"] = {k: v for k, v in refs.items() if not isinstance(v, np.ndarray)}
    res["references"].update(z1=refs["z1"], jacobian=refs["jacobian"])
    res["elapsed_s"] = time.perf_counter() - t_start
    res["after"], warnings = after_run(machine, other_load.cores())
    res["warnings"] += warnings

    print(render(res))
    print(f"\n(total {res['elapsed_s']:.0f} s)", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=2, default=_json_default) + "\n")
        log(f"wrote {args.json}")


if __name__ == "__main__":
    main()
