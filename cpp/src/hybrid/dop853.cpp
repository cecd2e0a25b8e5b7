#include "stridemap/hybrid/dop853.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "stridemap/core/errors.hpp"
#include "stridemap/core/multiversion.hpp"
#include "stridemap/hybrid/dop853_tableau.hpp"

namespace stridemap {

namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();
constexpr double kInf = std::numeric_limits<double>::infinity();
/// log(1e-4): the floor of the previous error norm in the PI controller (dop853.f's facold).
constexpr double kLogErrFloor = -9.210340371976182;

/// Compile-time unrolled linear combinations of the stages with the constant
/// coefficients of dop853_tableau.hpp: zero coefficients generate no code, and
/// the loop over the components carries all the terms of one row.
enum Table { kStageRow, kWeights, kError5, kError3, kDenseRow };

/// Coefficient J of row R of a table of dop853_tableau.hpp, as a constant.
template <int T, std::size_t R, std::size_t J>
constexpr double coefficient() {
  if constexpr (T == kStageRow) return dop853::kA[R][J];
  else if constexpr (T == kWeights) return dop853::kB[J];
  else if constexpr (T == kError5) return dop853::kE5[J];
  else if constexpr (T == kError3) return dop853::kE3[J];
  else return dop853::kD[R][J];
}

// The sizes below are `Size n`: either a std::size_t or, for the small state
// sizes of the built-in models, a std::integral_constant, so that the loops over
// the components have a compile-time trip count and are unrolled and vectorised.

template <int T, std::size_t R, std::size_t J, class Size>
__attribute__((always_inline)) inline void add_term(double& acc, const double* K, Size n, std::size_t k) {
  constexpr double c = coefficient<T, R, J>();
  if constexpr (c != 0.0) acc += c * K[J * n + k];
}

/// sum_j c_j K_j[k] over the coefficients j < sizeof...(J) of row R of table T.
template <int T, std::size_t R, class Size, std::size_t... J>
__attribute__((always_inline)) inline double row_sum(const double* K, Size n, std::size_t k, std::index_sequence<J...>) {
  double acc = 0.0;
  (add_term<T, R, J>(acc, K, n, k), ...);
  return acc;
}

/// out = base + h sum_{j < S} kA[S][j] K_j, the state of stage S.
template <std::size_t S, class Size>
__attribute__((always_inline)) inline void stage_state(double* __restrict out, const double* __restrict base, double h,
                        const double* __restrict K, Size n) {
  for (std::size_t k = 0; k < n; ++k)
    out[k] = base[k] + h * row_sum<kStageRow, S>(K, n, k, std::make_index_sequence<S>{});
}

/// The stages 1 .. 11 of a step, each evaluated as soon as its state is formed.
template <class Eval, class Size, std::size_t... S>
__attribute__((always_inline)) inline void all_stages(Eval&& eval, double* ytmp, const double* y, double h, double* K, Size n,
                       std::index_sequence<S...>) {
  ((stage_state<S + 1>(ytmp, y, h, K, n), eval(S + 1, ytmp)), ...);
}

/// The dense-output stages 13 .. 15.
template <class Eval, class Size, std::size_t... S>
__attribute__((always_inline)) inline void dense_stages(Eval&& eval, double* ytmp, const double* y, double h, double* K, Size n,
                         std::index_sequence<S...>) {
  ((stage_state<S + 13>(ytmp, y, h, K, n), eval(S + 13, ytmp)), ...);
}

/// The stages of one step of size h from (t0, y) (stage 0 given), the new
/// solution ynew and the error norm of dop853.f over the first nc components.
template <class Eval, class Size>
__attribute__((always_inline)) inline double attempt(Eval&& eval, double t0, double h, const double* y, double* ynew,
                      double* ytmp, double* K, Size n, std::size_t nc, double rtol, double atol) {
  all_stages([&](std::size_t s, const double* ys) { eval(t0 + dop853::kC[s] * h, ys, K + s * n); },
             ytmp, y, h, K, n, std::make_index_sequence<11>{});
  double err5 = 0.0, err3 = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    ynew[k] = y[k] + h * row_sum<kWeights, 0>(K, n, k, std::make_index_sequence<12>{});
    if (k < nc) {
      const double sk = atol + rtol * std::max(std::abs(y[k]), std::abs(ynew[k]));
      const double e5 = row_sum<kError5, 0>(K, n, k, std::make_index_sequence<12>{}) / sk;
      const double e3 = row_sum<kError3, 0>(K, n, k, std::make_index_sequence<12>{}) / sk;
      err5 += e5 * e5;
      err3 += e3 * e3;
    }
  }
  double deno = err5 + 0.01 * err3;
  if (!(deno > 0.0)) deno = 1.0;
  return std::abs(h) * err5 / std::sqrt(static_cast<double>(nc) * deno);
}

template <std::size_t N>
using Fixed = std::integral_constant<std::size_t, N>;

/// attempt() with the built-in models' state sizes (4, 6, 8) as compile-time constants.
template <class Eval>
__attribute__((always_inline)) inline double attempt_sized(Eval&& eval, double t0, double h, const double* y,
                                                           double* ynew, double* ytmp, double* K, std::size_t n,
                                                           std::size_t nc, double rtol, double atol) {
  switch (n) {
    case 4: return attempt(eval, t0, h, y, ynew, ytmp, K, Fixed<4>{}, nc, rtol, atol);
    case 6: return attempt(eval, t0, h, y, ynew, ytmp, K, Fixed<6>{}, nc, rtol, atol);
    case 8: return attempt(eval, t0, h, y, ynew, ytmp, K, Fixed<8>{}, nc, rtol, atol);
    default: return attempt(eval, t0, h, y, ynew, ytmp, K, n, nc, rtol, atol);
  }
}

[[noreturn]] void raise_too_many_steps(long max_steps, double t) {
  StrideError::raise(StrideStatus::kIntegratorFailure,
                     "more than max_steps = " + std::to_string(max_steps) + " steps in one phase",
                     "", t, Vec());
}

[[noreturn]] void raise_step_too_small(double h, double t) {
  StrideError::raise(StrideStatus::kIntegratorFailure,
                     "step size " + std::to_string(h) + " s too small at t = " + std::to_string(t) +
                         " s",
                     "", t, Vec());
}

}  // namespace

double root_time_tolerance(double t, double h) {
  return std::min(kRootTimeTolerance, 100.0 * kEps * std::max(std::abs(t), std::abs(h)));
}

namespace {

/// Whether the cubic Hermite interpolant of G on s in [0, 1] with G(0) = G0 > 0,
/// G(1) = G1 > 0, G'(0) = D0 < 0, G'(1) = D1 > 0 (derivatives in s) comes
/// within half of min(G0, G1) of zero at its interior minimum. The cubic
/// reproduces a smooth root function to O(h^4) over an accepted step, so an
/// extremum that it puts above that margin cannot reach zero; the others are
/// searched on the dense output.
bool hermite_reaches_zero(double G0, double G1, double D0, double D1) {
  // p(s) = G0 + D0 s + c2 s^2 + c3 s^3.
  const double c2 = 3.0 * (G1 - G0) - 2.0 * D0 - D1;
  const double c3 = 2.0 * (G0 - G1) + D0 + D1;
  // p'(s) = D0 + 2 c2 s + 3 c3 s^2 = 0: the root in (0, 1) where p' turns positive.
  double s;
  if (std::abs(c3) < 1e-300) {
    s = c2 > 0.0 ? -D0 / (2.0 * c2) : 0.5;
  } else {
    const double disc = std::max(0.0, c2 * c2 - 3.0 * c3 * D0);
    const double q = -(c2 + std::copysign(std::sqrt(disc), c2));
    const double r1 = q / (3.0 * c3), r2 = q != 0.0 ? D0 / q : 0.5;
    s = (r1 > 0.0 && r1 < 1.0) ? r1 : r2;
    if (r1 > 0.0 && r1 < 1.0 && r2 > 0.0 && r2 < 1.0) s = std::min(r1, r2);
  }
  s = std::min(1.0, std::max(0.0, s));
  const double pmin = G0 + s * (D0 + s * (c2 + s * c3));
  return pmin <= 0.5 * std::min(G0, G1);
}

}  // namespace

Dop853Solver::Dop853Solver(int n, int nroots, Dop853Controller controller)
    : n_(n), nroots_(nroots), ctl_(controller) {
  if (n < 1) throw InvalidArgument("n", "must be >= 1");
  if (nroots < 0) throw InvalidArgument("nroots", "must be >= 0");
  const auto un = static_cast<std::size_t>(n), ur = static_cast<std::size_t>(nroots);
  y_.assign(un, 0.0);
  y_prev_.assign(un, 0.0);
  ynew_.assign(un, 0.0);
  ytmp_.assign(un, 0.0);
  yroot_.assign(un, 0.0);
  scratch_.assign(un, 0.0);
  dscratch_.assign(un, 0.0);
  K_.assign(16 * un, 0.0);
  Kroot_.assign(12 * un, 0.0);
  dense_.assign(7 * un, 0.0);
  dir_.assign(ur, 0);
  g_prev_.assign(ur, 0.0);
  g_.assign(ur, 0.0);
  gd_prev_.assign(ur, 0.0);
  gd_.assign(ur, 0.0);
  groot_.assign(ur, 0.0);
  gdroot_.assign(ur, 0.0);
  found_.assign(ur, 0);
  event_.assign(ur, 0);
  t_event_.assign(ur, kInf);
  t_unmask_.assign(ur, kInf);
  sigma_.assign(ur, 1.0);
}

void Dop853Solver::eval(double t, const double* y, double* ydot) {
  problem_->rhs(t, y, ydot);
  problem_->check_rhs(t, y, ydot);
  ++evaluations_;
}

void Dop853Solver::eval_unchecked(double t, const double* y, double* ydot) {
  problem_->rhs(t, y, ydot);
  ++evaluations_;
}

void Dop853Solver::start(OdeProblem& problem, double t0, const double* y0, const int* directions,
                         double t_stop, double rtol, double atol, long max_steps, double max_step,
                         int n_controlled, double first_step) {
  if (!(t_stop > t0)) throw InvalidArgument("t_stop", "must be > t0");
  if (!(rtol > 0.0) || !(atol > 0.0)) throw InvalidArgument("rtol", "tolerances must be > 0");
  problem_ = &problem;
  t_ = t_prev_ = t0;
  t_stop_ = t_stop;
  rtol_ = rtol;
  atol_ = atol;
  max_steps_ = max_steps;
  max_step_ = max_step > 0.0 ? max_step : 0.0;
  nc_ = std::min(std::max(n_controlled, 1), n_);
  dep_ = problem.root_dependence();
  if (dep_ < 0 || dep_ > n_) dep_ = n_;
  std::copy(y0, y0 + n_, y_.begin());
  for (int i = 0; i < nroots_; ++i) {
    dir_[static_cast<std::size_t>(i)] = directions[i];
    found_[static_cast<std::size_t>(i)] = 0;
  }
  steps_ = rejected_ = evaluations_ = 0;
  h_last_ = 0.0;
  log_err_old_ = kLogErrFloor;
  rejected_last_ = dense_ready_ = root_pending_ = fsal_pending_ = false;
  eval(t0, y_.data(), stage(0));
  use_rates_ = nroots_ > 0 && problem.roots_and_rates(t0, y_.data(), stage(0), g_.data(), gd_.data());
  h_ = first_step > 0.0 ? first_step : initial_step();
}

double Dop853Solver::initial_step() {
  // Hairer's hinit (dop853.f): h from |y| / |f|, refined by an estimate of the
  // second derivative from one explicit Euler step.
  const double* f0 = stage(0);
  double dnf = 0.0, dny = 0.0;
  for (int k = 0; k < nc_; ++k) {
    const double sk = atol_ + rtol_ * std::abs(y_[static_cast<std::size_t>(k)]);
    dnf += (f0[k] / sk) * (f0[k] / sk);
    dny += (y_[static_cast<std::size_t>(k)] / sk) * (y_[static_cast<std::size_t>(k)] / sk);
  }
  const double hmax = max_step_ > 0.0 ? std::min(max_step_, t_stop_ - t_) : t_stop_ - t_;
  double h = (dnf <= 1e-10 || dny <= 1e-10) ? 1e-6 : 0.01 * std::sqrt(dny / dnf);
  h = std::min(h, hmax);
  for (int k = 0; k < n_; ++k) ytmp_[static_cast<std::size_t>(k)] = y_[static_cast<std::size_t>(k)] + h * f0[k];
  double* f1 = stage(1);
  eval(t_ + h, ytmp_.data(), f1);
  double der2 = 0.0;
  for (int k = 0; k < nc_; ++k) {
    const double sk = atol_ + rtol_ * std::abs(y_[static_cast<std::size_t>(k)]);
    const double d = (f1[k] - f0[k]) / sk;
    der2 += d * d;
  }
  der2 = std::sqrt(der2) / h;
  const double der12 = std::max(std::abs(der2), std::sqrt(dnf));
  const double h1 = der12 <= 1e-15 ? std::max(1e-6, h * 1e-3) : std::pow(0.01 / der12, 1.0 / 8.0);
  return std::min({100.0 * h, h1, hmax});
}

STRIDEMAP_MULTIVERSION void Dop853Solver::take_step() {
  double* K = K_.data();
  const auto n = static_cast<std::size_t>(n_);
  if (fsal_pending_) {
    std::copy(stage(12), stage(12) + n_, stage(0));
    fsal_pending_ = false;
  }
  const double expo = 1.0 / 8.0 - 0.2 * ctl_.beta;
  double h = h_;
  for (;;) {
    if (steps_ >= max_steps_) raise_too_many_steps(max_steps_, t_);
    if (max_step_ > 0.0) h = std::min(h, max_step_);
    bool last = false;
    if (t_ + 1.01 * h >= t_stop_) {
      h = t_stop_ - t_;
      last = true;
    }
    if (!(h > 16.0 * kEps * std::max(1.0, std::abs(t_)))) raise_step_too_small(h, t_);
    const double t0 = t_;
    // Stages 1 to 11 are checked only when the error norm is not finite (a
    // non-finite stage reaches it); the last stage (12) is checked as it is kept.
    auto f = [this](double t, const double* yy, double* dy) { eval_unchecked(t, yy, dy); };
    const auto nc = static_cast<std::size_t>(nc_);
    double* yn = ynew_.data();
    double* yt = ytmp_.data();
    const double* y0 = y_.data();
    const double err = attempt_sized(f, t0, h, y0, yn, yt, K, n, nc, rtol_, atol_);
    if (!std::isfinite(err)) {
      // The problem's verdict on a non-finite stage first (it may end the
      // integration); otherwise retry with a much smaller step.
      for (int s = 1; s < 12; ++s) problem_->check_rhs(t0 + dop853::kC[s] * h, y0, stage(s));
      h *= 0.1;
      rejected_last_ = true;
      ++rejected_;
      continue;
    }
    // err^expo and err_old^beta by one log and one exp (err = 0 gives log = -inf,
    // exp = 0, the largest increase, as the powers do).
    const double log_err = std::log(err);
    if (err <= 1.0) {
      double fac = std::exp(expo * log_err - ctl_.beta * log_err_old_);
      fac = std::max(1.0 / ctl_.max_factor, std::min(1.0 / ctl_.min_factor, fac / ctl_.safety));
      double h_new = h / fac;
      if (rejected_last_) h_new = std::min(h_new, h);
      log_err_old_ = std::max(log_err, kLogErrFloor);
      rejected_last_ = false;
      eval(t_ + h, ynew_.data(), stage(12));
      fsal_pending_ = true;
      t_prev_ = t_;
      y_prev_.swap(y_);
      y_.swap(ynew_);
      t_ = last ? t_stop_ : t_ + h;
      h_last_ = h;
      h_ = h_new;
      ++steps_;
      dense_ready_ = false;
      return;
    }
    h /= std::min(1.0 / ctl_.min_factor, std::exp(expo * log_err) / ctl_.safety);
    rejected_last_ = true;
    ++rejected_;
  }
}

STRIDEMAP_MULTIVERSION void Dop853Solver::build_dense() {
  if (dense_ready_) return;
  const double h = t_ - t_prev_, t0 = t_prev_;
  double* K = K_.data();
  const auto n = static_cast<std::size_t>(n_);
  dense_stages([&](std::size_t s, const double* ys) { eval(t0 + dop853::kC[s] * h, ys, stage(static_cast<int>(s))); },
               ytmp_.data(), y_prev_.data(), h, K, n, std::make_index_sequence<3>{});
  double* r = dense_.data();
  const double* K0 = stage(0);
  const double* K12 = stage(12);
  for (std::size_t k = 0; k < n; ++k) {
    const double dy = y_[k] - y_prev_[k];
    const double r1 = h * K0[k] - dy;
    r[k] = dy;
    r[n + k] = r1;
    r[2 * n + k] = dy - h * K12[k] - r1;
    r[3 * n + k] = h * row_sum<kDenseRow, 0>(K, n, k, std::make_index_sequence<16>{});
    r[4 * n + k] = h * row_sum<kDenseRow, 1>(K, n, k, std::make_index_sequence<16>{});
    r[5 * n + k] = h * row_sum<kDenseRow, 2>(K, n, k, std::make_index_sequence<16>{});
    r[6 * n + k] = h * row_sum<kDenseRow, 3>(K, n, k, std::make_index_sequence<16>{});
  }
  dense_ready_ = true;
}

void Dop853Solver::dense_at(double t, double* y, double* dy, int m) {
  const double h = t_ - t_prev_;
  const double s = (t - t_prev_) / h, s1 = 1.0 - s;
  const auto un = static_cast<std::size_t>(n_);
  const double* r = dense_.data();
  for (int k = 0; k < m; ++k) {
    const auto uk = static_cast<std::size_t>(k);
    const double r0 = r[uk], r1 = r[un + uk], r2 = r[2 * un + uk], r3 = r[3 * un + uk],
                 r4 = r[4 * un + uk], r5 = r[5 * un + uk], r6 = r[6 * un + uk];
    const double q5 = r5 + s * r6, q4 = r4 + s1 * q5, q3 = r3 + s * q4, q2 = r2 + s1 * q3,
                 q1 = r1 + s * q2, q0 = r0 + s1 * q1;
    y[k] = y_prev_[uk] + s * q0;
    if (dy) {
      const double d5 = r6, d4 = -q5 + s1 * d5, d3 = q4 + s * d4, d2 = -q3 + s1 * d3,
                   d1 = q2 + s * d2, d0 = -q1 + s1 * d1;
      dy[k] = (q0 + s * d0) / h;
    }
  }
}

double Dop853Solver::signed_root(int i, double t) {
  dense_at(t, scratch_.data(), nullptr, dep_);
  return sigma_[static_cast<std::size_t>(i)] * problem_->root(i, t, scratch_.data(), groot_.data());
}

double Dop853Solver::signed_rate(int i, double t) {
  dense_at(t, scratch_.data(), dscratch_.data(), dep_);
  problem_->roots_and_rates(t, scratch_.data(), dscratch_.data(), groot_.data(), gdroot_.data());
  return sigma_[static_cast<std::size_t>(i)] * gdroot_[static_cast<std::size_t>(i)];
}

namespace {

/// The zero in (0, 1) of the cubic Hermite interpolant with p(0) = G0 > 0 >=
/// p(1) = G1 and slopes D0, D1 (in s), by Newton's method from the secant
/// root; the secant root when Newton leaves the interval.
double hermite_root(double G0, double G1, double D0, double D1) {
  const double c2 = 3.0 * (G1 - G0) - 2.0 * D0 - D1;
  const double c3 = 2.0 * (G0 - G1) + D0 + D1;
  const double secant = G0 / (G0 - G1);
  double s = secant;
  for (int it = 0; it < 6; ++it) {
    const double p = G0 + s * (D0 + s * (c2 + s * c3));
    const double dp = D0 + s * (2.0 * c2 + 3.0 * s * c3);
    if (!(dp < 0.0)) return secant;
    const double sn = s - p / dp;
    if (!(sn > 0.0 && sn < 1.0)) return secant;
    s = sn;
  }
  return s;
}

}  // namespace

double Dop853Solver::locate(int i, double a, double Ga, double b, double Gb, double guess) {
  // G(t) = sigma g_i(y(t)) along the dense output, G(a) > 0 >= G(b). From the
  // first guess, secant steps on the last two iterates, each pushed half a
  // tolerance past the root it predicts (so that the next point lands on the
  // other side and the bracket closes around the root); a regula falsi point of
  // the bracket, with the Anderson-Bjorck weight on a stagnant end, when the
  // secant leaves the bracket. Returns the end b of the final bracket (G(b) <= 0).
  double tp = a, Gp = Ga;          // the iterate before the last
  double tq = b, Gq = Gb;          // the last iterate
  int side = 0;
  for (int it = 0; it < 200; ++it) {
    const double tol = root_time_tolerance(b, t_ - t_prev_);
    if (b - a <= tol) break;
    double t;
    if (it == 0 && guess > a && guess < b) {
      t = guess;
    } else {
      t = Gq != Gp ? tq - Gq * (tq - tp) / (Gq - Gp) : kInf;
      if (t > a && t < b) {
        t += (t >= tq ? 0.5 : -0.5) * tol;
      } else {
        t = b - Gb * (b - a) / (Gb - Ga);
      }
      if (std::isnan(t) || it >= 60) t = 0.5 * (a + b);  // a safeguard; not reached in practice
    }
    t = std::min(std::max(t, a + 0.25 * tol), b - 0.25 * tol);
    if (!(t > a && t < b)) break;  // the bracket is down to rounding
    const double Gt = signed_root(i, t);
    tp = tq;
    Gp = Gq;
    tq = t;
    Gq = Gt;
    if (Gt > 0.0) {
      if (side == 1) {
        const double m = 1.0 - Gt / Ga;
        Gb *= m > 0.0 ? m : 0.5;
      }
      a = t;
      Ga = Gt;
      side = 1;
    } else {
      if (side == -1) {
        const double m = 1.0 - Gt / Gb;
        Ga *= m > 0.0 ? m : 0.5;
      }
      b = t;
      Gb = Gt;
      side = -1;
    }
  }
  return b;
}

double Dop853Solver::first_crossing(int i, double a0, double b0, double h, bool rates) {
  const auto ui = static_cast<std::size_t>(i);
  const double sg = sigma_[ui];
  const double Ga = sg * g_prev_[ui], Gb = sg * g_[ui];
  // Values within this band of zero are rounding noise of the root function.
  const double noise = 1e-14 * std::max(1.0, std::abs(Ga));
  if (event_[ui] == 1) {
    const double guess = rates ? a0 + h * hermite_root(Ga, Gb, sg * gd_prev_[ui] * h, sg * gd_[ui] * h)
                               : a0 + h * Ga / (Ga - Gb);
    return locate(i, a0, Ga, b0, Gb, guess);
  }
  if (event_[ui] == 2) {
    // The extremum: the zero of the signed rate R (R(a0) < 0 < R(b0)) along the
    // interpolant, by Anderson-Bjorck regula falsi on R.
    double a = a0, b = b0, Ra = sg * gd_prev_[ui], Rb = sg * gd_[ui];
    int side = 0;
    for (int it = 0; it < 100 && b - a > 1e-9 * h; ++it) {
      double t = b - Rb * (b - a) / (Rb - Ra);
      if (!(t > a && t < b)) t = 0.5 * (a + b);
      const double Rt = signed_rate(i, t);
      if (Rt < 0.0) {
        if (side == 1) {
          const double m = 1.0 - Rt / Ra;
          Rb *= m > 0.0 ? m : 0.5;
        }
        a = t;
        Ra = Rt;
        side = 1;
      } else {
        if (side == -1) {
          const double m = 1.0 - Rt / Rb;
          Ra *= m > 0.0 ? m : 0.5;
        }
        b = t;
        Rb = Rt;
        side = -1;
      }
      if (Rt == 0.0) break;
    }
    const double tm = 0.5 * (a + b);
    const double Gm = signed_root(i, tm);
    return Gm < -noise ? locate(i, a0, Ga, tm, Gm, a0 + (tm - a0) * Ga / (Ga - Gm)) : kInf;
  }
  // No rates: interior points of the interpolant.
  for (double frac : {0.25, 0.5, 0.75}) {
    const double tm = a0 + frac * h;
    const double Gm = signed_root(i, tm);
    if (Gm < -noise) return locate(i, a0, Ga, tm, Gm, a0 + (tm - a0) * Ga / (Ga - Gm));
  }
  return kInf;
}

bool Dop853Solver::check_roots() {
  if (nroots_ == 0) return false;
  g_prev_.swap(g_);
  gd_prev_.swap(gd_);
  const bool rates = problem_->roots_and_rates(t_, y_.data(), stage(12), g_.data(), gd_.data()) &&
                     use_rates_;
  const double h = t_ - t_prev_;
  bool any = false;
  for (int i = 0; i < nroots_; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    const int d = dir_[ui];
    const double gp = g_prev_[ui], gn = g_[ui];
    char ev = 0;
    if ((d <= 0 && gp > 0.0 && gn <= 0.0) || (d >= 0 && gp < 0.0 && gn >= 0.0)) {
      ev = 1;  // a crossing at the step's end
    } else if (rates) {
      if (((d <= 0 && gp > 0.0 && gn > 0.0 && gd_prev_[ui] < 0.0 && gd_[ui] > 0.0) ||
           (d >= 0 && gp < 0.0 && gn < 0.0 && gd_prev_[ui] > 0.0 && gd_[ui] < 0.0)) &&
          hermite_reaches_zero(std::abs(gp), std::abs(gn), -std::abs(gd_prev_[ui]) * h,
                               std::abs(gd_[ui]) * h))
        ev = 2;  // an extremum inside the step that may dip through zero and back
    } else if ((d <= 0 && gp > 0.0) || (d >= 0 && gp < 0.0)) {
      ev = 3;  // no rates: look at interior points of the interpolant
    }
    event_[ui] = ev;
    sigma_[ui] = d < 0 ? 1.0 : d > 0 ? -1.0 : (gp > 0.0 ? 1.0 : -1.0);
    t_event_[ui] = kInf;
    found_[ui] = 0;
    any = any || ev != 0;
  }
  if (!any) return false;
  build_dense();
  const double a0 = t_prev_, b0 = t_;
  const double t_tol = root_time_tolerance(b0, h);
  // Masks first: where each crossing mask rises through its threshold. A mask is
  // armed (the problem switches root i to the root function it guards, watched
  // decreasing) only once the events before its rise are known: the step is cut
  // at the earliest event, and a mask that rises after that instant is still
  // masked there (arming it early would let its guard fire while it is still
  // beyond zero). Such a mask is found again when the integration goes on.
  for (int i = 0; i < nroots_; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    if (event_[ui] != 1 || !problem_->is_mask(i)) continue;
    const double sg = sigma_[ui], Ga = sg * g_prev_[ui], Gb = sg * g_[ui];
    t_unmask_[ui] = locate(i, a0, Ga, b0, Gb,
                           rates ? a0 + h * hermite_root(Ga, Gb, sg * gd_prev_[ui] * h, sg * gd_[ui] * h)
                                 : a0 + h * Ga / (Ga - Gb));
    event_[ui] = 5;  // 5: a mask that rises in this step, not armed yet
  }
  double t_first = kInf;
  for (int i = 0; i < nroots_; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    if (!event_[ui] || event_[ui] == 5) continue;
    t_event_[ui] = first_crossing(i, a0, b0, h, rates);
    t_first = std::min(t_first, t_event_[ui]);
  }
  // Arm the rising masks in the order of their rise, while they rise no later
  // than the earliest event found so far; an armed function that crosses over
  // the rest of the step is an event of its own.
  for (;;) {
    int next = -1;
    for (int i = 0; i < nroots_; ++i) {
      const auto ui = static_cast<std::size_t>(i);
      if (event_[ui] == 5 && (next < 0 || t_unmask_[ui] < t_unmask_[static_cast<std::size_t>(next)])) next = i;
    }
    if (next < 0) break;
    const auto un = static_cast<std::size_t>(next);
    const double tu = t_unmask_[un];
    event_[un] = 0;
    if (tu > t_first + 2.0 * t_tol) continue;  // rises after the step's cut: still masked there
    dense_at(tu, scratch_.data(), nullptr, n_);
    if (!problem_->unmask(next, tu, scratch_.data())) {
      // The problem reports its masks as roots: the rise is an event.
      event_[un] = 1;
      t_event_[un] = tu;
      t_first = std::min(t_first, tu);
      continue;
    }
    dir_[un] = -1;
    sigma_[un] = 1.0;
    g_[un] = problem_->root(next, t_, y_.data(), groot_.data());
    const double Gu = problem_->root(next, tu, scratch_.data(), groot_.data());
    if (Gu > 0.0 && g_[un] <= 0.0) {  // a crossing of the armed function in [tu, t1]
      event_[un] = 4;
      t_event_[un] = locate(next, tu, Gu, b0, g_[un], tu + (b0 - tu) * Gu / (Gu - g_[un]));
      t_first = std::min(t_first, t_event_[un]);
    }
  }
  if (!std::isfinite(t_first)) return false;
  t_root_ = t_first;
  restep_to(t_root_, yroot_.data());
  refine_root(t_first);
  problem_->roots(t_root_, yroot_.data(), groot_.data());
  for (int i = 0; i < nroots_; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    if (!event_[ui] || !std::isfinite(t_event_[ui])) continue;
    const bool at_root =
        sigma_[ui] * groot_[ui] <= 0.0 || t_event_[ui] - t_first <= 2.0 * root_time_tolerance(t_first, t_ - t_prev_);
    if (at_root) found_[ui] = sigma_[ui] > 0.0 ? -1 : 1;
  }
  root_pending_ = true;
  return true;
}

STRIDEMAP_MULTIVERSION void Dop853Solver::restep_to(double t, double* y) {
  // The root time is located on the dense output; the state there is taken from a
  // step of the method itself (order 8, stage 0 shared with the accepted step), not
  // from the interpolant: at tight tolerances the interpolant's error dominated the
  // event state, so tightening rtol from 3e-12 to 1e-12 made the stride's error grow
  // (1.8e-12 to 1.2e-11 on the Scout II stride).
  const double h = t - t_prev_;
  if (!(h > 0.0)) {
    std::copy(y_prev_.begin(), y_prev_.end(), y);
    return;
  }
  if (t >= t_) {
    std::copy(y_.begin(), y_.end(), y);
    return;
  }
  const auto n = static_cast<std::size_t>(n_);
  double* K = Kroot_.data();
  std::copy(stage(0), stage(0) + n_, K);
  auto f = [this](double tt, const double* yy, double* dy) { eval_unchecked(tt, yy, dy); };
  const auto nc = static_cast<std::size_t>(nc_);
  const double err = attempt_sized(f, t_prev_, h, y_prev_.data(), y, scratch_.data(), K, n, nc, rtol_, atol_);
  // A part of an accepted step: its error is below the step's. Anything not finite
  // (it cannot be, the step was finite) falls back to the interpolant.
  bool finite = std::isfinite(err);
  for (std::size_t k = 0; finite && k < n; ++k) finite = std::isfinite(y[k]);
  if (!finite) dense_at(t, y, nullptr, n_);
}

void Dop853Solver::refine_root(double t_first) {
  // The full-order state at the time located on the interpolant is off the guard
  // by the interpolant's error there (1e-12 at rtol 1e-12): one Newton step on the
  // guard of the first event, with its rate along the flow, moves the time to
  // where the full-order solution crosses (a quadratic residual), when the
  // problem gives rates and the new time stays in the step.
  int first = -1;
  for (int i = 0; i < nroots_ && first < 0; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    if (event_[ui] != 0 && event_[ui] != 5 && t_event_[ui] == t_first) first = i;
  }
  if (first < 0 || !use_rates_) return;
  const auto uf = static_cast<std::size_t>(first);
  const double G = problem_->root(first, t_root_, yroot_.data(), groot_.data());
  if (!(std::abs(G) > 1e-14 * std::max(1.0, std::abs(g_prev_[uf])))) return;
  eval(t_root_, yroot_.data(), dscratch_.data());
  if (!problem_->roots_and_rates(t_root_, yroot_.data(), dscratch_.data(), groot_.data(), gdroot_.data())) return;
  const double rate = gdroot_[uf];
  const double t_new = t_root_ - groot_[uf] / rate;
  if (!(std::isfinite(t_new) && t_new > t_prev_ && t_new <= t_) ||
      std::abs(t_new - t_root_) > 1e-6 * (t_ - t_prev_) + root_time_tolerance(t_, t_ - t_prev_))
    return;
  // The state at t_new: the Newton correction dt is of the order of the
  // interpolant's error over the rate (1e-12 s at rtol 1e-12, 1e-9 s at 3e-9), so
  // the second-order Taylor expansion from the full-order state at t_root_,
  //   y(t_new) = y + dt f + dt^2/2 y'',
  // with y'' from the secant of f over [t_prev_, t_root_], is exact to
  // O(dt^3 y''') + O(dt^2 (t_root_ - t_prev_) y'''): far below the tolerance. It
  // replaces a second step of the method (11 evaluations) wherever the
  // second-order term itself is below 1e-3 of the error test's scale of each
  // component; otherwise the state is stepped to t_new as at t_root_.
  const double dt = t_new - t_root_, span = t_root_ - t_prev_;
  const double* f0 = stage(0);
  const double* fr = dscratch_.data();
  double* second = scratch_.data();  // free here: the dense output is not read again in this step
  bool taylor = span > 0.0;
  for (int k = 0; taylor && k < n_; ++k) {
    const auto uk = static_cast<std::size_t>(k);
    second[k] = 0.5 * dt * dt * (fr[k] - f0[k]) / span;
    taylor = std::abs(second[k]) <= 1e-3 * (atol_ + rtol_ * std::abs(yroot_[uk]));
  }
  if (taylor) {
    for (int k = 0; k < n_; ++k) yroot_[static_cast<std::size_t>(k)] += dt * fr[k] + second[k];
    t_root_ = t_new;
    return;
  }
  t_root_ = t_new;
  restep_to(t_root_, yroot_.data());
}

OdeStop Dop853Solver::advance(bool one_step, double& t, double* y) {
  if (root_pending_) {
    // Continue from the last root: the step restarts there.
    root_pending_ = false;
    t_ = t_prev_ = t_root_;
    std::copy(yroot_.begin(), yroot_.end(), y_.begin());
    eval(t_, y_.data(), stage(0));
    fsal_pending_ = false;
    dense_ready_ = false;
    std::fill(found_.begin(), found_.end(), 0);
    if (nroots_ > 0) problem_->roots_and_rates(t_, y_.data(), stage(0), g_.data(), gd_.data());
  }
  for (;;) {
    if (!(t_ < t_stop_)) {
      std::copy(y_.begin(), y_.end(), y);
      t = t_;
      return OdeStop::kStopTime;
    }
    take_step();
    if (check_roots()) {
      std::copy(yroot_.begin(), yroot_.end(), y);
      t = t_root_;
      return OdeStop::kRoot;
    }
    if (one_step || !(t_ < t_stop_)) {
      std::copy(y_.begin(), y_.end(), y);
      t = t_;
      return t_ < t_stop_ ? OdeStop::kStep : OdeStop::kStopTime;
    }
  }
}

void Dop853Solver::root_info(int* found) {
  for (int i = 0; i < nroots_; ++i) found[i] = found_[static_cast<std::size_t>(i)];
}

void Dop853Solver::interpolate(double t, double* y) {
  if (steps_ == 0) {
    std::copy(y_.begin(), y_.end(), y);
    return;
  }
  build_dense();
  dense_at(t, y, nullptr, n_);
}

}  // namespace stridemap
