#include "stridemap/hybrid/simulator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "stridemap/hybrid/scalar_root.hpp"

namespace stridemap {

void SimulationOptions::validate() const {
  auto positive = [](double v, const char* name) {
    if (!(v > 0.0) || !std::isfinite(v)) throw InvalidArgument(name, "must be finite and > 0");
  };
  positive(rtol, "rtol");
  positive(atol, "atol");
  positive(max_phase_time, "max_phase_time");
  positive(guard_tol, "guard_tol");
  if (max_steps < 1) throw InvalidArgument("max_steps", "must be >= 1");
  if (max_events < 1) throw InvalidArgument("max_events", "must be >= 1");
  if (!(max_step >= 0.0) || !std::isfinite(max_step))
    throw InvalidArgument("max_step", "must be finite and >= 0");
  if (!(dense_dt == 0.0 || dense_dt >= kMinDenseDt) || !std::isfinite(dense_dt))
    throw InvalidArgument("dense_dt", "must be 0 (integrator steps only) or finite and >= " +
                                          std::to_string(kMinDenseDt) + " s, got " +
                                          std::to_string(dense_dt));
  if (max_samples < 1) throw InvalidArgument("max_samples", "must be >= 1");
}

OdeSolver& Workspace::solver(IntegratorKind kind, int n, int nroots) {
  auto key = std::make_tuple(static_cast<int>(kind), n, nroots);
  auto it = solvers_.find(key);
  if (it == solvers_.end()) it = solvers_.emplace(key, make_ode_solver(kind, n, nroots)).first;
  return *it->second;
}

void Workspace::set_interrupter(Interrupter* interrupter, double interval_s) {
  if (!(interval_s >= 0.0) || !std::isfinite(interval_s))
    throw InvalidArgument("interval_s", "must be finite and >= 0");
  interrupter_ = interrupter;
  poll_count_ = 0;
  poll_interval_ = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(interval_s));
  last_poll_ = std::chrono::steady_clock::now();
}

void Workspace::poll_clock() {
  poll_count_ = 0;
  const auto now = std::chrono::steady_clock::now();
  if (now - last_poll_ < poll_interval_) return;
  last_poll_ = now;
  if (interrupter_->interrupted()) throw Interrupted();
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();


bool all_finite(const Vec& v) { return v.allFinite(); }

/// The ODE of one phase: the state and, optionally, its variational system
/// y = [x; vec(S_x)] with S_x of size nx x ncols (column-major).
class PhaseOde final : public OdeProblem {
 public:
  PhaseOde(const HybridSystem& sys, const Phase& phase, const Vec& p, const Mat* Sp,
           const std::vector<char>& masked, const std::vector<double>& sign, int nroots, double tol,
           Workspace& ws)
      : ws_(ws),
        sys_(sys),
        phase_(phase),
        p_(p),
        Sp_(Sp),
        masked_(masked),
        sign_(sign),
        nx_(sys.num_states()),
        nc_(Sp ? static_cast<int>(Sp->cols()) : 0),
        nroots_(nroots),
        tol_(tol) {
    if (nc_ > 0) {
      fx_.resize(nx_, nx_);
      fp_.resize(nx_, sys.num_p());
    }
  }

  void rhs(double, const double* y, double* ydot) override {
    ws_.poll();
    Eigen::Map<const Vec> x(y, nx_);
    Eigen::Map<Vec> xd(ydot, nx_);
    phase_.vector_field(x, p_, xd);
    if (!xd.allFinite())
      StrideError::raise(StrideStatus::kIntegratorFailure,
                         "non-finite vector field in phase " + phase_.name(), "", 0.0, Vec(x));
    if (nc_ > 0) {
      phase_.jacobians(x, p_, fx_, fp_);
      Eigen::Map<const Mat> Sx(y + nx_, nx_, nc_);
      Eigen::Map<Mat> dSx(ydot + nx_, nx_, nc_);
      dSx.noalias() = fx_ * Sx;
      dSx.noalias() += fp_ * (*Sp_);
    }
  }

  void roots(double, const double* y, double* g) override {
    Eigen::Map<const Vec> x(y, nx_);
    const auto& guards = phase_.guards();
    for (int i = 0; i < nroots_; ++i) {
      if (i < static_cast<int>(guards.size())) {
        const auto si = static_cast<std::size_t>(i);
        const double h = sys_.guard(guards[si]).value(x, p_);
        // Root functions are the signed guard values s h, which fire decreasing
        // through zero; a masked guard watches s h (|h| while the side of an
        // "either" guard is unknown) rising through +tol instead.
        g[i] = masked_[si] ? (sign_[si] == 0.0 ? std::abs(h) : sign_[si] * h) - tol_ : sign_[si] * h;
      } else {
        g[i] = 1.0;
      }
    }
  }

 private:
  Workspace& ws_;
  const HybridSystem& sys_;
  const Phase& phase_;
  const Vec& p_;
  const Mat* Sp_;
  const std::vector<char>& masked_;
  const std::vector<double>& sign_;
  int nx_, nc_, nroots_;
  double tol_;
  Mat fx_, fp_;
};

/// The running simulation: state, sensitivities and the event loop.
class Run {
 public:
  Run(const HybridSystem& sys, const StridePolicy* policy, const Section* section,
      const SimulationOptions& opt, Workspace& ws, Trajectory* traj)
      : sys_(sys),
        policy_(policy),
        section_(section),
        opt_(opt),
        ws_(ws),
        traj_(traj),
        nx_(sys.num_states()),
        np_(sys.num_p()),
        nth_(policy ? policy->num_parameters() : 0) {}

  int phase() const { return phase_; }
  double time() const { return t_; }
  const Vec& state() const { return x_; }

  SimulationResult go(int phase0, const Vec& x0, const Vec& q0, const Mat* S0, double t_final) {
    if (phase0 < 0 || phase0 >= sys_.num_phases()) throw InvalidArgument("phase", "out of range");
    if (x0.size() != nx_) throw InvalidArgument("x0", "expected size " + std::to_string(nx_));
    if (q0.size() != np_ + nth_)
      throw InvalidArgument("q0", "expected size " + std::to_string(np_ + nth_));
    if (S0 && S0->rows() != nx_ + np_ + nth_)
      throw InvalidArgument("S0", "expected " + std::to_string(nx_ + np_ + nth_) + " rows");
    if (!(t_final > 0.0)) throw InvalidArgument("t_final", "must be > 0");
    phase_ = phase0;
    if (!all_finite(x0) || !all_finite(q0))
      StrideError::raise(StrideStatus::kInvalidState, "non-finite initial state or parameters",
                         sys_.phase(phase_).name(), 0.0, x0);
    x_ = x0;
    p_ = q0.head(np_);
    theta_ = q0.tail(nth_);
    sens_ = S0 != nullptr;
    if (sens_) S_ = *S0;
    nc_ = sens_ ? static_cast<int>(S_.cols()) : 0;
    t_ = 0.0;
    t_final_ = t_final;
    res_.phases.push_back(phase_);
    if (traj_) traj_->push(t_, x_, phase_);

    if (policy_ && policy_->acts_on(kStrideStart)) apply_policy(kStrideStart, phase_);
    int immediate = enter_phase();
    int nevents = 0;
    for (;;) {
      ws_.poll();
      const int fired = immediate >= 0 ? immediate : advance();
      immediate = -1;
      if (fired < 0) return finish(false, Vec());  // t_final reached
      const Guard& g = sys_.guard(fired);
      if (g.is_failure())
        StrideError::raise(g.failure(), "guard '" + g.name() + "' fired",
                           sys_.phase(phase_).name(), t_, x_);
      Vec tau = event_time_sensitivity(g);
      EventRecord rec;
      rec.guard = fired;
      rec.from_phase = phase_;
      rec.t = t_;
      rec.x = x_;
      rec.p = p_;
      if (sens_) {
        rec.S = S_;
        rec.dt = tau;
      }
      if (ends_stride(fired)) {
        res_.events.push_back(std::move(rec));
        return finish(true, tau);
      }
      const int target = g.target_phase(phase_);
      if (target < 0 || target >= sys_.num_phases())
        throw std::logic_error("guard " + g.name() + " has no target phase from " +
                               sys_.phase(phase_).name());
      apply_reset(g);
      if (policy_ && policy_->acts_on(fired)) apply_policy(fired, target);
      if (!all_finite(x_) || !all_finite(p_))
        StrideError::raise(StrideStatus::kInvalidState,
                           "non-finite state after the reset of guard '" + g.name() + "'",
                           sys_.phase(phase_).name(), t_, x_);
      if (sens_) {
        Vec f_plus(nx_);
        sys_.phase(target).vector_field(x_, p_, f_plus);
        S_.topRows(nx_).noalias() -= f_plus * tau.transpose();
      }
      rec.to_phase = target;
      res_.events.push_back(std::move(rec));
      if (++nevents > opt_.max_events)
        StrideError::raise(StrideStatus::kSectionNotReached,
                           "more than max_events = " + std::to_string(opt_.max_events) +
                               " events without reaching the section",
                           sys_.phase(phase_).name(), t_, x_);
      if (target != phase_) {
        phase_ = target;
        res_.phases.push_back(phase_);
        immediate = enter_phase();
      } else {
        // A no-op event (e.g. an apex that is not the section yet): mask the
        // guard until it has become positive again.
        const auto& gl = sys_.phase(phase_).guards();
        masked_[static_cast<std::size_t>(std::find(gl.begin(), gl.end(), fired) - gl.begin())] = 1;
      }
      if (traj_) traj_->push(t_, x_, phase_);
    }
  }

 private:
  bool ends_stride(int guard) const {
    if (!section_ || guard != section_->end_guard()) return false;
    const auto& ep = section_->end_phases();
    if (std::find(ep.begin(), ep.end(), phase_) == ep.end()) return false;
    return section_->accepts(x_, p_);
  }

  SimulationResult finish(bool reached, const Vec& tau) {
    res_.reached_section = reached;
    res_.t = t_;
    res_.phase = phase_;
    res_.x = x_;
    res_.q.resize(np_ + nth_);
    res_.q << p_, theta_;
    if (sens_) {
      res_.S = S_;
      res_.dt = tau;
    }
    if (traj_ && (traj_->t.empty() || traj_->t.back() != t_)) traj_->push(t_, x_, phase_);
    return std::move(res_);
  }

  /// dt*/dw for guard g at the current event; also turns S_x into the
  /// variation of the event point, S_x + f^- dt*/dw.
  Vec event_time_sensitivity(const Guard& g) {
    if (!sens_) return Vec();
    Vec f(nx_), hx(nx_), hp(np_);
    sys_.phase(phase_).vector_field(x_, p_, f);
    g.gradient(x_, p_, hx, hp);
    const double hdot = hx.dot(f);
    if (!(std::abs(hdot) > 1e-12 * (hx.norm() * f.norm() + 1e-300)))
      StrideError::raise(StrideStatus::kIntegratorFailure,
                         "grazing event: guard '" + g.name() + "' is tangent to the flow",
                         sys_.phase(phase_).name(), t_, x_);
    Vec tau = -(S_.topRows(nx_).transpose() * hx + S_.middleRows(nx_, np_).transpose() * hp) / hdot;
    S_.topRows(nx_).noalias() += f * tau.transpose();
    return tau;
  }

  void apply_reset(const Guard& g) {
    Vec xp(nx_), pp(np_);
    if (sens_) {
      Mat D(nx_ + np_, nx_ + np_);
      g.reset_jacobian(x_, p_, D);
      Mat top = D * S_.topRows(nx_ + np_);
      S_.topRows(nx_ + np_) = top;
    }
    g.reset(x_, p_, xp, pp);
    x_ = xp;
    p_ = pp;
  }

  void apply_policy(int event, int phase) {
    Vec pp(np_);
    if (sens_) {
      Mat px(np_, nx_), ppp(np_, np_), pth(np_, nth_);
      policy_->apply_jacobian(event, phase, x_, p_, theta_, px, ppp, pth);
      Mat Sp = px * S_.topRows(nx_) + ppp * S_.middleRows(nx_, np_);
      if (nth_ > 0) Sp += pth * S_.bottomRows(nth_);
      S_.middleRows(nx_, np_) = Sp;
    }
    policy_->apply(event, phase, x_, p_, theta_, pp);
    p_ = pp;
  }

  /// Computes the guard masks on entering phase_ and returns a guard that fires
  /// at once (or -1).
  int enter_phase() {
    const Phase& ph = sys_.phase(phase_);
    const auto& gl = ph.guards();
    masked_.assign(gl.size(), 0);
    sign_.assign(gl.size(), 1.0);
    Vec f(nx_), hx(nx_), hp(np_);
    ph.vector_field(x_, p_, f);
    const double tol = opt_.guard_tol;
    int failure = -1, transition = -1;
    for (std::size_t i = 0; i < gl.size(); ++i) {
      const Guard& g = sys_.guard(gl[i]);
      const double h = g.value(x_, p_);
      if (!std::isfinite(h))
        StrideError::raise(StrideStatus::kInvalidState, "guard '" + g.name() + "' is not finite",
                           ph.name(), t_, x_);
      // Signed value s h: the guard fires when s h decreases through zero.
      const int dir = static_cast<int>(g.direction());
      double s = dir < 0 ? 1.0 : -1.0;
      if (dir == 0) s = h > tol ? 1.0 : (h < -tol ? -1.0 : 0.0);
      sign_[i] = s;
      const double v = s == 0.0 ? 0.0 : s * h;
      if (g.is_failure()) {
        if (v <= 0.0 && failure < 0) failure = gl[i];
        continue;
      }
      if (v > tol) continue;
      g.gradient(x_, p_, hx, hp);
      const double hdot = hx.dot(f);
      const bool moving = s == 0.0 ? hdot != 0.0 : s * hdot < 0.0;
      if (std::abs(v) <= tol && moving) {
        if (transition < 0) transition = gl[i];
      } else {
        masked_[i] = 1;
      }
    }
    return failure >= 0 ? failure : transition;
  }

  /// Among the guards of the current phase that are at zero now, the one to
  /// fire: failures first, then in the phase's guard order; @p reported marks
  /// the slots the root finder reported.
  int select_fired(const std::vector<char>& reported) const {
    const auto& gl = sys_.phase(phase_).guards();
    int failure = -1, transition = -1;
    for (std::size_t i = 0; i < gl.size(); ++i) {
      if (masked_[i]) continue;
      const Guard& g = sys_.guard(gl[i]);
      bool at_zero = reported[i] != 0;
      if (!at_zero) {
        const double h = g.value(x_, p_);
        at_zero = sign_[i] == 0.0 ? std::abs(h) <= opt_.guard_tol : sign_[i] * h <= opt_.guard_tol;
      }
      if (!at_zero) continue;
      if (g.is_failure()) {
        if (failure < 0) failure = gl[i];
      } else if (transition < 0) {
        transition = gl[i];
      }
    }
    return failure >= 0 ? failure : transition;
  }

  [[noreturn]] void timeout() {
    const Phase& ph = sys_.phase(phase_);
    StrideError::raise(ph.timeout_status(),
                       "phase '" + ph.name() + "' exceeded max_phase_time = " +
                           std::to_string(opt_.max_phase_time) + " s without an event",
                       ph.name(), t_, x_);
  }

  int advance() {
    // An event exactly at t_final leaves nothing to integrate (and a stop time equal to
    // the start time is an error for CVODES/ARKODE): t_final is reached.
    if (t_ >= t_final_) return -1;
    return sys_.phase(phase_).has_closed_form() ? advance_closed_form() : advance_ode();
  }

  int advance_ode() {
    const Phase& ph = sys_.phase(phase_);
    const auto& gl = ph.guards();
    const int nroots = sys_.max_guards_per_phase();
    const int ny = nx_ * (1 + nc_);
    OdeSolver& solver = ws_.solver(opt_.integrator, ny, nroots);
    Mat Sp;
    if (sens_) Sp = S_.middleRows(nx_, np_);
    PhaseOde ode(sys_, ph, p_, sens_ ? &Sp : nullptr, masked_, sign_, nroots, opt_.guard_tol, ws_);
    Vec y(ny);
    std::vector<int> dirs(static_cast<std::size_t>(nroots), 0), found(static_cast<std::size_t>(nroots), 0);
    const double t_limit = t_ + opt_.max_phase_time;
    const double t_stop = std::min(t_limit, t_final_);
    for (;;) {
      y.head(nx_) = x_;
      if (sens_) Eigen::Map<Mat>(y.data() + nx_, nx_, nc_) = S_.topRows(nx_);
      for (std::size_t i = 0; i < gl.size(); ++i)
        dirs[i] = masked_[i] ? 1 : -1;
      try {
        solver.start(ode, t_, y.data(), dirs.data(), t_stop, opt_.rtol, opt_.atol, opt_.max_steps,
                     opt_.max_step, opt_.sensitivity_error_control ? ny : nx_);
        OdeStop stop;
        double t_prev = t_;
        for (;;) {
          double tr = t_;
          stop = solver.advance(traj_ != nullptr, tr, y.data());
          if (traj_) {
            // One-step mode: the backends count max_steps per call, so count here.
            if (stop == OdeStop::kStep && solver.steps() >= opt_.max_steps)
              StrideError::raise(StrideStatus::kIntegratorFailure,
                                 "more than max_steps = " + std::to_string(opt_.max_steps) +
                                     " steps in one phase",
                                 "", tr, Vec(y.head(nx_)));
            record_dense(solver, t_prev, tr, y);
          }
          t_prev = tr;
          t_ = tr;
          if (stop != OdeStop::kStep) break;
        }
        x_ = y.head(nx_);
        if (sens_) S_.topRows(nx_) = Eigen::Map<const Mat>(y.data() + nx_, nx_, nc_);
        if (stop == OdeStop::kStopTime) {
          if (t_stop < t_limit) return -1;
          timeout();
        }
        solver.root_info(found.data());
      } catch (const StrideError& e) {
        if (e.phase().empty())
          StrideError::raise(e.status(), e.what(), ph.name(), t_, x_);
        throw;
      }
      std::vector<char> reported(gl.size(), 0);
      bool any = false;
      for (std::size_t i = 0; i < gl.size(); ++i) {
        if (!found[i]) continue;
        if (masked_[i]) {
          masked_[i] = 0;
          if (sign_[i] == 0.0) sign_[i] = sys_.guard(gl[i]).value(x_, p_) > 0.0 ? 1.0 : -1.0;
        } else {
          reported[i] = 1;
          any = true;
        }
      }
      if (any) {
        const int g = select_fired(reported);
        if (g >= 0) return g;
      }
      // Only masks changed: restart the integration with the updated masks.
    }
  }

  /// Appends a trajectory sample; throws once max_samples would be exceeded.
  void push_sample(double t, const Vec& x) {
    if (static_cast<long>(traj_->t.size()) >= opt_.max_samples)
      throw InvalidArgument("dense_dt", "the trajectory would exceed max_samples = " +
                                            std::to_string(opt_.max_samples) +
                                            " samples; use a larger dense_dt (now " +
                                            std::to_string(opt_.dense_dt) + " s)");
    traj_->push(t, x, phase_);
  }

  void record_dense(OdeSolver& solver, double t0, double t1, const Vec& y) {
    if (opt_.dense_dt > 0.0) {
      Vec yi(y.size());
      // Sample times k dense_dt with an integer k: no accumulated rounding, and
      // every iteration advances.
      for (double k = std::floor(t0 / opt_.dense_dt) + 1.0;; k += 1.0) {
        const double tk = k * opt_.dense_dt;
        if (!(tk < t1)) break;
        if (tk <= t0) continue;
        solver.interpolate(tk, yi.data());
        push_sample(tk, yi.head(nx_));
      }
    }
    push_sample(t1, y.head(nx_));
  }

  int advance_closed_form() {
    const Phase& ph = sys_.phase(phase_);
    const auto& gl = ph.guards();
    const Vec x0 = x_;
    const double t0 = t_;
    const double t_limit = t0 + opt_.max_phase_time;
    const double span = std::min(t_limit, t_final_) - t0;
    Vec xt(nx_), f(nx_), hx(nx_), hp(np_);
    double t_first = kInf;
    std::vector<double> t_cross(gl.size(), kInf), t_unmask(gl.size(), 0.0);
    for (std::size_t i = 0; i < gl.size(); ++i) {
      const Guard& g = sys_.guard(gl[i]);
      const double M = ph.guard_curvature_bound(g, x0, p_, span);
      // The guard fires when s h decreases through zero (sign_ from enter_phase).
      double s = sign_[i];
      auto F = [&](double tau, double& v, double& dv) {
        ph.flow(tau, x0, p_, xt);
        ph.vector_field(xt, p_, f);
        g.gradient(xt, p_, hx, hp);
        v = s * g.value(xt, p_);
        dv = s * hx.dot(f);
      };
      double start = 0.0;
      if (masked_[i]) {
        // Wait until s*h has risen above guard_tol.
        // Wait until s h (|h| for an "either" guard at zero) has risen above guard_tol.
        const double s_mask = s;
        auto G = [&](double tau, double& v, double& dv) {
          ph.flow(tau, x0, p_, xt);
          ph.vector_field(xt, p_, f);
          g.gradient(xt, p_, hx, hp);
          const double h = g.value(xt, p_);
          const double sg = s_mask == 0.0 ? (h >= 0.0 ? 1.0 : -1.0) : s_mask;
          v = opt_.guard_tol - sg * h;
          dv = -sg * hx.dot(f);
        };
        double v, dv;
        G(0.0, v, dv);
        if (v > 0.0) start = first_zero(G, 0.0, span, M);
        t_unmask[i] = start;
        if (!std::isfinite(start)) continue;
        if (s == 0.0) {
          ph.flow(start, x0, p_, xt);
          s = g.value(xt, p_) >= 0.0 ? 1.0 : -1.0;
          sign_[i] = s;
        }
      }
      double v, dv;
      F(start, v, dv);
      const double tc = v > 0.0 ? first_zero(F, start, span, M) : start;
      t_cross[i] = tc;
      t_first = std::min(t_first, tc);
    }
    const double t_end = std::isfinite(t_first) ? t_first : span;
    if (traj_) {
      const double dt = opt_.dense_dt > 0.0 ? opt_.dense_dt : std::max(span, 1e-3) / 50.0;
      for (double k = 1.0;; k += 1.0) {
        const double tk = k * dt;
        if (!(tk < t_end)) break;
        ph.flow(tk, x0, p_, xt);
        push_sample(t0 + tk, xt);
      }
    }
    ph.flow(t_end, x0, p_, xt);
    if (sens_) {
      Mat Dx(nx_, nx_), Dp(nx_, np_);
      ph.flow_jacobians(t_end, x0, p_, Dx, Dp);
      Mat Sx = Dx * S_.topRows(nx_) + Dp * S_.middleRows(nx_, np_);
      S_.topRows(nx_) = Sx;
    }
    x_ = xt;
    t_ = t0 + t_end;
    if (traj_) traj_->push(t_, x_, phase_);
    if (!std::isfinite(t_first)) {
      if (t0 + span < t_limit) return -1;
      timeout();
    }
    std::vector<char> reported(gl.size(), 0);
    for (std::size_t i = 0; i < gl.size(); ++i)
      if (t_cross[i] <= t_first + 1e-13) reported[i] = 1;
    for (std::size_t i = 0; i < gl.size(); ++i)
      if (reported[i] || t_unmask[i] <= t_end) masked_[i] = 0;
    return select_fired(reported);
  }

  const HybridSystem& sys_;
  const StridePolicy* policy_;
  const Section* section_;
  const SimulationOptions& opt_;
  Workspace& ws_;
  Trajectory* traj_;
  int nx_, np_, nth_, nc_ = 0;
  bool sens_ = false;
  int phase_ = 0;
  double t_ = 0.0, t_final_ = kInf;
  Vec x_, p_, theta_;
  Mat S_;
  std::vector<char> masked_;
  std::vector<double> sign_;  ///< per watched guard: it fires when sign * h decreases through 0
  SimulationResult res_;
};

}  // namespace

SimulationResult simulate(const HybridSystem& system, const StridePolicy* policy,
                          const Section* section, int phase0, const Vec& x0, const Vec& q0,
                          const Mat* S0, double t_final, const SimulationOptions& options,
                          Workspace& workspace, Trajectory* trajectory) {
  options.validate();
  Run run(system, policy, section, options, workspace, trajectory);
  try {
    return run.go(phase0, x0, q0, S0, t_final);
  } catch (const StrideError& e) {
    // Failures raised below the event loop (e.g. in a model's vector field)
    // get the phase, time and state here.
    if (e.phase().empty() && phase0 >= 0 && phase0 < system.num_phases())
      StrideError::raise(e.status(), e.what(), system.phase(run.phase()).name(), run.time(),
                         run.state());
    throw;
  }
}

Mat saltation_matrix(const HybridSystem& system, int guard, int phase, const Vec& x, const Vec& p) {
  const int nx = system.num_states(), np = system.num_p();
  const Guard& g = system.guard(guard);
  const int target = g.target_phase(phase);
  if (target < 0) throw InvalidArgument("guard", "has no target phase");
  Vec fm(nx), fpl(nx), hx(nx), hp(np), xp(nx), pp(np);
  system.phase(phase).vector_field(x, p, fm);
  g.gradient(x, p, hx, hp);
  g.reset(x, p, xp, pp);
  system.phase(target).vector_field(xp, pp, fpl);
  Mat D(nx + np, nx + np);
  g.reset_jacobian(x, p, D);
  const double hdot = hx.dot(fm);
  // Variation of the event point: [dx; dp] -> [dx + f^- tau; dp], tau = -(hx.dx + hp.dp)/hdot.
  Mat E = Mat::Identity(nx + np, nx + np);
  Vec grad(nx + np);
  grad << hx, hp;
  E.topRows(nx) -= fm * grad.transpose() / hdot;
  Mat Xi = D * E;
  Xi.topRows(nx) += fpl * grad.transpose() / hdot;
  return Xi;
}

}  // namespace stridemap
