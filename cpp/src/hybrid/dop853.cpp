#include "stridemap/hybrid/dop853.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "stridemap/core/errors.hpp"
#include "stridemap/hybrid/dop853_tableau.hpp"

namespace stridemap {

namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();
constexpr double kInf = std::numeric_limits<double>::infinity();

/// The nonzero coefficients of one row of a tableau.
struct Row {
  int count = 0;
  int j[16] = {};
  double a[16] = {};
  void add(int col, double v) {
    if (v == 0.0) return;
    j[count] = col;
    a[count] = v;
    ++count;
  }
};

/// The DOP853 tableau as sparse rows: stage s (1..15) is kA[s], then the
/// order-8 weights, the two error estimators and the dense-output rows.
struct Tableau {
  Row stage[16];
  Row b, e5, e3, d[4];
  Tableau() {
    for (int s = 1; s < 16; ++s)
      for (int j = 0; j < s; ++j) stage[s].add(j, dop853::kA[s][j]);
    for (int j = 0; j < 12; ++j) {
      b.add(j, dop853::kB[j]);
      e5.add(j, dop853::kE5[j]);
      e3.add(j, dop853::kE3[j]);
    }
    for (int m = 0; m < 4; ++m)
      for (int j = 0; j < 16; ++j) d[m].add(j, dop853::kD[m][j]);
  }
};

const Tableau& tableau() {
  static const Tableau t;
  return t;
}

/// out[k] = base[k] + h sum_j a_j K_j[k] for k < m (K_j = K + j n).
inline void combine(double* out, const double* base, double h, const Row& r, const double* K,
                    int n, int m) {
  for (int k = 0; k < m; ++k) out[k] = base[k];
  for (int q = 0; q < r.count; ++q) {
    const double c = h * r.a[q];
    const double* Kj = K + static_cast<std::size_t>(r.j[q]) * static_cast<std::size_t>(n);
    for (int k = 0; k < m; ++k) out[k] += c * Kj[k];
  }
}

/// sum_j a_j K_j[k] for one component k.
inline double dot_column(const Row& r, const double* K, int n, int k) {
  double s = 0.0;
  for (int q = 0; q < r.count; ++q)
    s += r.a[q] * K[static_cast<std::size_t>(r.j[q]) * static_cast<std::size_t>(n) + static_cast<std::size_t>(k)];
  return s;
}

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
  sigma_.assign(ur, 1.0);
  tableau();  // build the sparse rows before any thread races for them
}

void Dop853Solver::eval(double t, const double* y, double* ydot) {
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
  err_old_ = 1e-4;
  rejected_last_ = dense_ready_ = root_pending_ = fsal_pending_ = false;
  eval(t0, y_.data(), stage(0));
  use_rates_ = false;
  if (nroots_ > 0) {
    problem.roots(t0, y_.data(), g_.data());
    use_rates_ = problem.root_rates(t0, y_.data(), stage(0), gd_.data());
  }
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

void Dop853Solver::take_step() {
  const Tableau& T = tableau();
  double* K = K_.data();
  if (fsal_pending_) {
    std::copy(stage(12), stage(12) + n_, stage(0));
    fsal_pending_ = false;
  }
  const double expo = 1.0 / 8.0 - 0.2 * ctl_.beta;
  double h = h_;
  for (;;) {
    if (steps_ >= max_steps_)
      StrideError::raise(StrideStatus::kIntegratorFailure,
                         "more than max_steps = " + std::to_string(max_steps_) +
                             " steps in one phase",
                         "", t_, Vec());
    if (max_step_ > 0.0) h = std::min(h, max_step_);
    bool last = false;
    if (t_ + 1.01 * h >= t_stop_) {
      h = t_stop_ - t_;
      last = true;
    }
    if (!(h > 16.0 * kEps * std::max(1.0, std::abs(t_))))
      StrideError::raise(StrideStatus::kIntegratorFailure,
                         "step size " + std::to_string(h) + " s too small at t = " +
                             std::to_string(t_) + " s",
                         "", t_, Vec());
    for (int s = 1; s < 12; ++s) {
      combine(ytmp_.data(), y_.data(), h, T.stage[s], K, n_, n_);
      eval(t_ + dop853::kC[s] * h, ytmp_.data(), stage(s));
    }
    combine(ynew_.data(), y_.data(), h, T.b, K, n_, n_);
    double err5 = 0.0, err3 = 0.0;
    for (int k = 0; k < nc_; ++k) {
      const auto uk = static_cast<std::size_t>(k);
      const double sk = atol_ + rtol_ * std::max(std::abs(y_[uk]), std::abs(ynew_[uk]));
      const double e5 = dot_column(T.e5, K, n_, k) / sk;
      const double e3 = dot_column(T.e3, K, n_, k) / sk;
      err5 += e5 * e5;
      err3 += e3 * e3;
    }
    double deno = err5 + 0.01 * err3;
    if (!(deno > 0.0)) deno = 1.0;
    const double err = std::abs(h) * err5 / std::sqrt(static_cast<double>(nc_) * deno);
    if (!std::isfinite(err)) {
      // A non-finite stage: retry with a much smaller step.
      h *= 0.1;
      rejected_last_ = true;
      ++rejected_;
      continue;
    }
    const double fac11 = std::pow(err, expo);
    if (err <= 1.0) {
      double fac = fac11 / std::pow(err_old_, ctl_.beta);
      fac = std::max(1.0 / ctl_.max_factor, std::min(1.0 / ctl_.min_factor, fac / ctl_.safety));
      double h_new = h / fac;
      if (rejected_last_) h_new = std::min(h_new, h);
      err_old_ = std::max(err, 1e-4);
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
    h /= std::min(1.0 / ctl_.min_factor, fac11 / ctl_.safety);
    rejected_last_ = true;
    ++rejected_;
  }
}

void Dop853Solver::build_dense() {
  if (dense_ready_) return;
  const Tableau& T = tableau();
  const double h = t_ - t_prev_;
  double* K = K_.data();
  for (int s = 13; s < 16; ++s) {
    combine(ytmp_.data(), y_prev_.data(), h, T.stage[s], K, n_, n_);
    eval(t_prev_ + dop853::kC[s] * h, ytmp_.data(), stage(s));
  }
  const auto un = static_cast<std::size_t>(n_);
  double* r = dense_.data();
  const double* K0 = stage(0);
  const double* K12 = stage(12);
  for (int k = 0; k < n_; ++k) {
    const auto uk = static_cast<std::size_t>(k);
    const double dy = y_[uk] - y_prev_[uk];
    const double r1 = h * K0[k] - dy;
    r[uk] = dy;
    r[un + uk] = r1;
    r[2 * un + uk] = dy - h * K12[k] - r1;
    for (int m = 0; m < 4; ++m) r[(3 + static_cast<std::size_t>(m)) * un + uk] = h * dot_column(T.d[m], K, n_, k);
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
  problem_->root_rates(t, scratch_.data(), dscratch_.data(), gdroot_.data());
  return sigma_[static_cast<std::size_t>(i)] * gdroot_[static_cast<std::size_t>(i)];
}

double Dop853Solver::locate(int i, double a, double Ga, double b, double Gb) {
  // Illinois (modified regula falsi) on G(t) = sigma g_i(y(t)) along the dense
  // output, G(a) > 0 >= G(b); a bisection step whenever the bracket has not
  // halved in two steps. Returns the end b of the final bracket (G(b) <= 0).
  int side = 0;
  double w_prev2 = b - a, w_prev = b - a;
  for (int it = 0; it < 200; ++it) {
    const double tol = std::max(kRootTimeTolerance, 4.0 * kEps * std::abs(b));
    if (b - a <= tol) break;
    double t = (b - a) > 0.5 * w_prev2 && it >= 2 ? 0.5 * (a + b) : b - Gb * (b - a) / (Gb - Ga);
    if (!(t > a && t < b)) t = 0.5 * (a + b);
    const double Gt = signed_root(i, t);
    w_prev2 = w_prev;
    if (Gt > 0.0) {
      a = t;
      Ga = Gt;
      if (side == 1) Gb *= 0.5;
      side = 1;
    } else {
      b = t;
      Gb = Gt;
      if (side == -1) Ga *= 0.5;
      side = -1;
    }
    w_prev = b - a;
  }
  return b;
}

bool Dop853Solver::check_roots() {
  if (nroots_ == 0) return false;
  g_prev_.swap(g_);
  gd_prev_.swap(gd_);
  problem_->roots(t_, y_.data(), g_.data());
  const bool rates = use_rates_ && problem_->root_rates(t_, y_.data(), stage(12), gd_.data());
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
          hermite_reaches_zero(std::abs(gp), std::abs(gn), -std::abs(gd_prev_[ui]) * (t_ - t_prev_),
                               std::abs(gd_[ui]) * (t_ - t_prev_)))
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
  double t_first = kInf;
  for (int i = 0; i < nroots_; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    if (!event_[ui]) continue;
    const double sg = sigma_[ui];
    const double Ga = sg * g_prev_[ui];
    // Values within this band of zero are rounding noise of the root function.
    const double noise = 1e-14 * std::max(1.0, std::abs(Ga));
    double ti = kInf;
    if (event_[ui] == 1) {
      ti = locate(i, a0, Ga, b0, sg * g_[ui]);
    } else if (event_[ui] == 2) {
      // The extremum: the zero of the signed rate R (R(a0) < 0 < R(b0)) along the
      // interpolant, by the same Illinois iteration on R.
      double a = a0, b = b0, Ra = sg * gd_prev_[ui], Rb = sg * gd_[ui];
      int side = 0;
      for (int it = 0; it < 100 && b - a > std::max(kRootTimeTolerance, 4.0 * kEps * std::abs(b)); ++it) {
        double t = b - Rb * (b - a) / (Rb - Ra);
        if (!(t > a && t < b)) t = 0.5 * (a + b);
        const double Rt = signed_rate(i, t);
        if (Rt < 0.0) {
          a = t;
          Ra = Rt;
          if (side == 1) Rb *= 0.5;
          side = 1;
        } else {
          b = t;
          Rb = Rt;
          if (side == -1) Ra *= 0.5;
          side = -1;
        }
      }
      const double tm = 0.5 * (a + b);
      const double Gm = signed_root(i, tm);
      if (Gm < -noise) ti = locate(i, a0, Ga, tm, Gm);
    } else {
      for (double frac : {0.25, 0.5, 0.75}) {
        const double tm = a0 + frac * (b0 - a0);
        const double Gm = signed_root(i, tm);
        if (Gm < -noise) {
          ti = locate(i, a0, Ga, tm, Gm);
          break;
        }
      }
    }
    t_event_[ui] = ti;
    t_first = std::min(t_first, ti);
  }
  if (!std::isfinite(t_first)) return false;
  t_root_ = t_first;
  dense_at(t_root_, yroot_.data(), nullptr, n_);
  problem_->roots(t_root_, yroot_.data(), groot_.data());
  for (int i = 0; i < nroots_; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    if (!std::isfinite(t_event_[ui])) continue;
    const bool at_root =
        sigma_[ui] * groot_[ui] <= 0.0 || t_event_[ui] - t_first <= kRootTimeTolerance;
    if (at_root) found_[ui] = sigma_[ui] > 0.0 ? -1 : 1;
  }
  root_pending_ = true;
  return true;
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
    if (nroots_ > 0) {
      problem_->roots(t_, y_.data(), g_.data());
      if (use_rates_) problem_->root_rates(t_, y_.data(), stage(0), gd_.data());
    }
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
