#pragma once
/// @file
/// Safeguarded scalar root search used for phases with a closed-form flow.
#include <algorithm>
#include <cmath>
#include <limits>

#include "stridemap/core/errors.hpp"

namespace stridemap {

/// Finds the first time t in (t_a, t_b] at which F(t) <= 0, given F(t_a) > 0 and a
/// bound |F''| <= curvature on [t_a, t_b]. Returns +infinity when there is none.
///
/// Conservative stepping: from t with F > 0 and slope F', the parabola
/// F + F' s - curvature s^2 / 2 is a lower bound of F, so no zero of F lies before
/// its first positive root s*; the search steps by s* (which never jumps over a
/// zero, and near a transversal zero behaves like Newton's method from below) and
/// polishes the bracket it finds by Newton's method safeguarded by bisection to
/// @p t_tol. @p fn(t, F, dF) evaluates F and F'; @p F_a and @p dF_a, when given
/// (not NaN), are F(t_a) and F'(t_a) already evaluated by the caller.
template <class Fn>
double first_zero(Fn&& fn, double t_a, double t_b, double curvature, double t_tol = 1e-14,
                  int max_iter = 400, double F_a = std::numeric_limits<double>::quiet_NaN(),
                  double dF_a = std::numeric_limits<double>::quiet_NaN()) {
  const double inf = std::numeric_limits<double>::infinity();
  double t = t_a, F = F_a, dF = dF_a;
  if (std::isnan(F) || std::isnan(dF)) fn(t, F, dF);
  // Values of F within f_noise of zero are rounding noise of its evaluation.
  const double f_noise = 1e-14 * std::max(1.0, std::abs(F));
  double lo = t, hi = inf, Fhi = 0.0, dFhi = 0.0;
  // Whether F crosses below zero just after a near-zero point t0: probes at
  // growing distances until F leaves the rounding band. Returns true for a
  // crossing (F < -f_noise at tp) and false for a touch (F > f_noise at tp, or F
  // stuck at zero for 1e-6 s); tp, Fp, dFp: the last probe.
  auto past_zero = [&](double t0, double& tp, double& Fp, double& dFp) {
    for (double d = std::max(1e3 * t_tol, 1e-10);; d *= 10.0) {
      tp = std::min(t0 + d, t_b);
      fn(tp, Fp, dFp);
      if (Fp < -f_noise) return true;
      if (Fp > f_noise || d >= 1e-6 || tp >= t_b) return Fp < 0.0 && tp >= t_b;
    }
  };
  for (int it = 0; it < max_iter; ++it) {
    double s;
    const double disc = std::sqrt(dF * dF + 2.0 * curvature * F);
    if (dF < 0.0)
      s = 2.0 * F / (-dF + disc);
    else
      s = curvature > 0.0 ? (dF + disc) / curvature : inf;
    if (t + s >= t_b) {
      // No zero of the lower bound before t_b; check the end point itself.
      double Fb, dFb;
      fn(t_b, Fb, dFb);
      if (Fb > 0.0) return inf;
      hi = t_b;
      Fhi = Fb;
      dFhi = dFb;
      lo = t;
      break;
    }
    const double tn = t + s;
    double Fnew, dFnew;
    fn(tn, Fnew, dFnew);
    if (Fnew <= 0.0 && Fnew > -f_noise) {
      // At rounding level: a crossing only if F goes clearly below zero after
      // tn, else a tangential touch (which does not fire) and the search goes on.
      double tp, Fp, dFp;
      if (!past_zero(tn, tp, Fp, dFp)) {
        if (tp >= t_b) return inf;
        t = tp;
        F = Fp;
        dF = dFp;
        continue;
      }
    }
    if (Fnew <= 0.0) {
      lo = t;
      hi = tn;
      Fhi = Fnew;
      dFhi = dFnew;
      break;
    }
    if (s <= t_tol) {
      // Converged onto a zero from above: a crossing only if F goes clearly below
      // zero after it; otherwise a tangential touch, and the search resumes past it.
      double tp, Fp, dFp;
      if (past_zero(tn, tp, Fp, dFp)) {
        lo = tn;
        hi = tp;
        Fhi = Fp;
        dFhi = dFp;
        break;
      }
      if (tp >= t_b) return inf;
      t = tp;
      F = Fp;
      dF = dFp;
      continue;
    }
    t = tn;
    F = Fnew;
    dF = dFnew;
  }
  if (!std::isfinite(hi))
    throw IntegratorError(StrideStatus::kIntegratorFailure,
                          "closed-form root search did not converge (grazing guard?)", "", t, Vec());
  // Polish in [lo, hi] with F(lo) > 0 >= F(hi); a hi with F(hi) at rounding
  // level is the zero already (Newton from it would go nowhere).
  if (Fhi > -f_noise) return hi;
  double x = hi, Fx = Fhi, dFx = dFhi;
  for (int it = 0; it < 100 && hi - lo > t_tol; ++it) {
    double xn = (dFx != 0.0) ? x - Fx / dFx : 0.5 * (lo + hi);
    if (!(xn > lo && xn < hi)) xn = 0.5 * (lo + hi);
    const double step = std::abs(xn - x);
    fn(xn, Fx, dFx);
    x = xn;
    if (Fx > 0.0)
      lo = xn;
    else
      hi = xn;
    if (Fx <= 0.0 && Fx > -f_noise) break;
    if (step <= t_tol) {
      if (Fx > 0.0) {
        // Newton converged onto the zero from above it (lo = xn, F(lo) > 0), so hi may
        // still be the far end of the bracket (a probe of past_zero, 1e-10 s on): bisect
        // it down to t_tol.
        for (int k = 0; k < 64 && hi - lo > t_tol; ++k) {
          const double mid = 0.5 * (lo + hi);
          if (mid <= lo || mid >= hi) break;
          double Fm, dFm;
          fn(mid, Fm, dFm);
          (Fm > 0.0 ? lo : hi) = mid;
        }
      }
      break;
    }
  }
  return hi;
}

}  // namespace stridemap
