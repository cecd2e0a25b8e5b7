#include "stridemap/hybrid/simulator.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <memory>
#include <utility>

#include "stridemap/core/multiversion.hpp"
#include "stridemap/core/sincos.hpp"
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

std::size_t Workspace::next_scratch_id() {
  static std::atomic<std::size_t> next{0};
  return next.fetch_add(1);
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// Resizes a vector or matrix only when its shape changes (Eigen's resize keeps
/// the storage when the size is unchanged): no allocation once warm.
inline void shape(Vec& v, Eigen::Index n) { v.resize(n); }
inline void shape(Mat& m, Eigen::Index r, Eigen::Index c) { m.resize(r, c); }

/// Working memory of one simulation, kept in the Workspace between calls.
struct RunMemory {
  Vec x, p, theta;
  Mat S;
  // events, resets and policies
  Vec f, f_plus, hx, hp, tau, xp, pp;
  Mat D, DS, px, ppp, pth, Sp_new;
  // ODE phases
  Mat Sp, fx, fp;
  Vec y, hx_rate, hp_rate;
  std::vector<int> dirs, found, active;
  // closed-form phases
  Vec x0, xt, ft, hxt, hpt;
  Mat Dx, Dp, Sx;
  std::vector<double> t_cross, t_unmask, bound, v0, dv0;
  std::vector<std::pair<double, int>> order;
  // guard bookkeeping of the current phase (idle: an unwatched marker guard)
  std::vector<char> masked, reported, idle;
  std::vector<int> trig;  // Guard::trig_state() per slot
  std::vector<const Guard*> guard;  // the guard of each slot
  std::vector<double> sign;
  Vec dense;
  // marker crossings recorded for a trajectory (time, slot) and their states
  std::vector<std::pair<double, int>> marks;
  Vec mark_x, mark_xb;
  bool busy = false;
};

/// dS = f_x S + f_p S_p for S (N x nc, column-major), f_x (N x N), and the
/// nonzero rows `active` of S_p (np x nc); N fixed at compile time, so that the
/// small products are unrolled and vectorised (a general product's dispatch
/// costs more than the arithmetic at these sizes).
/// The rows r >= Q of dS = f_x S + f_p S_p for N x nc blocks (column-major);
/// rows r < Q are kinematic (f_r = x_{Q + r}): dS_r = S_{Q + r}. With Positions,
/// those rows of f_x are zero beyond the first Q columns
/// (Phase::forces_depend_on_positions_only) and the sum skips them.
template <int N, int Q, bool Positions = false>
__attribute__((always_inline)) inline void variational_rhs_n(
    int nc, const double* __restrict fx, const double* __restrict fp, const std::vector<int>& active,
    const Mat& Sp, const double* __restrict S, double* __restrict dS) {
  constexpr int R = N - Q;
  constexpr int K = Positions ? Q : N;
  for (int c = 0; c < nc; ++c) {
    const double* s = S + c * N;
    double* out = dS + c * N;
    for (int r = 0; r < Q; ++r) out[r] = s[Q + r];
    double d[R] = {};
    for (int k = 0; k < K; ++k) {
      const double a = s[k];
      for (int r = 0; r < R; ++r) d[r] += fx[k * N + Q + r] * a;
    }
    for (int j : active) {
      const double a = Sp(j, c);
      for (int r = 0; r < R; ++r) d[r] += fp[j * N + Q + r] * a;
    }
    for (int r = 0; r < R; ++r) out[Q + r] = d[r];
  }
}

STRIDEMAP_MULTIVERSION void variational_rhs(int nx, int nq, bool positions, int nc, const double* fx,
                                            const double* fp, const std::vector<int>& active, const Mat& Sp,
                                            const double* S, double* dS) {
  // Fixed sizes for the built-in models: (states, kinematic rows[, forces of the positions only]).
  if (nx == 6 && nq == 3 && positions) return variational_rhs_n<6, 3, true>(nc, fx, fp, active, Sp, S, dS);
  if (nx == 6 && nq == 3) return variational_rhs_n<6, 3>(nc, fx, fp, active, Sp, S, dS);
  if (nx == 4 && nq == 2) return variational_rhs_n<4, 2>(nc, fx, fp, active, Sp, S, dS);
  if (nx == 8 && nq == 3) return variational_rhs_n<8, 3>(nc, fx, fp, active, Sp, S, dS);
  if (nx == 6 && nq == 0) return variational_rhs_n<6, 0>(nc, fx, fp, active, Sp, S, dS);
  if (nx == 4 && nq == 0) return variational_rhs_n<4, 0>(nc, fx, fp, active, Sp, S, dS);
  if (nx == 8 && nq == 0) return variational_rhs_n<8, 0>(nc, fx, fp, active, Sp, S, dS);
  Eigen::Map<const Mat> Fx(fx, nx, nx), Sx(S, nx, nc);
  Eigen::Map<Mat> D(dS, nx, nc);
  D.noalias() = Fx.lazyProduct(Sx);
  Eigen::Map<const Mat> Fp(fp, nx, Sp.rows());
  for (int j : active) D.noalias() += Fp.col(j) * Sp.row(j);
}

/// The ODE of one phase: the state and, optionally, its variational system
/// y = [x; vec(S_x)] with S_x of size nx x ncols (column-major),
///   d/dt S_x = f_x S_x + f_p S_p,
/// where S_p (constant in the phase) has its nonzero rows listed in `active`.
class PhaseOde final : public OdeProblem {
 public:
  PhaseOde(const HybridSystem& sys, const Phase& phase, const Vec& p, int nc, RunMemory& m,
           int nroots, double tol, Workspace& ws, bool check_in_rhs)
      : ws_(ws),
        sys_(sys),
        phase_(phase),
        kernel_(phase.field_kernel()),
        pd_(p.data()),
        check_in_rhs_(check_in_rhs),
        p_(p),
        m_(m),
        fx_(m.fx),
        fp_(m.fp),
        hx_(m.hx_rate),
        hp_(m.hp_rate),
        nx_(sys.num_states()),
        nq_(std::min(std::max(phase.kinematic_rows(), 0), sys.num_states() / 2)),
        positions_(nq_ > 0 && 2 * nq_ == nx_ && phase.forces_depend_on_positions_only()),
        nc_(nc),
        nroots_(nroots),
        tol_(tol) {}

  void rhs(double t, const double* y, double* ydot) override {
    ws_.poll();
    if (kernel_ != nullptr) {
      kernel_(phase_, y, pd_, ydot);
    } else {
      VRef xd(Eigen::Map<Vec>(ydot, nx_));
      phase_.vector_field(CRef(Eigen::Map<const Vec>(y, nx_)), p_, xd);
    }
    if (check_in_rhs_) check_rhs(t, y, ydot);
    if (nc_ > 0) {
      const CRef x(Eigen::Map<const Vec>(y, nx_));
      // f_x S_x + f_p S_p as nc directional derivatives where the phase gives them and
      // there are fewer columns than Jacobian columns to form (nx + active).
      if (nc_ <= nx_ + static_cast<int>(m_.active.size()) &&
          phase_.variational_product(x, p_, nc_, y + nx_, m_.Sp, m_.active, ydot + nx_))
        return;
      phase_.jacobians_for_columns(x, p_, m_.active, fx_, fp_);
      variational_rhs(nx_, nq_, positions_, nc_, m_.fx.data(), m_.fp.data(), m_.active, m_.Sp, y + nx_,
                      ydot + nx_);
    }
  }

  /// A non-finite vector field ends the stride (an integrator failure).
  void check_rhs(double, const double* y, const double* ydot) override {
    double sum = 0.0;  // any NaN or infinity makes the sum non-finite
    for (int i = 0; i < nx_; ++i) sum += ydot[i];
    if (!std::isfinite(sum))
      StrideError::raise(StrideStatus::kIntegratorFailure,
                         "non-finite vector field in phase " + phase_.name(), "", 0.0,
                         Vec(Eigen::Map<const Vec>(y, nx_)));
  }

  void roots(double, const double* y, double* g) override {
    const CRef x(Eigen::Map<const Vec>(y, nx_));
    for (int i = 0; i < nroots_; ++i) g[i] = root_value(i, x);
  }

  double root(int i, double, const double* y, double*) override {
    return root_value(i, CRef(Eigen::Map<const Vec>(y, nx_)));
  }

  bool root_rates(double, const double* y, const double* ydot, double* gdot) override {
    const CRef x(Eigen::Map<const Vec>(y, nx_));
    const CRef f(Eigen::Map<const Vec>(ydot, nx_));
    const auto& guards = phase_.guards();
    for (int i = 0; i < nroots_; ++i) {
      if (i < static_cast<int>(guards.size()) && !m_.idle[static_cast<std::size_t>(i)]) {
        const auto si = static_cast<std::size_t>(i);
        const Guard& g = *m_.guard[si];
        double h, hdot;
        g.value_and_rate(x, p_, f, h, hdot, hx_, hp_);
        double s = m_.sign[si];
        if (s == 0.0 && m_.masked[si]) s = h >= 0.0 ? 1.0 : -1.0;  // d|h|/dt
        gdot[i] = s * hdot;
      } else {
        gdot[i] = 0.0;
      }
    }
    return true;
  }

  bool roots_and_rates(double, const double* y, const double* ydot, double* g,
                       double* gdot) override {
    const CRef x(Eigen::Map<const Vec>(y, nx_));
    const CRef f(Eigen::Map<const Vec>(ydot, nx_));
    const auto& guards = phase_.guards();
    // The guards that share a state angle get its sine and cosine from one sincos.
    int angle = -1;
    double sn = 0.0, c = 1.0;
    for (int i = 0; i < nroots_; ++i) {
      if (i >= static_cast<int>(guards.size()) || m_.idle[static_cast<std::size_t>(i)]) {
        g[i] = 1.0;
        gdot[i] = 0.0;
        continue;
      }
      const auto si = static_cast<std::size_t>(i);
      const Guard& gi = *m_.guard[si];
      double h, hdot;
      const int a = m_.trig[si];
      if (a >= 0 && a < nx_) {
        if (a != angle) {
          sincos(y[a], sn, c);
          angle = a;
        }
        gi.value_and_rate_trig(x, p_, f, sn, c, h, hdot);
      } else {
        gi.value_and_rate(x, p_, f, h, hdot, hx_, hp_);
      }
      double s = m_.sign[si];
      if (m_.masked[si]) {
        if (s == 0.0) s = h >= 0.0 ? 1.0 : -1.0;  // |h| and d|h|/dt
        g[i] = s * h - tol_;
      } else {
        g[i] = s * h;
      }
      gdot[i] = s * hdot;
    }
    return true;
  }

  bool is_mask(int i) const override {
    return i < static_cast<int>(phase_.guards().size()) && m_.masked[static_cast<std::size_t>(i)];
  }

  bool unmask(int i, double, const double* y) override {
    const auto si = static_cast<std::size_t>(i);
    m_.masked[si] = 0;
    if (m_.sign[si] == 0.0) {
      const double h = m_.guard[si]->value(CRef(Eigen::Map<const Vec>(y, nx_)), p_);
      m_.sign[si] = h > 0.0 ? 1.0 : -1.0;
    }
    return true;
  }

  int root_dependence() const override { return nx_; }

 private:
  /// Root functions are the signed guard values s h, which fire decreasing
  /// through zero; a masked guard watches s h (|h| while the side of an
  /// "either" guard is unknown) rising through +tol instead. Slots beyond the
  /// phase's guards, and idle markers, are constant.
  double root_value(int i, const CRef& x) const {
    const auto& guards = phase_.guards();
    if (i >= static_cast<int>(guards.size())) return 1.0;
    const auto si = static_cast<std::size_t>(i);
    if (m_.idle[si]) return 1.0;
    const double h = m_.guard[si]->value(x, p_);
    const double s = m_.sign[si];
    return m_.masked[si] ? (s == 0.0 ? std::abs(h) : s * h) - tol_ : s * h;
  }

  Workspace& ws_;
  const HybridSystem& sys_;
  const Phase& phase_;
  const Phase::FieldKernel kernel_;
  const double* pd_;
  bool check_in_rhs_;  // the SUNDIALS backends do not call check_rhs()
  const CRef p_;  // views built once per phase: Eigen::Ref construction is not free
  RunMemory& m_;
  MRef fx_, fp_;
  VRef hx_, hp_;
  int nx_, nq_;
  bool positions_;  ///< Phase::forces_depend_on_positions_only(), for a state of size 2 nq_
  int nc_, nroots_;
  double tol_;
};

/// The running simulation: state, sensitivities and the event loop. All
/// working memory is in RunMemory; the result is written into `out`.
class Run {
 public:
  Run(const HybridSystem& sys, const StridePolicy* policy, const Section* section,
      const SimulationOptions& opt, Workspace& ws, Trajectory* traj, RunMemory& mem,
      SimulationResult& out)
      : sys_(sys),
        policy_(policy),
        section_(section),
        opt_(opt),
        ws_(ws),
        traj_(traj),
        m_(mem),
        out_(out),
        nx_(sys.num_states()),
        np_(sys.num_p()),
        nth_(policy ? policy->num_parameters() : 0) {}

  int phase() const { return phase_; }
  double time() const { return t_; }
  const Vec& state() const { return m_.x; }

  void go(int phase0, const Vec& x0, const Vec& q0, const Mat* S0, double t_final) {
    if (phase0 < 0 || phase0 >= sys_.num_phases()) throw InvalidArgument("phase", "out of range");
    if (x0.size() != nx_) throw InvalidArgument("x0", "expected size " + std::to_string(nx_));
    if (q0.size() != np_ + nth_)
      throw InvalidArgument("q0", "expected size " + std::to_string(np_ + nth_));
    if (S0 && S0->rows() != nx_ + np_ + nth_)
      throw InvalidArgument("S0", "expected " + std::to_string(nx_ + np_ + nth_) + " rows");
    if (!(t_final > 0.0)) throw InvalidArgument("t_final", "must be > 0");
    phase_ = phase0;
    if (!x0.allFinite() || !q0.allFinite())
      StrideError::raise(StrideStatus::kInvalidState, "non-finite initial state or parameters",
                         sys_.phase(phase_).name(), 0.0, x0);
    sens_ = S0 != nullptr;
    nc_ = sens_ ? static_cast<int>(S0->cols()) : 0;
    allocate();
    m_.x = x0;
    m_.p = q0.head(np_);
    m_.theta = q0.tail(nth_);
    if (sens_) m_.S = *S0;
    t_ = 0.0;
    t_final_ = t_final;
    out_.phases.clear();
    out_.phases.push_back(phase_);
    nrec_ = 0;
    if (traj_) traj_->push(t_, m_.x, phase_);

    if (policy_ && policy_->acts_on(kStrideStart)) apply_policy(kStrideStart, phase_);
    int immediate = enter_phase();
    int nevents = 0;
    for (;;) {
      ws_.poll();
      const int fired = immediate >= 0 ? immediate : advance();
      immediate = -1;
      if (fired < 0) return finish(false);  // t_final reached
      const Guard& g = sys_.guard(fired);
      if (g.is_failure())
        StrideError::raise(g.failure(), "guard '" + g.name() + "' fired",
                           sys_.phase(phase_).name(), t_, m_.x);
      event_time_sensitivity(g);
      EventRecord& rec = record();
      rec.guard = fired;
      rec.from_phase = phase_;
      rec.to_phase = -1;
      rec.t = t_;
      rec.x = m_.x;
      rec.p = m_.p;
      if (sens_) {
        rec.S = m_.S;
        rec.dt = m_.tau;
      } else {
        rec.S.resize(0, 0);
        rec.dt.resize(0);
      }
      if (ends_stride(fired)) return finish(true);
      const int target = g.target_phase(phase_);
      if (target < 0 || target >= sys_.num_phases())
        throw std::logic_error("guard " + g.name() + " has no target phase from " +
                               sys_.phase(phase_).name());
      apply_reset(g);
      if (policy_ && policy_->acts_on(fired)) apply_policy(fired, target);
      if (!m_.x.allFinite() || !m_.p.allFinite())
        StrideError::raise(StrideStatus::kInvalidState,
                           "non-finite state after the reset of guard '" + g.name() + "'",
                           sys_.phase(phase_).name(), t_, m_.x);
      if (sens_) {
        sys_.phase(target).vector_field(m_.x, m_.p, m_.f_plus);
        m_.S.topRows(nx_).noalias() -= m_.f_plus * m_.tau.transpose();
      }
      rec.to_phase = target;
      if (++nevents > opt_.max_events)
        StrideError::raise(StrideStatus::kSectionNotReached,
                           "more than max_events = " + std::to_string(opt_.max_events) +
                               " events without reaching the section",
                           sys_.phase(phase_).name(), t_, m_.x);
      if (target != phase_) {
        phase_ = target;
        out_.phases.push_back(phase_);
        immediate = enter_phase();
      } else {
        // A no-op event (e.g. an apex that is not the section yet): mask the
        // guard until it has become positive again.
        const auto& gl = sys_.phase(phase_).guards();
        m_.masked[static_cast<std::size_t>(std::find(gl.begin(), gl.end(), fired) - gl.begin())] = 1;
      }
      if (traj_) traj_->push(t_, m_.x, phase_);
    }
  }

 private:
  /// Shapes every buffer for this system, policy and number of sensitivity
  /// columns (a no-op when the shapes are those of the previous run).
  void allocate() {
    const int nq = np_ + nth_;
    shape(m_.x, nx_);
    shape(m_.p, np_);
    shape(m_.theta, nth_);
    shape(m_.S, sens_ ? nx_ + nq : 0, nc_);
    shape(m_.f, nx_);
    shape(m_.f_plus, nx_);
    shape(m_.hx, nx_);
    shape(m_.hp, np_);
    shape(m_.tau, nc_);
    shape(m_.xp, nx_);
    shape(m_.pp, np_);
    shape(m_.x0, nx_);
    shape(m_.xt, nx_);
    shape(m_.mark_x, nx_);
    shape(m_.mark_xb, nx_);
    shape(m_.ft, nx_);
    shape(m_.hxt, nx_);
    shape(m_.hpt, np_);
    shape(m_.hx_rate, nx_);
    shape(m_.hp_rate, np_);
    if (sens_) {
      shape(m_.D, nx_ + np_, nx_ + np_);
      shape(m_.DS, nx_ + np_, nc_);
      shape(m_.px, np_, nx_);
      shape(m_.ppp, np_, np_);
      shape(m_.pth, np_, nth_);
      shape(m_.Sp_new, np_, nc_);
      shape(m_.Sp, np_, nc_);
      shape(m_.fx, nx_, nx_);
      shape(m_.fp, nx_, np_);
      shape(m_.Dx, nx_, nx_);
      shape(m_.Dp, nx_, np_);
      shape(m_.Sx, nx_, nc_);
    }
    shape(m_.y, nx_ * (1 + nc_));
    const auto nr = static_cast<std::size_t>(sys_.max_guards_per_phase());
    m_.dirs.resize(nr);
    m_.found.resize(nr);
    m_.reported.resize(nr);
    m_.masked.resize(nr);
    m_.idle.resize(nr);
    m_.trig.resize(nr);
    m_.guard.resize(nr);
    m_.sign.resize(nr);
    m_.t_cross.resize(nr);
    m_.t_unmask.resize(nr);
    m_.bound.resize(nr);
    m_.v0.resize(nr);
    m_.dv0.resize(nr);
    if (m_.order.capacity() < nr) m_.order.reserve(nr);
    if (m_.active.capacity() < static_cast<std::size_t>(np_)) m_.active.reserve(static_cast<std::size_t>(np_));
  }

  /// The next event record of the result, reusing an existing one.
  EventRecord& record() {
    if (nrec_ < out_.events.size()) return out_.events[nrec_++];
    out_.events.emplace_back();
    ++nrec_;
    return out_.events.back();
  }

  bool ends_stride(int guard) const {
    if (!section_ || guard != section_->end_guard()) return false;
    const auto& ep = section_->end_phases();
    if (std::find(ep.begin(), ep.end(), phase_) == ep.end()) return false;
    return section_->accepts(m_.x, m_.p);
  }

  void finish(bool reached) {
    out_.events.resize(nrec_);
    out_.reached_section = reached;
    out_.t = t_;
    out_.phase = phase_;
    out_.x = m_.x;
    out_.q.resize(np_ + nth_);
    out_.q.head(np_) = m_.p;
    out_.q.tail(nth_) = m_.theta;
    if (sens_) {
      out_.S = m_.S;
      if (reached)
        out_.dt = m_.tau;
      else
        out_.dt.resize(0);
    } else {
      out_.S.resize(0, 0);
      out_.dt.resize(0);
    }
    if (traj_ && (traj_->t.empty() || traj_->t.back() != t_)) traj_->push(t_, m_.x, phase_);
  }

  /// dt*/dw for guard g at the current event, into m_.tau; also turns S_x into
  /// the variation of the event point, S_x + f^- dt*/dw.
  void event_time_sensitivity(const Guard& g) {
    if (!sens_) return;
    sys_.phase(phase_).vector_field(m_.x, m_.p, m_.f);
    g.gradient(m_.x, m_.p, m_.hx, m_.hp);
    const double hdot = m_.hx.dot(m_.f);
    if (!(std::abs(hdot) > 1e-12 * (m_.hx.norm() * m_.f.norm() + 1e-300)))
      StrideError::raise(StrideStatus::kIntegratorFailure,
                         "grazing event: guard '" + g.name() + "' is tangent to the flow",
                         sys_.phase(phase_).name(), t_, m_.x);
    m_.tau.noalias() = m_.S.topRows(nx_).transpose() * m_.hx;
    m_.tau.noalias() += m_.S.middleRows(nx_, np_).transpose() * m_.hp;
    m_.tau /= -hdot;
    m_.S.topRows(nx_).noalias() += m_.f * m_.tau.transpose();
  }

  void apply_reset(const Guard& g) {
    if (sens_) {
      g.reset_jacobian(m_.x, m_.p, m_.D);
      m_.DS.noalias() = m_.D * m_.S.topRows(nx_ + np_);
      m_.S.topRows(nx_ + np_) = m_.DS;
    }
    g.reset(m_.x, m_.p, m_.xp, m_.pp);
    m_.x = m_.xp;
    m_.p = m_.pp;
  }

  void apply_policy(int event, int phase) {
    if (sens_) {
      policy_->apply_jacobian(event, phase, m_.x, m_.p, m_.theta, m_.px, m_.ppp, m_.pth);
      m_.Sp_new.noalias() = m_.px * m_.S.topRows(nx_);
      m_.Sp_new.noalias() += m_.ppp * m_.S.middleRows(nx_, np_);
      if (nth_ > 0) m_.Sp_new.noalias() += m_.pth * m_.S.bottomRows(nth_);
      m_.S.middleRows(nx_, np_) = m_.Sp_new;
    }
    policy_->apply(event, phase, m_.x, m_.p, m_.theta, m_.pp);
    m_.p = m_.pp;
  }

  /// Whether guard @p guard is an idle marker in the current phase: a marker
  /// (Guard::is_marker) that neither ends the stride here nor is acted on by the
  /// policy, so that its event would only split the phase. A run that records a
  /// trajectory records the crossings of its idle markers (plots show the apexes)
  /// without watching them: see record_markers(); the integration, and so the
  /// stride, is bitwise the one of a run without a trajectory.
  bool idle_marker(int guard) const {
    if (!sys_.guard(guard).is_marker()) return false;
    if (policy_ && policy_->acts_on(guard)) return false;
    if (section_ && guard == section_->end_guard()) {
      const auto& ep = section_->end_phases();
      if (std::find(ep.begin(), ep.end(), phase_) != ep.end()) return false;
    }
    return true;
  }

  /// Computes the guard masks on entering phase_ and returns a guard that fires
  /// at once (or -1).
  int enter_phase() {
    const Phase& ph = sys_.phase(phase_);
    const auto& gl = ph.guards();
    std::fill(m_.masked.begin(), m_.masked.end(), 0);
    std::fill(m_.sign.begin(), m_.sign.end(), 1.0);
    ph.vector_field(m_.x, m_.p, m_.f);
    const double tol = opt_.guard_tol;
    int failure = -1, transition = -1;
    for (std::size_t i = 0; i < gl.size(); ++i) {
      m_.idle[i] = idle_marker(gl[i]) ? 1 : 0;
      m_.guard[i] = &sys_.guard(gl[i]);
      if (m_.idle[i]) continue;
      const Guard& g = sys_.guard(gl[i]);
      m_.trig[i] = g.trig_state();
      const double h = g.value(m_.x, m_.p);
      if (!std::isfinite(h))
        StrideError::raise(StrideStatus::kInvalidState, "guard '" + g.name() + "' is not finite",
                           ph.name(), t_, m_.x);
      // Signed value s h: the guard fires when s h decreases through zero.
      const int dir = static_cast<int>(g.direction());
      double s = dir < 0 ? 1.0 : -1.0;
      if (dir == 0) s = h > tol ? 1.0 : (h < -tol ? -1.0 : 0.0);
      m_.sign[i] = s;
      const double v = s == 0.0 ? 0.0 : s * h;
      if (g.is_failure()) {
        if (v <= 0.0 && failure < 0) failure = gl[i];
        continue;
      }
      if (v > tol) continue;
      g.gradient(m_.x, m_.p, m_.hx, m_.hp);
      const double hdot = m_.hx.dot(m_.f);
      const bool moving = s == 0.0 ? hdot != 0.0 : s * hdot < 0.0;
      if (std::abs(v) <= tol && moving) {
        if (transition < 0) transition = gl[i];
      } else {
        m_.masked[i] = 1;
      }
    }
    return failure >= 0 ? failure : transition;
  }

  /// Among the guards of the current phase that are at zero now, the one to
  /// fire: failures first, then in the phase's guard order; m_.reported marks
  /// the slots the root finder reported. A guard it did not report counts as at
  /// zero when it is at or past zero (s h <= 0), or within guard_tol of zero and
  /// moving towards it (s dh/dt < 0): a guard that has just risen out of its mask
  /// (s h = guard_tol, rising) is not at zero.
  int select_fired() {
    const Phase& ph = sys_.phase(phase_);
    const auto& gl = ph.guards();
    int failure = -1, transition = -1;
    bool have_f = false;
    for (std::size_t i = 0; i < gl.size(); ++i) {
      if (m_.masked[i] || m_.idle[i]) continue;
      const Guard& g = sys_.guard(gl[i]);
      bool at_zero = m_.reported[i] != 0;
      if (!at_zero) {
        const double h = g.value(m_.x, m_.p), s = m_.sign[i];
        if (s == 0.0) {
          at_zero = std::abs(h) <= opt_.guard_tol;
        } else if (s * h <= 0.0) {
          at_zero = true;
        } else if (s * h <= opt_.guard_tol) {
          if (!have_f) {
            ph.vector_field(m_.x, m_.p, m_.f);
            have_f = true;
          }
          g.gradient(m_.x, m_.p, m_.hx, m_.hp);
          at_zero = s * m_.hx.dot(m_.f) < 0.0;
        }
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
                       ph.name(), t_, m_.x);
  }

  int advance() {
    // An event exactly at t_final leaves nothing to integrate (and a stop time equal to
    // the start time is an error for the ODE backends): t_final is reached.
    if (t_ >= t_final_) return -1;
    return sys_.phase(phase_).has_closed_form() ? advance_closed_form() : advance_ode();
  }

  int advance_ode() {
    const Phase& ph = sys_.phase(phase_);
    const auto& gl = ph.guards();
    const int nroots = sys_.max_guards_per_phase();
    const int ny = nx_ * (1 + nc_);
    OdeSolver& solver = ws_.solver(opt_.integrator, ny, nroots);
    if (sens_) {
      // S_p is constant in the phase; only its nonzero rows enter f_p S_p.
      m_.Sp = m_.S.middleRows(nx_, np_);
      m_.active.clear();
      for (int j = 0; j < np_; ++j)
        if (!m_.Sp.row(j).isZero(0.0)) m_.active.push_back(j);
    }
    PhaseOde ode(sys_, ph, m_.p, nc_, m_, nroots, opt_.guard_tol, ws_,
                 opt_.integrator != IntegratorKind::kDop853);
    Vec& y = m_.y;
    const double t_limit = t_ + opt_.max_phase_time;
    const double t_stop = std::min(t_limit, t_final_);
    double first_step = 0.0;  // the backend's estimate on entering the phase
    for (;;) {
      y.head(nx_) = m_.x;
      if (sens_) Eigen::Map<Mat>(y.data() + nx_, nx_, nc_) = m_.S.topRows(nx_);
      // A mask that has already risen past guard_tol where the integration
      // (re)starts is armed now: the backends detect its rise only as a crossing.
      for (std::size_t i = 0; i < gl.size(); ++i) {
        if (!m_.masked[i]) continue;
        const double h = sys_.guard(gl[i]).value(m_.x, m_.p), s = m_.sign[i];
        if ((s == 0.0 ? std::abs(h) : s * h) > opt_.guard_tol) {
          m_.masked[i] = 0;
          if (s == 0.0) m_.sign[i] = h > 0.0 ? 1.0 : -1.0;
        }
      }
      std::fill(m_.dirs.begin(), m_.dirs.end(), 0);
      for (std::size_t i = 0; i < gl.size(); ++i) m_.dirs[i] = m_.masked[i] ? 1 : -1;
      try {
        solver.start(ode, t_, y.data(), m_.dirs.data(), t_stop, opt_.rtol, opt_.atol,
                     opt_.max_steps, opt_.max_step, opt_.sensitivity_error_control ? ny : nx_,
                     first_step);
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
        m_.x = y.head(nx_);
        if (sens_) m_.S.topRows(nx_) = Eigen::Map<const Mat>(y.data() + nx_, nx_, nc_);
        if (stop == OdeStop::kStopTime) {
          if (t_stop < t_limit) return -1;
          timeout();
        }
        solver.root_info(m_.found.data());
      } catch (const StrideError& e) {
        if (e.phase().empty()) StrideError::raise(e.status(), e.what(), ph.name(), t_, m_.x);
        throw;
      }
      bool any = false;
      for (std::size_t i = 0; i < gl.size(); ++i) {
        m_.reported[i] = 0;
        if (!m_.found[i]) continue;
        if (m_.masked[i]) {
          m_.masked[i] = 0;
          if (m_.sign[i] == 0.0)
            m_.sign[i] = sys_.guard(gl[i]).value(m_.x, m_.p) > 0.0 ? 1.0 : -1.0;
        } else {
          m_.reported[i] = 1;
          any = true;
        }
      }
      if (any) {
        const int g = select_fired();
        if (g >= 0) return g;
      }
      // Only masks changed: restart the integration with the updated masks. The
      // native backend goes on with the step size it had reached; the SUNDIALS
      // backends, the reference, start afresh with their own estimate.
      if (opt_.integrator == IntegratorKind::kDop853) first_step = solver.last_step();
    }
  }

  /// Appends a trajectory sample; throws once max_samples would be exceeded.
  void push_sample(double t, const Vec& x) {
    if (static_cast<long>(traj_->t.size()) >= opt_.max_samples) {
      // Every step end and every event is a sample; dense_dt adds samples between.
      const bool dense = opt_.dense_dt > 0.0;
      throw InvalidArgument(
          "max_samples",
          "the trajectory would exceed max_samples = " + std::to_string(opt_.max_samples) +
              " samples (one at every step and event" +
              (dense ? ", and every dense_dt = " + format_value(opt_.dense_dt) + " s" : std::string()) +
              "); use a larger max_samples" + (dense ? ", a larger dense_dt" : std::string()) +
              " or a shorter simulation");
    }
    traj_->push(t, x, phase_);
  }

  void record_dense(OdeSolver& solver, double t0, double t1, const Vec& y) {
    shape(m_.dense, y.size());
    auto state_at = [&](double t, Vec& x) {
      solver.interpolate(t, m_.dense.data());
      x = m_.dense.head(nx_);
    };
    record_markers(t0, t1, state_at);
    std::size_t next = 0;  // the next marker crossing to record, in time order
    if (opt_.dense_dt > 0.0) {
      // Sample times k dense_dt with an integer k: no accumulated rounding, and
      // every iteration advances.
      for (double k = std::floor(t0 / opt_.dense_dt) + 1.0;; k += 1.0) {
        const double tk = k * opt_.dense_dt;
        if (!(tk < t1)) break;
        if (tk <= t0) continue;
        next = push_markers_before(tk, next);
        solver.interpolate(tk, m_.dense.data());
        push_sample(tk, m_.dense.head(nx_));
      }
    }
    push_markers_before(t1, next);
    push_sample(t1, y.head(nx_));
  }

  /// The crossings of the idle markers of the current phase in (t0, t1], found on
  /// the state x(t) = state_at(t, x) (a step's dense output, or a closed-form
  /// flow), into m_.marks (time, slot), in time order. A crossing is a sign change
  /// of the signed value between the ends of a step (one crossing per marker and
  /// step: an apex cannot dip twice within one step of a flight), located by
  /// bisection to 1e-15 s. Only a run that records a trajectory looks for them.
  /// Event times are t_offset + t (a closed-form flow's time runs from the phase start).
  template <class StateAt>
  void record_markers(double t0, double t1, StateAt&& state_at, double t_offset = 0.0) {
    m_.marks.clear();
    if (!traj_ || !(t1 > t0)) return;
    const auto& gl = sys_.phase(phase_).guards();
    bool any = false;
    for (std::size_t i = 0; i < gl.size() && !any; ++i) any = m_.idle[i] != 0;
    if (!any) return;
    Vec& xa = m_.mark_x;
    state_at(t0, xa);
    for (std::size_t i = 0; i < gl.size(); ++i) {
      if (!m_.idle[i]) continue;
      const Guard& g = sys_.guard(gl[i]);
      const double ha = g.value(xa, m_.p);
      const int dir = static_cast<int>(g.direction());
      const double s = dir < 0 ? 1.0 : dir > 0 ? -1.0 : (ha >= 0.0 ? 1.0 : -1.0);
      if (!(s * ha > 0.0)) continue;
      state_at(t1, m_.mark_xb);
      if (!(s * g.value(m_.mark_xb, m_.p) <= 0.0)) continue;
      double lo = t0, hi = t1;
      for (int it = 0; it < 200 && hi - lo > 1e-15; ++it) {
        const double mid = 0.5 * (lo + hi);
        if (mid <= lo || mid >= hi) break;
        state_at(mid, m_.mark_xb);
        (s * g.value(m_.mark_xb, m_.p) > 0.0 ? lo : hi) = mid;
      }
      m_.marks.emplace_back(hi, static_cast<int>(i));
    }
    std::sort(m_.marks.begin(), m_.marks.end());
    for (auto& mk : m_.marks) {
      state_at(mk.first, m_.mark_xb);
      EventRecord& rec = record();
      rec.guard = gl[static_cast<std::size_t>(mk.second)];
      rec.from_phase = phase_;
      rec.to_phase = phase_;
      rec.t = t_offset + mk.first;
      rec.x = m_.mark_xb;
      rec.p = m_.p;
      rec.S.resize(0, 0);  // a marker recorded for a plot carries no sensitivities
      rec.dt.resize(0);
    }
  }

  /// Pushes the trajectory samples of the recorded marker crossings m_.marks[next..]
  /// before time t (each the state of its event record); returns the next one left.
  std::size_t push_markers_before(double t, std::size_t next) {
    const std::size_t first = nrec_ - m_.marks.size();
    for (; next < m_.marks.size() && out_.events[first + next].t < t; ++next)
      traj_->push(out_.events[first + next].t, out_.events[first + next].x, phase_);
    return next;
  }

  /// Guard slot i of a closed-form phase at time tau from the phase start: its
  /// value h and rate dh/dt along the flow from m_.x0 (the state at tau in m_.xt).
  void guard_along_flow(const Phase& ph, const Guard& g, double tau, double& h, double& hdot) {
    ph.flow(tau, m_.x0, m_.p, m_.xt);
    if (const Phase::FieldKernel kernel = ph.field_kernel())
      kernel(ph, m_.xt.data(), m_.p.data(), m_.ft.data());
    else
      ph.vector_field(m_.xt, m_.p, m_.ft);
    g.value_and_rate(m_.xt, m_.p, m_.ft, h, hdot, m_.hxt, m_.hpt);
  }

  /// The first time in [0, t_b] (from the phase start) at which guard slot i of
  /// a closed-form phase fires, +inf if none, given the bound @p M of |h''| along
  /// the flow and, unless NaN, the signed value @p v0 and rate @p dv0 at the
  /// phase start; also records when a masked guard unmasks (t_unmask).
  double closed_form_crossing(std::size_t i, double t_b, double M, double v0, double dv0) {
    const Phase& ph = sys_.phase(phase_);
    const Guard& g = sys_.guard(ph.guards()[i]);
    // The guard fires when s h decreases through zero (sign from enter_phase).
    double s = m_.sign[i];
    auto F = [&](double tau, double& v, double& dv) {
      double h, hdot;
      guard_along_flow(ph, g, tau, h, hdot);
      v = s * h;
      dv = s * hdot;
    };
    double start = 0.0;
    if (m_.masked[i]) {
      // Wait until s h (|h| for an "either" guard at zero) has risen above guard_tol.
      const double s_mask = s;
      auto G = [&](double tau, double& v, double& dv) {
        double h, hdot;
        guard_along_flow(ph, g, tau, h, hdot);
        const double sg = s_mask == 0.0 ? (h >= 0.0 ? 1.0 : -1.0) : s_mask;
        v = opt_.guard_tol - sg * h;
        dv = -sg * hdot;
      };
      double v, dv;
      G(0.0, v, dv);
      if (v > 0.0) start = first_zero(G, 0.0, t_b, M, 1e-14, 400, v, dv);
      m_.t_unmask[i] = start;
      if (!std::isfinite(start)) return kInf;
      if (s == 0.0) {
        ph.flow(start, m_.x0, m_.p, m_.xt);
        s = g.value(m_.xt, m_.p) >= 0.0 ? 1.0 : -1.0;
        m_.sign[i] = s;
      }
      v0 = dv0 = std::numeric_limits<double>::quiet_NaN();
    }
    double v = v0, dv = dv0;
    if (std::isnan(v) || std::isnan(dv)) F(start, v, dv);
    return v > 0.0 ? first_zero(F, start, t_b, M, 1e-14, 400, v, dv) : start;
  }

  int advance_closed_form() {
    const Phase& ph = sys_.phase(phase_);
    const auto& gl = ph.guards();
    m_.x0 = m_.x;
    const double t0 = t_;
    const double t_limit = t0 + opt_.max_phase_time;
    const double span = std::min(t_limit, t_final_) - t0;
    std::fill(m_.t_cross.begin(), m_.t_cross.end(), kInf);
    std::fill(m_.t_unmask.begin(), m_.t_unmask.end(), 0.0);
    // Only the first crossing matters, so each guard is searched up to the
    // earliest crossing found so far (a crossing at that very instant still
    // counts). The transition guards go first, the one expected first first: by
    // the earliest crossing that the lower-bound parabola of first_zero allows
    // from the phase start (F + F' s - M s^2 / 2 with F, F' the signed value and
    // rate and M the curvature bound; the exact time of a linear guard), so that
    // it bounds the horizon of the rest, which that parabola then mostly rules
    // out at once; masked guards follow, then the failure guards (failure guards
    // at the same instant still take precedence in select_fired).
    m_.order.clear();
    for (std::size_t i = 0; i < gl.size(); ++i) {
      m_.v0[i] = m_.dv0[i] = std::numeric_limits<double>::quiet_NaN();
      if (m_.idle[i]) continue;
      const Guard& g = sys_.guard(gl[i]);
      m_.bound[i] = ph.guard_curvature_bound(g, m_.x0, m_.p, span);
      double key = kInf;
      if (m_.masked[i]) {
        key = std::numeric_limits<double>::max();
      } else if (!g.is_failure()) {
        double h, hdot;
        guard_along_flow(ph, g, 0.0, h, hdot);
        const double v = m_.sign[i] * h, dv = m_.sign[i] * hdot, M = m_.bound[i];
        m_.v0[i] = v;
        m_.dv0[i] = dv;
        const double disc = std::sqrt(dv * dv + 2.0 * M * std::max(v, 0.0));
        key = v <= 0.0 ? 0.0 : dv < 0.0 ? 2.0 * v / (-dv + disc) : M > 0.0 ? (dv + disc) / M : kInf;
        key = std::min(key, std::numeric_limits<double>::max() / 2.0);
      }
      m_.order.emplace_back(key, static_cast<int>(i));
    }
    std::sort(m_.order.begin(), m_.order.end());
    double t_first = kInf;
    for (const auto& o : m_.order) {
      const auto i = static_cast<std::size_t>(o.second);
      m_.t_cross[i] = closed_form_crossing(i, std::min(span, t_first), m_.bound[i], m_.v0[i], m_.dv0[i]);
      t_first = std::min(t_first, m_.t_cross[i]);
    }
    const double t_end = std::isfinite(t_first) ? t_first : span;
    if (traj_) {
      // The idle markers' crossings on the closed-form flow (an apex of a ballistic
      // flight is found exactly once: the flow is one step).
      record_markers(0.0, t_end, [&](double tau, Vec& x) { ph.flow(tau, m_.x0, m_.p, x); }, t0);
      const double dt = opt_.dense_dt > 0.0 ? opt_.dense_dt : std::max(span, 1e-3) / 50.0;
      std::size_t next = 0;
      for (double k = 1.0;; k += 1.0) {
        const double tk = k * dt;
        if (!(tk < t_end)) break;
        next = push_markers_before(t0 + tk, next);
        ph.flow(tk, m_.x0, m_.p, m_.xt);
        push_sample(t0 + tk, m_.xt);
      }
      push_markers_before(t0 + t_end, next);
    }
    ph.flow(t_end, m_.x0, m_.p, m_.xt);
    if (sens_) {
      ph.flow_jacobians(t_end, m_.x0, m_.p, m_.Dx, m_.Dp);
      m_.Sx.noalias() = m_.Dx * m_.S.topRows(nx_);
      m_.Sx.noalias() += m_.Dp * m_.S.middleRows(nx_, np_);
      m_.S.topRows(nx_) = m_.Sx;
    }
    m_.x = m_.xt;
    t_ = t0 + t_end;
    if (traj_) traj_->push(t_, m_.x, phase_);
    if (!std::isfinite(t_first)) {
      if (t0 + span < t_limit) return -1;
      timeout();
    }
    for (std::size_t i = 0; i < gl.size(); ++i) m_.reported[i] = m_.t_cross[i] <= t_first + 1e-13;
    for (std::size_t i = 0; i < gl.size(); ++i)
      if (m_.reported[i] || m_.t_unmask[i] <= t_end) m_.masked[i] = 0;
    return select_fired();
  }

  const HybridSystem& sys_;
  const StridePolicy* policy_;
  const Section* section_;
  const SimulationOptions& opt_;
  Workspace& ws_;
  Trajectory* traj_;
  RunMemory& m_;
  SimulationResult& out_;
  int nx_, np_, nth_, nc_ = 0;
  bool sens_ = false;
  int phase_ = 0;
  double t_ = 0.0, t_final_ = kInf;
  std::size_t nrec_ = 0;
};

/// One RunMemory per number of sensitivity columns, so that alternating calls
/// with and without derivatives keep their buffers.
struct RunMemoryPool {
  std::vector<std::pair<int, std::unique_ptr<RunMemory>>> by_columns;
  RunMemory& get(int columns) {
    for (auto& e : by_columns)
      if (e.first == columns) return *e.second;
    by_columns.emplace_back(columns, std::make_unique<RunMemory>());
    return *by_columns.back().second;
  }
};

/// Marks the workspace's run memory as in use for the duration of a call.
class Busy {
 public:
  explicit Busy(RunMemory& m) : m_(m) {
    if (m_.busy) throw std::logic_error("simulate: the Workspace is already in use (re-entrant call)");
    m_.busy = true;
  }
  ~Busy() { m_.busy = false; }
  Busy(const Busy&) = delete;
  Busy& operator=(const Busy&) = delete;

 private:
  RunMemory& m_;
};

}  // namespace

void simulate_into(const HybridSystem& system, const StridePolicy* policy, const Section* section,
                   int phase0, const Vec& x0, const Vec& q0, const Mat* S0, double t_final,
                   const SimulationOptions& options, Workspace& workspace, SimulationResult& result,
                   Trajectory* trajectory) {
  options.validate();
  RunMemory& mem = workspace.scratch<RunMemoryPool>().get(S0 ? static_cast<int>(S0->cols()) : -1);
  Busy busy(mem);
  Run run(system, policy, section, options, workspace, trajectory, mem, result);
  try {
    run.go(phase0, x0, q0, S0, t_final);
  } catch (const StrideError& e) {
    // Failures raised below the event loop (e.g. in a model's vector field)
    // get the phase, time and state here.
    if (e.phase().empty() && phase0 >= 0 && phase0 < system.num_phases())
      StrideError::raise(e.status(), e.what(), system.phase(run.phase()).name(), run.time(),
                         run.state());
    throw;
  }
}

SimulationResult simulate(const HybridSystem& system, const StridePolicy* policy,
                          const Section* section, int phase0, const Vec& x0, const Vec& q0,
                          const Mat* S0, double t_final, const SimulationOptions& options,
                          Workspace& workspace, Trajectory* trajectory) {
  SimulationResult result;
  simulate_into(system, policy, section, phase0, x0, q0, S0, t_final, options, workspace, result,
                trajectory);
  return result;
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
