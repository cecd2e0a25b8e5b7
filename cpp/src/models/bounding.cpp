#include "stridemap/models/bounding.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "stridemap/core/multiversion.hpp"
#include "stridemap/core/sincos.hpp"
#include "stridemap/hybrid/ballistic_flight.hpp"
#include "stridemap/hybrid/common_guards.hpp"
#include "stridemap/hybrid/trig_form_guard.hpp"
#include "stridemap/models/leg_length.hpp"

namespace stridemap {

namespace {

using B = Bounding;
using V2 = Eigen::Vector2d;
using M2 = Eigen::Matrix2d;
constexpr int kNx = 6;

inline double cross(const V2& a, const V2& b) { return a.x() * b.y() - a.y() * b.x(); }

struct LegSlots {
  int s;  // +1 anterior, -1 posterior
  int gamma, tau, toe, had;
};
inline LegSlots slots(B::Leg leg) {
  return leg == B::kAnterior ? LegSlots{+1, B::kGammaA, B::kTauA, B::kToeA, B::kHadA}
                             : LegSlots{-1, B::kGammaP, B::kTauP, B::kToeP, B::kHadP};
}

/// Force and moment of one stance leg on the torso and their derivatives.
/// Parameter columns of the derivatives: (L, l0, k, tau, toe).
struct LegTerms {
  V2 F;
  double M;
  Eigen::Matrix<double, 2, 3> Fq;  // d F / d(x, y, theta)
  Eigen::RowVector3d Mq;
  Eigen::Matrix<double, 2, 5> Fp;
  Eigen::Matrix<double, 1, 5> Mp;
};

/// The force F = k (l0 - l) u + (tau / l) n and moment M = r x F - tau of one
/// stance leg on the torso, with r = H - C (hip from CoM), d = H - T (hip from
/// toe), l = |d|, u = d / l and n = (-u_y, u_x); (sn, c) = (sin, cos) theta.
struct LegForce {
  double rx, ry, l, ux, uy, Fx, Fy, M;
};

__attribute__((always_inline)) inline LegForce leg_force(const LegSlots& sl, const double* x, const double* p, double sn, double c) {
  LegForce o;
  const double L = p[B::kHipToCom], l0 = p[B::kLegLength], k = p[B::kStiffness], tau = p[sl.tau];
  o.rx = sl.s * L * c;
  o.ry = sl.s * L * sn;
  const double dx = x[0] + o.rx - p[sl.toe], dy = x[1] + o.ry;
  o.l = std::sqrt(dx * dx + dy * dy);
  require_leg_length(o.l, 1e-9 * l0, "leg length", x, kNx);
  const double il = 1.0 / o.l;
  o.ux = dx * il;
  o.uy = dy * il;
  const double a = k * (l0 - o.l), b = tau * il;
  o.Fx = a * o.ux - b * o.uy;
  o.Fy = a * o.uy + b * o.ux;
  o.M = o.rx * o.Fy - o.ry * o.Fx - tau;
  return o;
}

/// leg_force() and its derivatives (LegTerms) for one stance leg.
__attribute__((always_inline)) inline void leg_terms(B::Leg leg, const CRef& x, const CRef& p, LegTerms& out) {
  const LegSlots sl = slots(leg);
  const double L = p[B::kHipToCom], l0 = p[B::kLegLength], k = p[B::kStiffness];
  const double tau = p[sl.tau];
  double sn, c;
  sincos(x[2], sn, c);
  const LegForce lf = leg_force(sl, x.data(), p.data(), sn, c);
  const double l = lf.l;
  const V2 r(lf.rx, lf.ry), u(lf.ux, lf.uy), n(-lf.uy, lf.ux);
  out.F = V2(lf.Fx, lf.Fy);
  out.M = lf.M;
  // dF/dd = -k u u^T + k (l0 - l)/l n n^T - tau/l^2 (n u^T + u n^T).
  const M2 A = -k * u * u.transpose() + (k * (l0 - l) / l) * n * n.transpose() -
               (tau / (l * l)) * (n * u.transpose() + u * n.transpose());
  const V2 r_theta(-sl.s * L * sn, sl.s * L * c);
  const V2 r_L(sl.s * c, sl.s * sn);
  out.Fq.col(0) = A.col(0);
  out.Fq.col(1) = A.col(1);
  out.Fq.col(2) = A * r_theta;
  for (int j = 0; j < 3; ++j) out.Mq[j] = cross(r, out.Fq.col(j));
  out.Mq[2] += cross(r_theta, out.F);
  out.Fp.col(0) = A * r_L;
  out.Fp.col(1) = k * u;
  out.Fp.col(2) = (l0 - l) * u;
  out.Fp.col(3) = n / l;
  out.Fp.col(4) = -A.col(0);
  for (int j = 0; j < 5; ++j) out.Mp[j] = cross(r, out.Fp.col(j));
  out.Mp[0] += cross(r_L, out.F);
  out.Mp[3] -= 1.0;
}

/// The stance vector field (legs on_[0] anterior, on_[1] posterior): one sincos of the pitch serves both legs.
STRIDEMAP_MULTIVERSION void stance_vector_field(const bool on_[2], const double* X, const double* P,
                                                double* out) {
  double sn, c;
  sincos(X[2], sn, c);
  double Fx = 0.0, Fy = 0.0, M = 0.0;
  for (int i = 0; i < 2; ++i) {
    if (!on_[i]) continue;
    const LegForce lf = leg_force(slots(static_cast<B::Leg>(i)), X, P, sn, c);
    Fx += lf.Fx;
    Fy += lf.Fy;
    M += lf.M;
  }
  out[0] = X[3];
  out[1] = X[4];
  out[2] = X[5];
  out[3] = Fx / P[B::kMass];
  out[4] = Fy / P[B::kMass] - P[B::kGravity];
  out[5] = M / P[B::kInertia];
}

constexpr int kNp = 14;  // physical parameters and internal slots

/// Jacobians of the stance vector field (legs on_[0] anterior, on_[1] posterior):
/// df/dx into fx and the columns @p columns (all, when null) of df/dp into fp (the
/// other columns are not written).
STRIDEMAP_MULTIVERSION void stance_jacobians(const bool on_[2], const CRef& x, const CRef& p,
                                             const std::vector<int>* columns, MRef fx, MRef fp) {
  const double m = p[B::kMass], J = p[B::kInertia], im = 1.0 / m, iJ = 1.0 / J;
  bool want[kNp];
  std::fill_n(want, kNp, columns == nullptr);
  set_zero(fx);
  // Raw column-major access: fx(r, c) = X[r + c * ldx].
  double* X = fx.data();
  double* P = fp.data();
  const Eigen::Index ldx = fx.outerStride(), ldp = fp.outerStride();
  if (columns == nullptr) {
    set_zero(fp);
  } else {
    for (int j : *columns) {
      want[j] = true;
      std::fill_n(P + j * ldp, kNx, 0.0);
    }
  }
  X[0 + 3 * ldx] = X[1 + 4 * ldx] = X[2 + 5 * ldx] = 1.0;
  V2 F = V2::Zero();
  double M = 0.0;
  LegTerms t;
  for (int i = 0; i < 2; ++i) {
    if (!on_[i]) continue;
    const LegSlots sl = slots(static_cast<B::Leg>(i));
    leg_terms(static_cast<B::Leg>(i), x, p, t);
    F += t.F;
    M += t.M;
    for (int j = 0; j < 3; ++j) {
      double* c = X + j * ldx;
      c[3] += t.Fq(0, j) * im;
      c[4] += t.Fq(1, j) * im;
      c[5] += t.Mq[j] * iJ;
    }
    const int pcols[5] = {B::kHipToCom, B::kLegLength, B::kStiffness, sl.tau, sl.toe};
    for (int j = 0; j < 5; ++j) {
      if (!want[pcols[j]]) continue;
      double* c = P + pcols[j] * ldp;
      c[3] += t.Fp(0, j) * im;
      c[4] += t.Fp(1, j) * im;
      c[5] += t.Mp[j] * iJ;
    }
  }
  if (want[B::kMass]) {
    P[3 + B::kMass * ldp] = -F.x() * im * im;
    P[4 + B::kMass * ldp] = -F.y() * im * im;
  }
  if (want[B::kInertia]) P[5 + B::kInertia * ldp] = -M * iJ * iJ;
  if (want[B::kGravity]) P[4 + B::kGravity * ldp] = -1.0;
}

/// Stance with one or both legs on the ground (seed eq. 1 with the forces above).
class Stance final : public Phase {
 public:
  Stance(std::string name, std::vector<int> guards, bool anterior, bool posterior)
      : Phase(std::move(name), std::move(guards), StrideStatus::kNoLiftoff),
        on_{anterior, posterior} {
    set_field_kernel(&field);
  }

  void vector_field(const CRef& x, const CRef& p, VRef f) const override {
    stance_vector_field(on_, x.data(), p.data(), f.data());
  }

  void jacobians(const CRef& x, const CRef& p, MRef fx, MRef fp) const override {
    stance_jacobians(on_, x, p, nullptr, fx, fp);
  }
  void jacobians_for_columns(const CRef& x, const CRef& p, const std::vector<int>& columns, MRef fx,
                             MRef fp) const override {
    stance_jacobians(on_, x, p, &columns, fx, fp);
  }
  int kinematic_rows() const override { return 3; }  // (xd, yd, thetad)
  bool forces_depend_on_positions_only() const override { return true; }  // springs, no damping

 private:
  static void field(const Phase& phase, const double* x, const double* p, double* f) {
    stance_vector_field(static_cast<const Stance&>(phase).on_, x, p, f);
  }
  bool on_[2];
};

int stance_phase(bool a, bool p) {
  if (a && p) return B::kDouble;
  if (a) return B::kStanceA;
  if (p) return B::kStanceP;
  return B::kFlight;
}

/// Touchdown of leg i (seed eqs 4-5): h = y + s L sin(theta) - l0 cos(gamma_i).
class Touchdown final : public TrigFormGuard<Touchdown> {
 public:
  explicit Touchdown(B::Leg leg)
      : TrigFormGuard(leg == B::kAnterior ? "touchdown_anterior" : "touchdown_posterior",
              CrossingDirection::kDecreasing),
        leg_(leg),
        sl_(slots(leg)) {}
  void gradient(const CRef& x, const CRef& p, VRef hx, VRef hp) const override {
    hx.setZero();
    hp.setZero();
    hx[1] = 1.0;
    hx[2] = sl_.s * p[B::kHipToCom] * std::cos(x[2]);
    hp[B::kHipToCom] = sl_.s * std::sin(x[2]);
    hp[B::kLegLength] = -std::cos(p[sl_.gamma]);
    hp[sl_.gamma] = p[B::kLegLength] * std::sin(p[sl_.gamma]);
  }
  int trig_state() const override { return 2; }
  /// The hot path (TrigFormGuard): h and dh/dt from sin and cos of the pitch.
  void trig_form(const CRef& x, const CRef& p, const double* f, double sn, double c, double& h,
                 double& hdot) const {
    const double sL = sl_.s * p[B::kHipToCom];
    h = x[1] + sL * sn - p[B::kLegLength] * cos_gamma(p);
    hdot = f ? f[1] + sL * c * f[2] : 0.0;
  }
  int target_phase(int from) const override {
    const bool a = B::in_stance(B::kAnterior, from) || leg_ == B::kAnterior;
    const bool q = B::in_stance(B::kPosterior, from) || leg_ == B::kPosterior;
    return stance_phase(a, q);
  }
  /// toe_i = x + s L cos(theta) + l0 sin(gamma_i), had_i = 1.
  void reset(const CRef& x, const CRef& p, VRef xp, VRef pp) const override {
    xp = x;
    pp = p;
    pp[sl_.toe] = x[0] + sl_.s * p[B::kHipToCom] * std::cos(x[2]) +
                  p[B::kLegLength] * std::sin(p[sl_.gamma]);
    pp[sl_.had] = 1.0;
  }
  void reset_jacobian(const CRef& x, const CRef& p, MRef D) const override {
    D.setIdentity();
    const int r = kNx + sl_.toe;
    D.row(r).setZero();
    D(r, 0) = 1.0;
    D(r, 2) = -sl_.s * p[B::kHipToCom] * std::sin(x[2]);
    D(r, kNx + B::kHipToCom) = sl_.s * std::cos(x[2]);
    D(r, kNx + B::kLegLength) = std::sin(p[sl_.gamma]);
    D(r, kNx + sl_.gamma) = p[B::kLegLength] * std::cos(p[sl_.gamma]);
    D.row(kNx + sl_.had).setZero();
  }

 private:
  /// cos(gamma_i) by the inline sincos (the guard is evaluated at every step).
  double cos_gamma(const CRef& p) const {
    double sg, cg;
    sincos(p[sl_.gamma], sg, cg);
    return cg;
  }
  B::Leg leg_;
  LegSlots sl_;
};

/// Liftoff of leg i (seed eqs 2-3): h = l0 - |H_i - T_i|.
class Liftoff final : public TrigFormGuard<Liftoff> {
 public:
  explicit Liftoff(B::Leg leg)
      : TrigFormGuard(leg == B::kAnterior ? "liftoff_anterior" : "liftoff_posterior",
              CrossingDirection::kDecreasing),
        leg_(leg),
        sl_(slots(leg)) {}
  void gradient(const CRef& x, const CRef& p, VRef hx, VRef hp) const override {
    const double L = p[B::kHipToCom], c = std::cos(x[2]), sn = std::sin(x[2]);
    const V2 d(x[0] + sl_.s * L * c - p[sl_.toe], x[1] + sl_.s * L * sn);
    const V2 u = d / d.norm();
    hx.setZero();
    hp.setZero();
    hx[0] = -u.x();
    hx[1] = -u.y();
    hx[2] = -u.dot(V2(-sl_.s * L * sn, sl_.s * L * c));
    hp[B::kHipToCom] = -u.dot(V2(sl_.s * c, sl_.s * sn));
    hp[B::kLegLength] = 1.0;
    hp[sl_.toe] = u.x();
  }
  int trig_state() const override { return 2; }
  /// The hot path (TrigFormGuard): h and dh/dt from sin and cos of the pitch.
  void trig_form(const CRef& x, const CRef& p, const double* f, double sn, double c, double& h,
                 double& hdot) const {
    const double sL = sl_.s * p[B::kHipToCom];
    const double dx = x[0] + sL * c - p[sl_.toe], dy = x[1] + sL * sn;
    const double l = std::sqrt(dx * dx + dy * dy);
    h = p[B::kLegLength] - l;
    // d|d|/dt = u . d(d)/dt with d(d)/dt = (f_x - s L sin(theta) f_theta, f_y + s L cos(theta) f_theta).
    hdot = f ? -(dx * (f[0] - sL * sn * f[2]) + dy * (f[1] + sL * c * f[2])) / l : 0.0;
  }
  int target_phase(int from) const override {
    const bool a = B::in_stance(B::kAnterior, from) && leg_ != B::kAnterior;
    const bool q = B::in_stance(B::kPosterior, from) && leg_ != B::kPosterior;
    return stance_phase(a, q);
  }

 private:
  B::Leg leg_;
  LegSlots sl_;
};

/// Section starting at anterior touchdown (seed eqs 12-15): the lift Sigma_sa of
/// (13). With end guard td_a from flight this is the full stride; with end guard
/// lo_p from posterior stance it is the first factor F_sp o F_f o F_sa of (23).
class AnteriorTouchdownSection final : public Section {
 public:
  AnteriorTouchdownSection(std::string name, int end_guard, std::vector<int> end_phases)
      : Section(std::move(name), {"y", "theta", "xd", "yd", "thetad"}, B::kStanceA, end_guard,
                std::move(end_phases)) {}
  void lift(const CRef& z, const CRef& p, VRef x0, VRef p0) const override {
    const double L = p[B::kHipToCom], l0 = p[B::kLegLength];
    const double hy = z[0] + L * std::sin(z[1]);
    if (!(hy > 0.0 && hy < l0))
      StrideError::raise(StrideStatus::kInvalidState,
                         "z is not an anterior touchdown state: the anterior hip height y + L "
                         "sin(theta) = " + std::to_string(hy) + " m must lie in (0, l0)",
                         "stance_anterior", 0.0, Vec(z));
    const double w = std::sqrt(l0 * l0 - hy * hy);
    x0 << -L * std::cos(z[1]) - w, z[0], z[1], z[2], z[3], z[4];
    p0 = p;
    p0[B::kToeA] = 0.0;
    p0[B::kHadA] = 1.0;
    p0[B::kHadP] = 0.0;
  }
  void lift_jacobian(const CRef& z, const CRef& p, MRef xz, MRef xp, MRef pz,
                     MRef pp) const override {
    const double L = p[B::kHipToCom], l0 = p[B::kLegLength];
    const double c = std::cos(z[1]), sn = std::sin(z[1]);
    const double hy = z[0] + L * sn, w = std::sqrt(l0 * l0 - hy * hy);
    xz.setZero();
    xz(0, 0) = hy / w;
    xz(0, 1) = L * sn + hy * L * c / w;
    for (int i = 0; i < 5; ++i) xz(i + 1, i) = 1.0;
    xp.setZero();
    xp(0, B::kHipToCom) = -c + hy * sn / w;
    xp(0, B::kLegLength) = -l0 / w;
    pz.setZero();
    pp.setIdentity();
    pp(B::kToeA, B::kToeA) = pp(B::kHadA, B::kHadA) = pp(B::kHadP, B::kHadP) = 0.0;
  }
  void project(const CRef& x, const CRef&, VRef z) const override { z = x.tail(5); }
  void project_jacobian(const CRef&, const CRef&, MRef zx, MRef zp) const override {
    zx.setZero();
    zx.rightCols(5).setIdentity();
    zp.setZero();
  }
};

/// Section starting at posterior liftoff, z = (y, theta, xd, yd, thetad), and ending
/// at the next anterior touchdown: the flight map F_f of (23) and (28). The lift
/// places the CoM at x = 0 (flight does not depend on x) with both legs marked as
/// having had their stance in this stride.
class PosteriorLiftoffSection final : public Section {
 public:
  PosteriorLiftoffSection(int td_a)
      : Section("posterior_liftoff_to_anterior_touchdown", {"y", "theta", "xd", "yd", "thetad"},
                B::kFlight, td_a, {B::kFlight}) {}
  void lift(const CRef& z, const CRef& p, VRef x0, VRef p0) const override {
    x0 << 0.0, z[0], z[1], z[2], z[3], z[4];
    p0 = p;
    p0[B::kHadA] = 0.0;
    p0[B::kHadP] = 1.0;
  }
  void lift_jacobian(const CRef&, const CRef&, MRef xz, MRef xp, MRef pz, MRef pp) const override {
    xz.setZero();
    for (int i = 0; i < 5; ++i) xz(i + 1, i) = 1.0;
    xp.setZero();
    pz.setZero();
    pp.setIdentity();
    pp(B::kHadA, B::kHadA) = pp(B::kHadP, B::kHadP) = 0.0;
  }
  void project(const CRef& x, const CRef&, VRef z) const override { z = x.tail(5); }
  void project_jacobian(const CRef&, const CRef&, MRef zx, MRef zp) const override {
    zx.setZero();
    zx.rightCols(5).setIdentity();
    zp.setZero();
  }
};

/// Section at the flight apex after both legs have had a stance.
class ApexSection final : public Section {
 public:
  ApexSection(int apex)
      : Section("apex", {"y", "theta", "xd", "thetad"}, B::kFlight, apex, {B::kFlight}) {}
  bool accepts(const CRef&, const CRef& p) const override {
    return p[B::kHadA] > 0.5 && p[B::kHadP] > 0.5;
  }
  void lift(const CRef& z, const CRef& p, VRef x0, VRef p0) const override {
    x0 << 0.0, z[0], z[1], z[2], 0.0, z[3];
    p0 = p;
    p0[B::kHadA] = p0[B::kHadP] = 0.0;
  }
  void lift_jacobian(const CRef&, const CRef&, MRef xz, MRef xp, MRef pz, MRef pp) const override {
    xz.setZero();
    xz(1, 0) = xz(2, 1) = xz(3, 2) = xz(5, 3) = 1.0;
    xp.setZero();
    pz.setZero();
    pp.setIdentity();
    pp(B::kHadA, B::kHadA) = pp(B::kHadP, B::kHadP) = 0.0;
  }
  void project(const CRef& x, const CRef&, VRef z) const override { z << x[1], x[2], x[3], x[5]; }
  void project_jacobian(const CRef&, const CRef&, MRef zx, MRef zp) const override {
    zx.setZero();
    zx(0, 1) = zx(1, 2) = zx(2, 3) = zx(3, 5) = 1.0;
    zp.setZero();
  }
};

}  // namespace

Bounding::Bounding(const Parameters& q) {
  set_states({"x", "y", "theta", "xd", "yd", "thetad"});
  set_parameters(Parameters::names(), q.to_vector(), Parameters::units());
  Vec d = Vec::Zero(8);
  set_internal({"touchdown_anterior", "touchdown_posterior", "torque_anterior", "torque_posterior",
                "toe_anterior", "toe_posterior", "had_anterior", "had_posterior"},
               d);
  check_parameters(parameters());
  td_a_ = add_guard(std::make_unique<Touchdown>(kAnterior));
  td_p_ = add_guard(std::make_unique<Touchdown>(kPosterior));
  lo_a_ = add_guard(std::make_unique<Liftoff>(kAnterior));
  lo_p_ = add_guard(std::make_unique<Liftoff>(kPosterior));
  // apex: h = yd; failures: a hip (s = +-1) or the CoM reaches the ground,
  // h = y + s L sin(theta)
  apex_ = add_guard(std::make_unique<ApexGuard>("apex", 4));
  fall_a_ = add_guard(std::make_unique<BodyPointGroundGuard>("hip_anterior_ground", 1, 2, kHipToCom, +1));
  fall_p_ = add_guard(std::make_unique<BodyPointGroundGuard>("hip_posterior_ground", 1, 2, kHipToCom, -1));
  fall_c_ = add_guard(std::make_unique<BodyPointGroundGuard>("com_ground", 1, 2, kHipToCom, 0));
  const Guard* apex = &guard(apex_);  // compared by address: the bound runs in every flight
  auto bound = [apex](const Guard& g, const CRef& x0, const CRef& p, double) {
    // Along the ballistic flow y'' = -g and theta'' = 0, so for h = y + s L sin(theta)
    // |h''| = |-g - s L thetad^2 sin(theta)| <= g + L thetad^2; the apex guard is linear.
    if (&g == apex) return 0.0;
    return p[kGravity] + p[kHipToCom] * x0[5] * x0[5];
  };
  const std::vector<int> falls{fall_a_, fall_p_, fall_c_};
  auto with_falls = [&](std::vector<int> v) {
    v.insert(v.end(), falls.begin(), falls.end());
    return v;
  };
  add_phase(std::make_unique<BallisticFlight>("flight", with_falls({td_a_, td_p_, apex_}), 3,
                                              kGravity, bound));
  add_phase(std::make_unique<Stance>("stance_anterior", with_falls({lo_a_, td_p_}), true, false));
  add_phase(std::make_unique<Stance>("stance_posterior", with_falls({lo_p_, td_a_}), false, true));
  add_phase(std::make_unique<Stance>("double_stance", with_falls({lo_a_, lo_p_}), true, true));
  add_section(std::make_shared<AnteriorTouchdownSection>("anterior_touchdown", td_a_, std::vector<int>{kFlight}));
  add_section(std::make_shared<ApexSection>(apex_));
  add_section(std::make_shared<AnteriorTouchdownSection>("anterior_touchdown_to_posterior_liftoff", lo_p_,
                                                         std::vector<int>{kStanceP}));
  add_section(std::make_shared<PosteriorLiftoffSection>(td_a_));
}

void Bounding::check_parameters(const CRef& v) const {
  const char* names[] = {"mass", "inertia", "hip_to_com", "leg_length", "stiffness", "gravity"};
  for (int i = 0; i < 6; ++i)
    if (!(v[i] > 0.0) || !std::isfinite(v[i]))
      throw InvalidArgument(names[i], "must be finite and > 0, got " + format_value(v[i]));
}

double Bounding::leg_angle(Leg leg, const CRef& x, const CRef& p, VRef gx, VRef gp) {
  const LegSlots sl = slots(leg);
  const double L = p[kHipToCom], c = std::cos(x[2]), sn = std::sin(x[2]);
  const double a = p[sl.toe] - x[0] - sl.s * L * c;  // toe - H_x
  const double b = x[1] + sl.s * L * sn;             // H_y
  const double r2 = a * a + b * b;
  // d atan2(a, b) = (b da - a db) / r2.
  gx.setZero();
  gp.setZero();
  const double ga = b / r2, gb = -a / r2;
  gx[0] = -ga;
  gx[1] = gb;
  gx[2] = ga * sl.s * L * sn + gb * sl.s * L * c;
  gp[sl.toe] = ga;
  gp[kHipToCom] = -ga * sl.s * c + gb * sl.s * sn;
  return std::atan2(a, b);
}

double Bounding::energy(int phase, const CRef& x, const CRef& p) const {
  double e = 0.5 * p[kMass] * (x[3] * x[3] + x[4] * x[4]) + 0.5 * p[kInertia] * x[5] * x[5] +
             p[kMass] * p[kGravity] * x[1];
  const double L = p[kHipToCom], l0 = p[kLegLength];
  for (int i = 0; i < 2; ++i) {
    const Leg leg = static_cast<Leg>(i);
    if (!in_stance(leg, phase)) continue;
    const LegSlots sl = slots(leg);
    const double l = std::hypot(x[0] + sl.s * L * std::cos(x[2]) - p[sl.toe],
                                x[1] + sl.s * L * std::sin(x[2]));
    e += 0.5 * p[kStiffness] * (l0 - l) * (l0 - l);
  }
  return e;
}

void Bounding::energy_gradient(int phase, const CRef& x, const CRef& p, VRef ex, VRef ep) const {
  const double m = p[kMass], J = p[kInertia], g = p[kGravity];
  ex.setZero();
  ep.setZero();
  ex[1] = m * g;
  ex[3] = m * x[3];
  ex[4] = m * x[4];
  ex[5] = J * x[5];
  ep[kMass] = 0.5 * (x[3] * x[3] + x[4] * x[4]) + g * x[1];
  ep[kInertia] = 0.5 * x[5] * x[5];
  ep[kGravity] = m * x[1];
  const double L = p[kHipToCom], l0 = p[kLegLength], k = p[kStiffness];
  for (int i = 0; i < 2; ++i) {
    const Leg leg = static_cast<Leg>(i);
    if (!in_stance(leg, phase)) continue;
    const LegSlots sl = slots(leg);
    const double c = std::cos(x[2]), sn = std::sin(x[2]);
    const V2 d(x[0] + sl.s * L * c - p[sl.toe], x[1] + sl.s * L * sn);
    const double l = d.norm();
    const V2 u = d / l;
    const double dEdl = -k * (l0 - l);
    ex[0] += dEdl * u.x();
    ex[1] += dEdl * u.y();
    ex[2] += dEdl * u.dot(V2(-sl.s * L * sn, sl.s * L * c));
    ep[sl.toe] += -dEdl * u.x();
    ep[kHipToCom] += dEdl * u.dot(V2(sl.s * c, sl.s * sn));
    ep[kLegLength] += k * (l0 - l);
    ep[kStiffness] += 0.5 * (l0 - l) * (l0 - l);
  }
}

std::shared_ptr<const Section> Bounding::anterior_touchdown_section() const { return section("anterior_touchdown"); }

std::shared_ptr<const Section> Bounding::anterior_touchdown_to_posterior_liftoff_section() const {
  return section("anterior_touchdown_to_posterior_liftoff");
}

std::shared_ptr<const Section> Bounding::posterior_liftoff_to_anterior_touchdown_section() const {
  return section("posterior_liftoff_to_anterior_touchdown");
}

std::shared_ptr<const Section> Bounding::apex_section() const { return section("apex"); }

}  // namespace stridemap
