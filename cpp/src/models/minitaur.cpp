#include "stridemap/models/minitaur.hpp"

#include <cmath>
#include <type_traits>

#include "stridemap/core/autodiff.hpp"
#include "stridemap/core/multiversion.hpp"
#include "stridemap/hybrid/ad_guard.hpp"
#include "stridemap/hybrid/ballistic_flight.hpp"
#include "stridemap/hybrid/common_guards.hpp"
#include "stridemap/hybrid/trig_form_guard.hpp"
#include "stridemap/models/leg_length.hpp"

namespace stridemap {

namespace {

using ad::AD;
using ad::CRefT;
using ad::RefT;
using ad::value_of;
using ad::VecT;
using Mi = Minitaur;
constexpr int kNx = Mi::kNumX, kNp = Mi::kNumP;
static_assert(kNp <= ad::kMaxEntries && kNx + kNp <= ad::kMaxDirections,
              "the Minitaur (x, p) must fit the fixed AD storage");
template <class T>
using V2 = Eigen::Matrix<T, 2, 1>;

struct LegSlots {
  int s;  // +1 anterior, -1 posterior
  int k, l, td, d, tx, ty, thrust;
};
inline LegSlots slots(Mi::Leg leg) {
  return leg == Mi::kAnterior
             ? LegSlots{+1, Mi::kKa, Mi::kLa, Mi::kTdA, Mi::kDa, Mi::kToeAx, Mi::kToeAy, Mi::kThrustA}
             : LegSlots{-1, Mi::kKp, Mi::kLp, Mi::kTdP, Mi::kDp, Mi::kToePx, Mi::kToePy, Mi::kThrustP};
}

template <class T>
V2<T> unit(const T& a) {
  using std::cos;
  using std::sin;
  V2<T> v;
  v << cos(a), sin(a);
  return v;
}
template <class T>
T cross2(const V2<T>& a, const V2<T>& b) {
  return a.x() * b.y() - a.y() * b.x();
}
template <class T>
T norm2(const V2<T>& a) {
  using std::sqrt;
  return sqrt(a.x() * a.x() + a.y() * a.y());
}

/// A point of the mid-line: C + (s L / 2) e(theta) (s = +1 anterior hip, -1
/// posterior hip, 0 CoM).
template <class T>
V2<T> body_point(double s, const CRefT<T>& x, const CRefT<T>& p) {
  V2<T> C;
  C << x[0], x[1];
  if (s == 0.0) return C;
  return C + (0.5 * s * p[Mi::kHipSpacing]) * unit<T>(x[2]);
}

/// Angle of the toe-to-hip vector H - T of leg sl from the ground's +x axis (the
/// toe at its slots of p).
template <class T>
T leg_angle_t(const LegSlots& sl, const CRefT<T>& x, const CRefT<T>& p) {
  using std::atan2;
  V2<T> toe;
  toe << p[sl.tx], p[sl.ty];
  const V2<T> d = body_point<T>(sl.s, x, p) - toe;
  return atan2(d.y(), d.x());
}

/// Stance force of leg sl on the torso with its virtual pivot point
/// (3.11)-(3.13): F = k (l0 - l) w / (u . w), w = V - T, V = H - s d e(theta);
/// M = (V - C) x F = s (L/2 - d) e(theta) x F.
template <class T>
void stance_force_t(const LegSlots& sl, const CRefT<T>& x, const CRefT<T>& p, bool thrust, V2<T>& F,
                    T& Mz) {
  const V2<T> e = unit<T>(x[2]);
  const V2<T> H = body_point<T>(sl.s, x, p);
  V2<T> toe;
  toe << p[sl.tx], p[sl.ty];
  const V2<T> d = H - toe;
  const T l = norm2<T>(d);
  require_leg_length(value_of(l), 1e-9, "virtual leg length");
  const V2<T> u = d / l;
  const V2<T> w = d - (sl.s * p[sl.d]) * e;
  const T uw = u.dot(w);
  if (!(value_of(uw) > 1e-6 * value_of(l)))
    StrideError::raise(StrideStatus::kConstraintViolated,
                       "the virtual pivot point does not lie above the toe along the leg (u . w <= 0)",
                       "", 0.0, Vec());
  if (thrust)
    F = (p[sl.thrust] * p[sl.k] * (p[sl.l] - l) / uw) * w;
  else
    F = (p[sl.k] * (p[sl.l] - l) / uw) * w;
  Mz = (0.5 * sl.s * p[Mi::kHipSpacing] - sl.s * p[sl.d]) * cross2<T>(e, F);
}

template <class T>
void stance_rhs_t(const LegSlots& sl, bool thrust, const CRefT<T>& x, const CRefT<T>& p,
                  RefT<T> f) {
  V2<T> F;
  T Mz;
  stance_force_t<T>(sl, x, p, thrust, F, Mz);
  f << x[3], x[4], x[5], F.x() / p[Mi::kMass], F.y() / p[Mi::kMass] - p[Mi::kGravity],
      Mz / p[Mi::kInertia];
}

/// The stance vector field of leg sl on arrays: stance_rhs_t<double> with one
/// sincos of the pitch for the hip and the pivot (the hot path of a stride; the
/// Jacobians stay with stance_rhs_t in AD).
STRIDEMAP_MULTIVERSION void stance_field(const LegSlots& sl, bool thrust, const double* x, const double* p,
                                         double* f) {
  double sn, c;
  sincos(x[2], sn, c);
  const double half = 0.5 * sl.s * p[Mi::kHipSpacing];
  const double dx = x[0] + half * c - p[sl.tx], dy = x[1] + half * sn - p[sl.ty];
  const double l = std::sqrt(dx * dx + dy * dy);
  require_leg_length(l, 1e-9, "virtual leg length");
  const double sd = sl.s * p[sl.d];
  const double wx = dx - sd * c, wy = dy - sd * sn;
  const double uw = (dx * wx + dy * wy) / l;
  if (!(uw > 1e-6 * l))
    StrideError::raise(StrideStatus::kConstraintViolated,
                       "the virtual pivot point does not lie above the toe along the leg (u . w <= 0)",
                       "", 0.0, Vec());
  const double k = thrust ? p[sl.thrust] * p[sl.k] : p[sl.k];
  const double a = k * (p[sl.l] - l) / uw;
  const double Fx = a * wx, Fy = a * wy;
  f[0] = x[3];
  f[1] = x[4];
  f[2] = x[5];
  f[3] = Fx / p[Mi::kMass];
  f[4] = Fy / p[Mi::kMass] - p[Mi::kGravity];
  f[5] = (half - sd) * (c * Fy - sn * Fx) / p[Mi::kInertia];
}

/// Lift (Table 2.1 -> torso state): H_p = T - R(q3) F(q1, q2), C = H_p + (L/2) e(q3),
/// and the rates by the chain rule, d/dt R F = R (F1 dq1 + F2 dq2) + R' F dq3.
template <class T>
VecT<T> lift_t(const FiveBarLeg& leg, const CRefT<T>& z, const T& toe_x, const T& toe_y,
               const T& L) {
  using std::cos;
  using std::sin;
  V2<T> Fb, F1, F2;
  leg.foot_in_body<T>(z[0], z[1], Fb, F1, F2);
  const T c = cos(z[2]), s = sin(z[2]);
  auto rot = [&](const V2<T>& v) {
    V2<T> r;
    r << c * v.x() - s * v.y(), s * v.x() + c * v.y();
    return r;
  };
  const V2<T> Fw = rot(Fb), F1w = rot(F1), F2w = rot(F2);
  V2<T> Fperp;
  Fperp << -Fw.y(), Fw.x();
  V2<T> toe;
  toe << toe_x, toe_y;
  const V2<T> e = unit<T>(z[2]);
  V2<T> ep;
  ep << -e.y(), e.x();
  const V2<T> C = toe - Fw + (0.5 * L) * e;
  const V2<T> Cd = -(F1w * z[3] + F2w * z[4] + Fperp * z[5]) + (0.5 * L * z[5]) * ep;
  VecT<T> x(kNx);
  x << C.x(), C.y(), z[2], Cd.x(), Cd.y(), z[5];
  return x;
}

/// Projection (torso state -> Table 2.1): inverse kinematics of the posterior leg
/// and the motor rates from the 2x2 system [R F1, R F2] (dq1, dq2) = -dH_p - R' F dq3.
template <class T>
VecT<T> project_t(const FiveBarLeg& leg, const CRefT<T>& x, const T& toe_x, const T& toe_y,
                  const T& L) {
  using std::atan2;
  using std::cos;
  using std::sin;
  const V2<T> e = unit<T>(x[2]);
  V2<T> ep;
  ep << -e.y(), e.x();
  V2<T> C, Cd, toe;
  C << x[0], x[1];
  Cd << x[3], x[4];
  toe << toe_x, toe_y;
  const V2<T> d = C - (0.5 * L) * e - toe;
  const T lv = norm2<T>(d);
  if (!leg.reachable(value_of(lv)))
    StrideError::raise(StrideStatus::kInvalidState,
                       "the posterior virtual leg length " + std::to_string(value_of(lv)) +
                           " m is outside the five-bar leg's range",
                       "stance_posterior", 0.0, Vec());
  const T phi = atan2(d.y(), d.x()) - x[2];
  T q1, q2;
  leg.inverse_t<T>(lv, phi, q1, q2);
  V2<T> Fb, F1, F2;
  leg.foot_in_body<T>(q1, q2, Fb, F1, F2);
  const T c = cos(x[2]), s = sin(x[2]);
  auto rot = [&](const V2<T>& v) {
    V2<T> r;
    r << c * v.x() - s * v.y(), s * v.x() + c * v.y();
    return r;
  };
  const V2<T> F1w = rot(F1), F2w = rot(F2), Fw = rot(Fb);
  V2<T> Fperp;
  Fperp << -Fw.y(), Fw.x();
  const V2<T> Hd = Cd - (0.5 * L * x[5]) * ep;
  const V2<T> rhs = -Hd - Fperp * x[5];
  const T det = F1w.x() * F2w.y() - F2w.x() * F1w.y();
  const T dq1 = (rhs.x() * F2w.y() - F2w.x() * rhs.y()) / det;
  const T dq2 = (F1w.x() * rhs.y() - rhs.x() * F1w.y()) / det;
  VecT<T> z(kNx);
  z << q1, q2, x[2], dq1, dq2, x[5];
  return z;
}

template <class T>
T energy_t(int phase, const CRefT<T>& x, const CRefT<T>& p) {
  T e = 0.5 * p[Mi::kMass] * (x[3] * x[3] + x[4] * x[4]) + 0.5 * p[Mi::kInertia] * x[5] * x[5] +
        p[Mi::kMass] * p[Mi::kGravity] * x[1];
  const bool ant = phase == Mi::kStanceA || phase == Mi::kStanceAThrust;
  const bool post = phase == Mi::kStanceP || phase == Mi::kStancePThrust;
  if (ant || post) {
    const LegSlots sl = slots(ant ? Mi::kAnterior : Mi::kPosterior);
    V2<T> toe;
    toe << p[sl.tx], p[sl.ty];
    const T dl = p[sl.l] - norm2<T>(V2<T>(body_point<T>(sl.s, x, p) - toe));
    // The spring's potential with the force of this half of the stance.
    const bool thrust = phase == Mi::kStanceAThrust || phase == Mi::kStancePThrust;
    if (thrust)
      e += 0.5 * p[sl.thrust] * p[sl.k] * dl * dl;
    else
      e += 0.5 * p[sl.k] * dl * dl;
  }
  return e;
}

/// Touchdown of leg i: h = H_y - l sin(theta_td) - terrain(T_x), T = H - l e(theta_td).
class Touchdown final : public TrigFormGuard<Touchdown, ad::AdGuard<Touchdown>> {
 public:
  Touchdown(std::string name, Mi::Leg leg, const Terrain& terrain, int target,
            StrideStatus failure = StrideStatus::kOk)
      : TrigFormGuard(std::move(name), CrossingDirection::kDecreasing, failure),
        sl_(slots(leg)),
        terrain_(terrain),
        target_(target) {}
  template <class T>
  V2<T> toe(const CRefT<T>& x, const CRefT<T>& p) const {
    return body_point<T>(sl_.s, x, p) - p[sl_.l] * unit<T>(p[sl_.td]);
  }
  template <class T>
  T eval(const CRefT<T>& x, const CRefT<T>& p) const {
    const V2<T> t = toe<T>(x, p);
    return t.y() - terrain_.at(value_of(t.x()));
  }
  // The hot path (TrigFormGuard), from the pitch's sin and cos; the gradient stays with
  // eval<AD>. The rate is that of the toe's height alone: the terrain under the toe is
  // piecewise constant.
  int trig_state() const override { return 2; }
  void trig_form(const CRef& x, const CRef& p, const double* f, double sn, double c, double& h,
                 double& hdot) const {
    double st, ct;
    sincos(p[sl_.td], st, ct);
    const double half = 0.5 * sl_.s * p[Mi::kHipSpacing], l = p[sl_.l];
    const double tx = x[0] + half * c - l * ct, ty = x[1] + half * sn - l * st;
    h = ty - terrain_.at(tx);
    hdot = f ? f[1] + half * c * f[2] : 0.0;
  }
  int target_phase(int) const override { return target_; }
  void reset(const CRef& x, const CRef& p, VRef xp, VRef pp) const override {
    xp = x;
    pp = p;
    const V2<double> t = toe<double>(x, p);
    pp[sl_.tx] = t.x();
    pp[sl_.ty] = terrain_.at(t.x());
  }
  /// d toe_x / d(x, p) by AD; toe_y = terrain(toe_x) is piecewise constant.
  void reset_jacobian(const CRef& x, const CRef& p, MRef D) const override {
    D.setIdentity();
    const ad::Seeded s(x, p);
    const V2<AD> t = toe<AD>(s.x, s.p);
    ad::derivatives_into(t.x(), 0, D.row(kNx + sl_.tx));
    D.row(kNx + sl_.ty).setZero();
  }

 private:
  LegSlots sl_;
  Terrain terrain_;
  int target_;
};

/// Liftoff of leg i: h = l - |H - T|.
class Liftoff final : public TrigFormGuard<Liftoff, ad::AdGuard<Liftoff>> {
 public:
  Liftoff(std::string name, Mi::Leg leg, int target)
      : TrigFormGuard(std::move(name), CrossingDirection::kDecreasing), sl_(slots(leg)), target_(target) {}
  template <class T>
  T eval(const CRefT<T>& x, const CRefT<T>& p) const {
    V2<T> toe;
    toe << p[sl_.tx], p[sl_.ty];
    return p[sl_.l] - norm2<T>(V2<T>(body_point<T>(sl_.s, x, p) - toe));
  }
  int trig_state() const override { return 2; }
  /// h = l0 - |d|, d = H - T; dh/dt = -(d . dH/dt) / |d| along f.
  void trig_form(const CRef& x, const CRef& p, const double* f, double sn, double c, double& h,
                 double& hdot) const {
    const double half = 0.5 * sl_.s * p[Mi::kHipSpacing];
    const double dx = x[0] + half * c - p[sl_.tx], dy = x[1] + half * sn - p[sl_.ty];
    const double l = std::sqrt(dx * dx + dy * dy);
    h = p[sl_.l] - l;
    hdot = f ? -(dx * (f[0] - half * sn * f[2]) + dy * (f[1] + half * c * f[2])) / l : 0.0;
  }
  int target_phase(int) const override { return target_; }

 private:
  LegSlots sl_;
  int target_;
};

/// Maximum compression of leg i: h = -(H - T) . dH/dt (positive while the leg
/// shortens), dH/dt = (xd, yd) + (s L/2) thetad e_perp(theta).
class MaxCompression final : public TrigFormGuard<MaxCompression, ad::AdGuard<MaxCompression>> {
 public:
  MaxCompression(std::string name, Mi::Leg leg, int target)
      : TrigFormGuard(std::move(name), CrossingDirection::kDecreasing), sl_(slots(leg)), target_(target) {}
  template <class T>
  T eval(const CRefT<T>& x, const CRefT<T>& p) const {
    V2<T> toe, ep, v;
    toe << p[sl_.tx], p[sl_.ty];
    const V2<T> e = unit<T>(x[2]);
    ep << -e.y(), e.x();
    v << x[3], x[4];
    const V2<T> dH = v + (0.5 * sl_.s * p[Mi::kHipSpacing] * x[5]) * ep;
    return -(body_point<T>(sl_.s, x, p) - toe).dot(dH);
  }
  int trig_state() const override { return 2; }
  /// h = -d . v with d = H - T, v = dH/dt; dh/dt = -(dd . v + d . dv) along f.
  void trig_form(const CRef& x, const CRef& p, const double* f, double sn, double c, double& h,
                 double& hdot) const {
    const double half = 0.5 * sl_.s * p[Mi::kHipSpacing];
    const double dx = x[0] + half * c - p[sl_.tx], dy = x[1] + half * sn - p[sl_.ty];
    const double vx = x[3] - half * x[5] * sn, vy = x[4] + half * x[5] * c;
    h = -(dx * vx + dy * vy);
    if (!f) {
      hdot = 0.0;
      return;
    }
    const double ddx = f[0] - half * f[2] * sn, ddy = f[1] + half * f[2] * c;
    const double dvx = f[3] - half * (f[5] * sn + x[5] * f[2] * c);
    const double dvy = f[4] + half * (f[5] * c - x[5] * f[2] * sn);
    hdot = -(ddx * vx + ddy * vy + dx * dvx + dy * dvy);
  }
  int target_phase(int) const override { return target_; }

 private:
  LegSlots sl_;
  int target_;
};

/// The failure that ends a constraint-violation phase at once: h = -1.
class Violation final : public Guard {
 public:
  explicit Violation(std::string name)
      : Guard(std::move(name), CrossingDirection::kDecreasing, StrideStatus::kConstraintViolated) {}
  double value(const CRef&, const CRef&) const override { return -1.0; }
  void gradient(const CRef&, const CRef&, VRef hx, VRef hp) const override {
    hx.setZero();
    hp.setZero();
  }
  int target_phase(int) const override { return -1; }
};

/// Stance of one leg with the virtual pivot point (3.3), (3.6), (3.13).
class Stance final : public Phase {
 public:
  Stance(std::string name, std::vector<int> guards, Mi::Leg leg, bool thrust)
      : Phase(std::move(name), std::move(guards), StrideStatus::kNoLiftoff),
        sl_(slots(leg)),
        thrust_(thrust) {
    set_field_kernel(&kernel);
  }
  void vector_field(const CRef& x, const CRef& p, VRef f) const override {
    stance_field(sl_, thrust_, x.data(), p.data(), f.data());
  }
  int kinematic_rows() const override { return 3; }  // (xd, yd, thetad)
  void jacobians(const CRef& x, const CRef& p, MRef fx, MRef fp) const override {
    const ad::Seeded s(x, p);
    VecT<AD> f(kNx);
    stance_rhs_t<AD>(sl_, thrust_, s.x, s.p, f);
    ad::jacobian_into(f, 0, fx);
    ad::jacobian_into(f, x.size(), fp);
  }
  void jacobians_for_columns(const CRef& x, const CRef& p, const std::vector<int>& columns, MRef fx,
                             MRef fp) const override {
    auto f = [this](const auto& xs, const auto& ps, auto& out) {
      using T = typename std::decay_t<decltype(xs)>::Scalar;
      stance_rhs_t<T>(sl_, thrust_, xs, ps, out);
    };
    ad::column_jacobians(f, x, p, columns, fx, fp);
  }
  bool variational_product(const CRef& x, const CRef& p, int nc, const double* Sx, const Mat& Sp,
                           const std::vector<int>& active, double* dSx) const override {
    auto f = [this](const auto& xs, const auto& ps, auto& out) {
      using T = typename std::decay_t<decltype(xs)>::Scalar;
      stance_rhs_t<T>(sl_, thrust_, xs, ps, out);
    };
    return ad::directional_derivatives(f, x, p, nc, Sx, Sp, active, dSx);
  }

 private:
  static void kernel(const Phase& phase, const double* x, const double* p, double* f) {
    const auto& st = static_cast<const Stance&>(phase);
    stance_field(st.sl_, st.thrust_, x, p, f);
  }
  LegSlots sl_;
  bool thrust_;
};

/// Section at the end of the posterior stance, z = (q1p, q2p, q3, dq1p, dq2p, dq3).
class PosteriorLiftoffSection final : public Section {
 public:
  PosteriorLiftoffSection(int lo_p, const FiveBarLeg& leg, const Terrain& terrain)
      : Section("posterior_liftoff", {"q1p", "q2p", "q3", "dq1p", "dq2p", "dq3"}, Mi::kFlight1,
                lo_p, {Mi::kStanceP, Mi::kStancePThrust}),
        leg_(leg),
        terrain_(terrain) {}
  void lift(const CRef& z, const CRef& p, VRef x0, VRef p0) const override {
    const double tx = p[Mi::kStartX], ty = terrain_.at(tx);
    x0 = lift_t<double>(leg_, z, tx, ty, p[Mi::kHipSpacing]);
    p0 = p;
    p0[Mi::kToePx] = tx;
    p0[Mi::kToePy] = ty;
  }
  void lift_jacobian(const CRef& z, const CRef& p, MRef xz, MRef xp, MRef pz,
                     MRef pp) const override {
    // Directions: z, then hip_spacing and start_x.
    VecT<double> u(kNx + 2);
    u << z, p[Mi::kHipSpacing], p[Mi::kStartX];
    const VecT<AD> a = ad::seed(u, kNx + 2);
    const double ty = terrain_.at(p[Mi::kStartX]);
    Eigen::Matrix<double, kNx, kNx + 2> J;
    ad::jacobian_into(lift_t<AD>(leg_, a.head(kNx), a[kNx + 1], AD(ty), a[kNx]), 0, J);
    xz = J.leftCols(kNx);
    xp.setZero();
    xp.col(Mi::kHipSpacing) = J.col(kNx);
    xp.col(Mi::kStartX) = J.col(kNx + 1);
    pz.setZero();
    pp.setIdentity();
    pp.row(Mi::kToePx).setZero();
    pp(Mi::kToePx, Mi::kStartX) = 1.0;
    pp.row(Mi::kToePy).setZero();
  }
  void project(const CRef& x, const CRef& p, VRef z) const override {
    z = project_t<double>(leg_, x, p[Mi::kToePx], p[Mi::kToePy], p[Mi::kHipSpacing]);
  }
  void project_jacobian(const CRef& x, const CRef& p, MRef zx, MRef zp) const override {
    const ad::Seeded s(x, p);
    const VecT<AD> z =
        project_t<AD>(leg_, s.x, s.p[Mi::kToePx], s.p[Mi::kToePy], s.p[Mi::kHipSpacing]);
    ad::jacobian_into(z, 0, zx);
    ad::jacobian_into(z, x.size(), zp);
  }

 private:
  FiveBarLeg leg_;
  Terrain terrain_;
};

}  // namespace

Minitaur::Minitaur(const Parameters& q, const FiveBarLeg& leg, const Terrain& terrain)
    : leg_(leg), terrain_(terrain) {
  leg_.validate();
  set_states({"x", "y", "theta", "xd", "yd", "thetad"});
  set_parameters(Parameters::names(), q.to_vector(), Parameters::units());
  // Internal slots default to the passive gait (4.1).
  Vec d(14);
  d << 2300.0, 2300.0, 0.2, 0.2, 1.8294, 1.5632, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0;
  set_internal({"stiffness_posterior", "stiffness_anterior", "rest_length_posterior",
                "rest_length_anterior", "touchdown_posterior", "touchdown_anterior",
                "pivot_posterior", "pivot_anterior", "toe_posterior_x", "toe_posterior_y",
                "toe_anterior_x", "toe_anterior_y", "thrust_posterior", "thrust_anterior"},
               d);
  check_parameters(parameters());
  td_a_ = add_guard(std::make_unique<Touchdown>("touchdown_anterior", kAnterior, terrain_, kStanceA));
  lo_a_ = add_guard(std::make_unique<Liftoff>("liftoff_anterior", kAnterior, kFlight2));
  td_p_ = add_guard(std::make_unique<Touchdown>("touchdown_posterior", kPosterior, terrain_, kStanceP));
  lo_p_ = add_guard(std::make_unique<Liftoff>("liftoff_posterior", kPosterior, kFlight1));
  mc_a_ = add_guard(std::make_unique<MaxCompression>("max_compression_anterior", kAnterior, kStanceAThrust));
  mc_p_ = add_guard(std::make_unique<MaxCompression>("max_compression_posterior", kPosterior, kStancePThrust));
  // The constraint guards are transitions (so a toe that starts below the ground
  // is masked until it is above it, like every touchdown) into a phase whose only
  // guard fails at once.
  ds_p_ = add_guard(std::make_unique<Touchdown>("double_stance_posterior", kPosterior, terrain_,
                                                kDoubleStance));
  ds_a_ = add_guard(std::make_unique<Touchdown>("double_stance_anterior", kAnterior, terrain_,
                                                kDoubleStance));
  order_p_ = add_guard(std::make_unique<Touchdown>("order_posterior", kPosterior, terrain_,
                                                   kPhaseOrder));
  const int v_ds = add_guard(std::make_unique<Violation>("double_stance"));
  const int v_order = add_guard(std::make_unique<Violation>("phase_order"));
  // failures: a point of the mid-line (the hips at +-L/2, the CoM) reaches the terrain
  const auto ground = [t = terrain_](double x) { return t.at(x); };
  fall_a_ = add_guard(std::make_unique<BodyPointGroundGuard>("hip_anterior_ground", 1, 2, kHipSpacing, +0.5,
                                                             StrideStatus::kFell, ground));
  fall_p_ = add_guard(std::make_unique<BodyPointGroundGuard>("hip_posterior_ground", 1, 2, kHipSpacing, -0.5,
                                                             StrideStatus::kFell, ground));
  fall_c_ = add_guard(std::make_unique<BodyPointGroundGuard>("com_ground", 1, 2, kHipSpacing, 0.0,
                                                             StrideStatus::kFell, ground));
  auto bound = [](const Guard& g, const CRef& x0, const CRef& p, double) {
    // Along the ballistic flow every guard is y + (s L/2) sin(theta) minus a
    // constant, so |h''| = |-g - (s L/2) sin(theta) thetad^2| <= g + (L/2) thetad^2
    // (the terrain only jumps at its edges).
    (void)g;
    return p[kGravity] + 0.5 * p[kHipSpacing] * x0[5] * x0[5];
  };
  const std::vector<int> falls{fall_a_, fall_p_, fall_c_};
  auto with_falls = [&](std::vector<int> v) {
    v.insert(v.end(), falls.begin(), falls.end());
    return v;
  };
  add_phase(std::make_unique<BallisticFlight>("flight_1", with_falls({td_a_, order_p_}), 3, kGravity,
                                              bound));
  add_phase(std::make_unique<Stance>("stance_anterior", with_falls({lo_a_, mc_a_, ds_p_}), kAnterior,
                                     false));
  add_phase(std::make_unique<BallisticFlight>("flight_2", with_falls({td_p_}), 3, kGravity, bound));
  add_phase(std::make_unique<Stance>("stance_posterior", with_falls({lo_p_, mc_p_, ds_a_}),
                                     kPosterior, false));
  add_phase(std::make_unique<BallisticFlight>("double_stance", std::vector<int>{v_ds}, 3, kGravity, bound));
  add_phase(std::make_unique<BallisticFlight>("phase_order", std::vector<int>{v_order}, 3, kGravity, bound));
  add_phase(std::make_unique<Stance>("stance_anterior_thrust", with_falls({lo_a_, ds_p_}), kAnterior,
                                     true));
  add_phase(std::make_unique<Stance>("stance_posterior_thrust", with_falls({lo_p_, ds_a_}),
                                     kPosterior, true));
  add_section(std::make_shared<PosteriorLiftoffSection>(lo_p_, leg_, terrain_));
}

void Minitaur::check_parameters(const CRef& v) const {
  const char* names[] = {"mass", "inertia", "hip_spacing", "gravity"};
  for (int i = 0; i < 4; ++i)
    if (!(v[i] > 0.0) || !std::isfinite(v[i]))
      throw InvalidArgument(names[i], "must be finite and > 0, got " + format_value(v[i]));
  if (!std::isfinite(v[kStartX])) throw InvalidArgument("start_x", "must be finite, got " + format_value(v[kStartX]));
}

double Minitaur::energy(int phase, const CRef& x, const CRef& p) const {
  return energy_t<double>(phase, x, p);
}

void Minitaur::energy_gradient(int phase, const CRef& x, const CRef& p, VRef ex, VRef ep) const {
  const ad::Seeded s(x, p);
  const AD e = energy_t<AD>(phase, s.x, s.p);
  ad::derivatives_into(e, 0, ex);
  ad::derivatives_into(e, x.size(), ep);
}

double Minitaur::leg_angle(Leg leg, const CRef& x, const CRef& p) {
  return leg_angle_t<double>(slots(leg), x, p);
}

double Minitaur::leg_angle(Leg leg, const CRef& x, const CRef& p, VRef gx, VRef gp) {
  const ad::Seeded s(x, p);
  const AD a = leg_angle_t<AD>(slots(leg), s.x, s.p);
  ad::derivatives_into(a, 0, gx);
  ad::derivatives_into(a, x.size(), gp);
  return a.value();
}

Vec Minitaur::torso_state(const Vec& z, const Eigen::Vector2d& toe, double hip_spacing) const {
  if (z.size() != kNx) throw InvalidArgument("z", "expected size 6");
  return lift_t<double>(leg_, z, toe.x(), toe.y(), hip_spacing);
}

Vec Minitaur::section_state(const Vec& x, const Eigen::Vector2d& toe, double hip_spacing) const {
  if (x.size() != kNx) throw InvalidArgument("x", "expected size 6");
  return project_t<double>(leg_, x, toe.x(), toe.y(), hip_spacing);
}

void Minitaur::stance_force(Leg leg, const CRef& x, const CRef& p, Eigen::Vector2d& F, double& M,
                            bool thrust) const {
  V2<double> f;
  stance_force_t<double>(slots(leg), x, p, thrust, f, M);
  F = f;
}

LegLoad Minitaur::leg_load(Leg leg, const CRef& x, const CRef& p, bool thrust) const {
  const LegSlots sl = slots(leg);
  LegLoad r;
  Eigen::Vector2d F;
  double M;
  stance_force(leg, x, p, F, M, thrust);
  r.grf_x = F.x();
  r.grf_y = F.y();
  const V2<double> H = body_point<double>(sl.s, x, p);
  const Eigen::Vector2d d = H - Eigen::Vector2d(p[sl.tx], p[sl.ty]);
  r.length = d.norm();
  r.angle = std::atan2(d.y(), d.x());
  const double phi = r.angle - x[2];
  if (!leg_.reachable(r.length))
    StrideError::raise(StrideStatus::kInvalidState, "virtual leg length outside the five-bar range",
                       "", 0.0, Vec(x));
  leg_.inverse_t(r.length, phi, r.q1, r.q2);
  // Virtual leg rates: ld = u . dH, thetad_v = (d x dH) / l^2 (the toe is fixed),
  // relative rate phid = thetad_v - thetad; motor rates from J (2.1).
  const Eigen::Vector2d e(std::cos(x[2]), std::sin(x[2])), ep(-e.y(), e.x());
  const Eigen::Vector2d dH = Eigen::Vector2d(x[3], x[4]) + 0.5 * sl.s * p[kHipSpacing] * x[5] * ep;
  const double ld = d.dot(dH) / r.length;
  const double thd = (d.x() * dH.y() - d.y() * dH.x()) / (r.length * r.length);
  const Eigen::Matrix2d J = leg_.jacobian(r.q1, r.q2).leftCols(2);
  const Eigen::Vector2d dq = J.lu().solve(Eigen::Vector2d(ld, thd - x[5]));
  r.dq1 = dq.x();
  r.dq2 = dq.y();
  // Generalised leg forces of (2.2), from the force F the leg exerts on the hip:
  // the axial force F_l = F . u (conjugate to l_v) and F_theta = d x F, the
  // torque of F about the toe (conjugate to theta_v).
  const double Fl = F.dot(d) / r.length;
  const double Ft = d.x() * F.y() - d.y() * F.x();
  const Eigen::Vector2d tau = leg_.motor_torques(r.q1, r.q2, Fl, Ft);
  r.tau1 = tau.x();
  r.tau2 = tau.y();
  return r;
}

std::shared_ptr<const Section> Minitaur::posterior_liftoff_section() const { return section("posterior_liftoff"); }

}  // namespace stridemap
