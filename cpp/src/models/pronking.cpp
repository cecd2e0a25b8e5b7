#include "stridemap/models/pronking.hpp"

#include <cmath>
#include <limits>
#include <type_traits>

#include "stridemap/core/multiversion.hpp"
#include "stridemap/hybrid/ad_guard.hpp"
#include "stridemap/hybrid/common_guards.hpp"
#include "stridemap/hybrid/trig_form_guard.hpp"
#include "stridemap/models/leg_length.hpp"
#include "stridemap/models/pronking_terms.hpp"

namespace stridemap {

namespace {

using namespace pronking;
using ad::AD;
using P = Pronking;

/// The vector field of a phase of kind @p kind in double on arrays (x: kNx, p:
/// kNp), the hot path of a stride.
STRIDEMAP_MULTIVERSION void pronk_field(int kind, bool seed_mass_form, const double* x, const double* p,
                                        double* f) {
  const CRef xr(Eigen::Map<const Vec>(x, kNx)), pr(Eigen::Map<const Vec>(p, kNp));
  VRef fr(Eigen::Map<Vec>(f, kNx));
  if (kind == P::kFlight)
    flight_rhs<double>(xr, pr, fr);
  else
    stance_rhs<double>(xr, pr, P::in_stance(P::kBack, kind), P::in_stance(P::kFront, kind), seed_mass_form, fr);
}

/// A phase whose vector field is a template evaluated in double and, for the
/// Jacobians, in AD.
class PronkPhase final : public Phase {
 public:
  PronkPhase(std::string name, std::vector<int> guards, int kind, bool seed_mass_form)
      : Phase(std::move(name), std::move(guards),
              kind == P::kFlight ? StrideStatus::kNoTouchdown : StrideStatus::kNoLiftoff),
        kind_(kind),
        seed_(seed_mass_form) {
    set_field_kernel(&kernel);
  }

  template <class T>
  void rhs(const CRefT<T>& x, const CRefT<T>& p, RefT<T> f) const {
    if (kind_ == P::kFlight)
      flight_rhs<T>(x, p, f);
    else
      stance_rhs<T>(x, p, P::in_stance(P::kBack, kind_), P::in_stance(P::kFront, kind_), seed_, f);
  }

  void vector_field(const CRef& x, const CRef& p, VRef f) const override {
    pronk_field(kind_, seed_, x.data(), p.data(), f.data());
  }

  void jacobians(const CRef& x, const CRef& p, MRef fx, MRef fp) const override {
    const ad::Seeded s(x, p);
    ad::VecT<AD> f(kNx);
    rhs<AD>(s.x, s.p, f);
    ad::jacobian_into(f, 0, fx);
    ad::jacobian_into(f, x.size(), fp);
  }

  void jacobians_for_columns(const CRef& x, const CRef& p, const std::vector<int>& columns, MRef fx,
                             MRef fp) const override {
    auto f = [this](const auto& xs, const auto& ps, auto& out) {
      using T = typename std::decay_t<decltype(xs)>::Scalar;
      rhs<T>(xs, ps, out);
    };
    ad::column_jacobians(f, x, p, columns, fx, fp);
  }

  bool variational_product(const CRef& x, const CRef& p, int nc, const double* Sx, const Mat& Sp,
                           const std::vector<int>& active, double* dSx) const override {
    auto f = [this](const auto& xs, const auto& ps, auto& out) {
      using T = typename std::decay_t<decltype(xs)>::Scalar;
      rhs<T>(xs, ps, out);
    };
    return ad::directional_derivatives(f, x, p, nc, Sx, Sp, active, dSx);
  }
  int kinematic_rows() const override { return 3; }  // (xd, yd, thetad)

 private:
  static void kernel(const Phase& phase, const double* x, const double* p, double* f) {
    const auto& ph = static_cast<const PronkPhase&>(phase);
    pronk_field(ph.kind_, ph.seed_, x, p, f);
  }
  int kind_;
  bool seed_;
};

int stance_phase(bool b, bool f) {
  if (b && f) return P::kDouble;
  if (b) return P::kStanceB;
  if (f) return P::kStanceF;
  return P::kFlight;
}

const char* leg_name(int leg) { return leg == 0 ? "back" : "front"; }

/// Touchdown of leg i: h = H_i,y - L cos(gamma_i(clock_i)).
class Touchdown final : public TrigFormGuard<Touchdown, ad::AdResetGuard<Touchdown>> {
 public:
  explicit Touchdown(int leg)
      : TrigFormGuard(std::string("touchdown_") + leg_name(leg), CrossingDirection::kDecreasing),
        leg_(leg) {}
  template <class T>
  T eval(const CRefT<T>& x, const CRefT<T>& p) const {
    T g, gd, gdd;
    air_leg<T>(leg_, x, p, g, gd, gdd);
    return x[1] + leg_index(leg_).s * p[kHalfHipSpacing] * sin(x[2]) - p[kLegLength] * cos(g);
  }
  // The hot path (TrigFormGuard) from the pitch's sin and cos (the gradient stays with
  // eval<AD>): dh/dt = yd + s d cos(theta) thetad + L sin(gamma) dgamma/dclock clockd along f.
  int trig_state() const override { return 2; }
  /// toe_i = H_i,x + L sin(gamma_i), had_i = 1.
  template <class T>
  void reset_t(const CRefT<T>& x, const CRefT<T>& p, RefT<T>, RefT<T> pp) const {
    const LegIndex li = leg_index(leg_);
    T g, gd, gdd;
    air_leg<T>(leg_, x, p, g, gd, gdd);
    pp[li.toe] = x[0] + li.s * p[kHalfHipSpacing] * cos(x[2]) + p[kLegLength] * sin(g);
    pp[li.had] = T(1.0);
  }
  int target_phase(int from) const override {
    const bool b = P::in_stance(P::kBack, from) || leg_ == 0;
    const bool f = P::in_stance(P::kFront, from) || leg_ == 1;
    return stance_phase(b, f);
  }
  /// The leg's angle and its rate along f by the swing in dual numbers (the
  /// polynomial's derivative cancels to 1e-12 near the end of the positioning: the
  /// dual numbers round it as the gradient's automatic differentiation does).
  void trig_form(const CRef& x, const CRef& p, const double* f, double sn, double c, double& h,
                 double& hdot) const {
    using ad::Dual;
    const LegIndex li = leg_index(leg_);
    const Dual clock(x[li.clock], Eigen::Matrix<double, 1, 1>(f ? f[li.clock] : 0.0));
    Dual g, gd, gdd;
    swing<Dual>(clock, Dual(p[li.swing_angle]), Dual(p[li.swing_rate]), Dual(p[li.gamma_td]),
                Dual(p[kPositioningTime]), g, gd, gdd);
    double sg, cg;
    sincos(g.value(), sg, cg);
    const double sd = li.s * p[kHalfHipSpacing], L = p[kLegLength];
    h = x[1] + sd * sn - L * cg;
    hdot = f ? f[1] + sd * c * f[2] + L * sg * g.derivatives()[0] : 0.0;
  }

 private:
  int leg_;
};

/// Liftoff of leg i: h = k (L - l_i) - b ld_i (axial force; see the header).
class Liftoff final : public TrigFormGuard<Liftoff, ad::AdResetGuard<Liftoff>> {
 public:
  explicit Liftoff(int leg)
      : TrigFormGuard(std::string("liftoff_") + leg_name(leg), CrossingDirection::kDecreasing),
        leg_(leg) {}
  template <class T>
  T eval(const CRefT<T>& x, const CRefT<T>& p) const {
    return axial_force<T>(stance_leg<T>(leg_, x, p), p);
  }
  // The hot path (TrigFormGuard) from the pitch's sin and cos (the gradient stays with eval<AD>).
  int trig_state() const override { return 2; }
  /// swing_angle_i = gamma_i, swing_rate_i = gammad_i (stance kinematics), clock_i = 0.
  template <class T>
  void reset_t(const CRefT<T>& x, const CRefT<T>& p, RefT<T> xp, RefT<T> pp) const {
    const LegIndex li = leg_index(leg_);
    T g, gd;
    pronking::stance_leg_angle<T>(leg_, x, p, g, gd);
    pp[li.swing_angle] = g;
    pp[li.swing_rate] = gd;
    xp[li.clock] = T(0.0);
  }
  int target_phase(int from) const override {
    const bool b = P::in_stance(P::kBack, from) && leg_ != 0;
    const bool f = P::in_stance(P::kFront, from) && leg_ != 1;
    return stance_phase(b, f);
  }
  /// h = k (L - l) - b ld with d = H - T, l = |d|, ld = d . v / l (v = dH/dt); along f,
  /// dl/dt = d . dd / l and d(ld)/dt = (dd . v + d . dv) / l - ld (dl/dt) / l, where
  /// dd = dH/dt along f and dv = d^2H/dt^2 along f.
  void trig_form(const CRef& x, const CRef& p, const double* f, double sn, double c, double& h,
                 double& hdot) const {
    const LegIndex li = leg_index(leg_);
    const double sd = li.s * p[kHalfHipSpacing], k = p[kStiffness], b = p[kDamping];
    const double dx = x[0] + sd * c - p[li.toe], dy = x[1] + sd * sn;
    const double l = std::sqrt(dx * dx + dy * dy);
    const double ux = dx / l, uy = dy / l;
    const double vx = x[3] - sd * sn * x[5], vy = x[4] + sd * c * x[5];
    const double ld = ux * vx + uy * vy;
    h = k * (p[kLegLength] - l) - b * ld;
    if (!f) {
      hdot = 0.0;
      return;
    }
    const double ddx = f[0] - sd * sn * f[2], ddy = f[1] + sd * c * f[2];
    const double dvx = f[3] - sd * (c * f[2] * x[5] + sn * f[5]);
    const double dvy = f[4] + sd * (c * f[5] - sn * f[2] * x[5]);
    const double ldot = ux * ddx + uy * ddy;
    const double lddot = (ddx * vx + ddy * vy + dx * dvx + dy * dvy) / l - ld * ldot / l;
    hdot = -k * ldot - b * lddot;
  }

 private:
  int leg_;
};

/// End of the positioning of leg i: h = T_p - clock_i (no-op). The air trajectory's
/// fifth derivative jumps there; stopping the integrator at it restarts the
/// high-order methods on the smooth side.
class Positioned final : public ad::AdGuard<Positioned> {
 public:
  explicit Positioned(int leg)
      : AdGuard(std::string("positioned_") + leg_name(leg), CrossingDirection::kDecreasing),
        leg_(leg) {}
  template <class T>
  T eval(const CRefT<T>& x, const CRefT<T>& p) const {
    return p[kPositioningTime] - x[leg_index(leg_).clock];
  }
  void value_and_rate(const CRef& x, const CRef& p, const CRef& f, double& h, double& hdot, VRef,
                      VRef) const override {
    const int clock = leg_index(leg_).clock;
    h = p[kPositioningTime] - x[clock];
    hdot = -f[clock];
  }
  int target_phase(int from) const override { return from; }

 private:
  int leg_;
};

/// The flight apex after both stances and the positioning of both legs.
class ApexSection final : public Section {
 public:
  explicit ApexSection(int apex)
      : Section("apex", {"y", "theta", "xd", "thetad", "gamma_b_td", "gamma_f_td"}, P::kFlight,
                apex, {P::kFlight}) {}
  bool accepts(const CRef& x, const CRef& p) const override {
    if (!(p[kHadB] > 0.5 && p[kHadF] > 0.5)) return false;
    const double Tp = p[kPositioningTime];
    if (x[6] < Tp || x[7] < Tp)
      StrideError::raise(StrideStatus::kConstraintViolated,
                         "the apex came before the legs had been positioned (clocks " +
                             std::to_string(x[6]) + ", " + std::to_string(x[7]) +
                             " s < positioning_time " + std::to_string(Tp) + " s)",
                         "flight", 0.0, Vec(x));
    return true;
  }
  void lift(const CRef& z, const CRef& p, VRef x0, VRef p0) const override {
    const double d = p[kHalfHipSpacing], L = p[kLegLength], Tp = p[kPositioningTime];
    for (int i = 0; i < 2; ++i) {
      const double s = leg_index(i).s;
      const double toe = z[0] + s * d * std::sin(z[1]) - L * std::cos(z[4 + i]);
      if (!(toe > 0.0) || !(std::abs(z[4 + i]) < 1.5))
        StrideError::raise(StrideStatus::kInvalidState,
                           std::string("z is not a flight apex: the ") + leg_name(i) +
                               " toe height y + s d sin(theta) - L cos(gamma_td) = " +
                               std::to_string(toe) + " m must be > 0 and |gamma_td| < 1.5",
                           "flight", 0.0, Vec(z));
    }
    x0 << 0.0, z[0], z[1], z[2], 0.0, z[3], Tp, Tp;
    p0 = p;
    p0[kGammaB] = p0[kSwingAngleB] = z[4];
    p0[kGammaF] = p0[kSwingAngleF] = z[5];
    p0[kSwingRateB] = p0[kSwingRateF] = 0.0;
    p0[kHadB] = p0[kHadF] = 0.0;
  }
  void lift_jacobian(const CRef&, const CRef&, MRef xz, MRef xp, MRef pz, MRef pp) const override {
    xz.setZero();
    xz(1, 0) = xz(2, 1) = xz(3, 2) = xz(5, 3) = 1.0;
    xp.setZero();
    xp(6, kPositioningTime) = xp(7, kPositioningTime) = 1.0;
    pz.setZero();
    pz(kGammaB, 4) = pz(kSwingAngleB, 4) = 1.0;
    pz(kGammaF, 5) = pz(kSwingAngleF, 5) = 1.0;
    pp.setIdentity();
    for (int j : {kGammaB, kGammaF, kSwingAngleB, kSwingAngleF, kSwingRateB, kSwingRateF, kHadB,
                  kHadF})
      pp(j, j) = 0.0;
  }
  void project(const CRef& x, const CRef& p, VRef z) const override {
    z << x[1], x[2], x[3], x[5], p[kGammaB], p[kGammaF];
  }
  void project_jacobian(const CRef&, const CRef&, MRef zx, MRef zp) const override {
    zx.setZero();
    zx(0, 1) = zx(1, 2) = zx(2, 3) = zx(3, 5) = 1.0;
    zp.setZero();
    zp(4, kGammaB) = zp(5, kGammaF) = 1.0;
  }
};

template <class T>
T energy_t(int phase, const CRefT<T>& x, const CRefT<T>& p, bool seed_mass_form) {
  const T m = p[kBodyMass] + 2.0 * p[kLegMass], g = p[kGravity];
  if (phase == P::kFlight) {
    const AirKinematics<T> k = air_kinematics<T>(x, p);
    T e = 0.5 * p[kBodyMass] * (x[3] * x[3] + x[4] * x[4]) + 0.5 * p[kBodyInertia] * x[5] * x[5];
    for (int i = 0; i < 2; ++i) {
      const T vx = x[3] + k.rdx[i], vy = x[4] + k.rdy[i];
      e += 0.5 * p[kLegMass] * (vx * vx + vy * vy) + 0.5 * p[kLegInertia] * k.gd[i] * k.gd[i];
    }
    return e + m * g * (x[1] + k.cy);
  }
  const T Mt = seed_mass_form ? T(p[kBodyMass]) : m;
  T e = 0.5 * Mt * (x[3] * x[3] + x[4] * x[4]) + 0.5 * p[kBodyInertia] * x[5] * x[5] + m * g * x[1];
  for (int i = 0; i < 2; ++i) {
    if (!P::in_stance(static_cast<P::Leg>(i), phase)) continue;
    const StanceLeg<T> s = stance_leg<T>(i, x, p);
    e += 0.5 * p[kStiffness] * (p[kLegLength] - s.l) * (p[kLegLength] - s.l);
  }
  return e;
}

}  // namespace

Pronking::Pronking(const Parameters& q, bool seed_mass_form) : seed_mass_form_(seed_mass_form) {
  set_states({"x", "y", "theta", "xd", "yd", "thetad", "clock_back", "clock_front"});
  static_assert(Parameters::kFields.size() == kNumPhysical, "one field per physical parameter");
  set_parameters(Parameters::names(), q.to_vector(), Parameters::units());
  set_internal({"touchdown_back", "touchdown_front", "torque_back", "torque_front", "toe_back",
                "toe_front", "had_back", "had_front", "swing_angle_back", "swing_angle_front",
                "swing_rate_back", "swing_rate_front"},
               Vec::Zero(kNp - kNumPhysical));
  check_parameters(parameters());
  td_b_ = add_guard(std::make_unique<Touchdown>(kBack));
  td_f_ = add_guard(std::make_unique<Touchdown>(kFront));
  lo_b_ = add_guard(std::make_unique<Liftoff>(kBack));
  lo_f_ = add_guard(std::make_unique<Liftoff>(kFront));
  apex_ = add_guard(std::make_unique<ApexGuard>("apex", 4));
  pos_b_ = add_guard(std::make_unique<Positioned>(kBack));
  pos_f_ = add_guard(std::make_unique<Positioned>(kFront));
  // failures: a hip (s = -1 back, +1 front) or the CoM reaches the ground,
  // h = y + s d sin(theta)
  fall_b_ = add_guard(std::make_unique<BodyPointGroundGuard>("hip_back_ground", 1, 2, kHalfHipSpacing, -1));
  fall_f_ = add_guard(std::make_unique<BodyPointGroundGuard>("hip_front_ground", 1, 2, kHalfHipSpacing, +1));
  fall_c_ = add_guard(std::make_unique<BodyPointGroundGuard>("com_ground", 1, 2, kHalfHipSpacing, 0));
  auto with_falls = [&](std::vector<int> g) {
    g.insert(g.end(), {fall_b_, fall_f_, fall_c_});
    return g;
  };
  add_phase(std::make_unique<PronkPhase>("flight", with_falls({td_b_, td_f_, apex_, pos_b_, pos_f_}), kFlight,
                                         seed_mass_form));
  add_phase(std::make_unique<PronkPhase>("stance_back", with_falls({lo_b_, td_f_}), kStanceB,
                                         seed_mass_form));
  add_phase(std::make_unique<PronkPhase>("stance_front", with_falls({lo_f_, td_b_}), kStanceF,
                                         seed_mass_form));
  add_phase(std::make_unique<PronkPhase>("double_stance", with_falls({lo_b_, lo_f_}), kDouble,
                                         seed_mass_form));
  add_section(std::make_shared<ApexSection>(apex_));
}

void Pronking::check_parameters(const CRef& v) const {
  const auto& names = parameter_names();
  for (int i = 0; i < kNumPhysical; ++i) {
    const bool may_be_zero = i == kDamping || i == kLegMass || i == kLegInertia || i == kLegCom;
    const bool ok = std::isfinite(v[i]) && (may_be_zero ? v[i] >= 0.0 : v[i] > 0.0);
    if (!ok)
      throw InvalidArgument(names[static_cast<std::size_t>(i)],
                            std::string("must be finite and ") + (may_be_zero ? ">= 0" : "> 0") +
                                ", got " + format_value(v[i]));
  }
}

double Pronking::energy(int phase, const CRef& x, const CRef& p) const {
  return energy_t<double>(phase, x, p, seed_mass_form_);
}

void Pronking::energy_gradient(int phase, const CRef& x, const CRef& p, VRef ex, VRef ep) const {
  const ad::Seeded s(x, p);
  const AD e = energy_t<AD>(phase, s.x, s.p, seed_mass_form_);
  ad::derivatives_into(e, 0, ex);
  ad::derivatives_into(e, x.size(), ep);
}

double Pronking::angular_momentum(const CRef& x, const CRef& p) {
  return pronking::angular_momentum<double>(x, p);
}

void Pronking::angular_momentum_coefficients(double theta, double gb, double gf, const CRef& p,
                                             double& D1, double& D2, double& D3) {
  pronk_D<double>(theta, gb, gf, p[kBodyInertia], p[kHalfHipSpacing], p[kLegMass],
                  p[kLegInertia], p[kLegCom], p[kBodyMass] + 2.0 * p[kLegMass], D1, D2, D3);
}

void Pronking::air_leg_angle(Leg leg, const CRef& x, const CRef& p, double& g, double& gd) {
  double gdd;
  pronking::air_leg<double>(leg, x, p, g, gd, gdd);
}

void Pronking::stance_leg_angle(Leg leg, const CRef& x, const CRef& p, double& g, double& gd) {
  pronking::stance_leg_angle<double>(leg, x, p, g, gd);
}

double Pronking::design_inertia(double k, double m, double b, double d) {
  if (!(k > 0.0) || !std::isfinite(k)) throw InvalidArgument("stiffness", "must be finite and > 0, got " + format_value(k));
  if (!(m > 0.0) || !std::isfinite(m)) throw InvalidArgument("mass", "must be finite and > 0, got " + format_value(m));
  if (!(b >= 0.0) || !std::isfinite(b)) throw InvalidArgument("damping", "must be finite and >= 0, got " + format_value(b));
  if (!(d > 0.0) || !std::isfinite(d))
    throw InvalidArgument("half_hip_spacing", "must be finite and > 0, got " + format_value(d));
  // (27), corrected: the double-stance duration is half the period of the vertical
  // oscillation on two legs, T = pi sqrt(m / 2k). (25) with n = 1, omega T = pi, omega
  // from (16): pi^2 I^2 - 2 d^2 k T^2 I + b^2 d^4 T^2 = 0, whose larger root is taken
  // (the seed's "(26)" is the same equation for n = 2, with 4 pi^2 in place of pi^2, and
  // its smaller root; only the n = 1 larger root gives (28)). With T^2 = pi^2 m / 2k the
  // root is (28), I = (1 + sqrt(1 - r)) m d^2 / 2 with r = 2 b^2 / (m k), evaluated in
  // that form: its factors stay in range wherever the result does (d^4 k^2 T^4 of the
  // quadratic's discriminant overflows for d ~ 1e77 already).
  const double q = b / std::sqrt(m) / std::sqrt(k);  // b / sqrt(m k), without overflow
  const double r = 2.0 * q * q;
  if (!(r <= 1.0))
    throw InvalidArgument("damping", "too large: 2 b^2 / (m k) = " + format_value(r) +
                                         " > 1, no real inertia satisfies (25), got damping " + format_value(b));
  const double I = 0.5 * (1.0 + std::sqrt(1.0 - r)) * m * d * d;
  if (!std::isfinite(I) || !(I >= std::numeric_limits<double>::min()))
    throw InvalidArgument("mass, half_hip_spacing",
                          "the design inertia (1 + sqrt(1 - 2 b^2 / (m k))) m d^2 / 2 is outside the range of "
                          "normal doubles for mass " + format_value(m) + " kg and half_hip_spacing " + format_value(d) + " m");
  return I;
}

std::shared_ptr<const Section> Pronking::apex_section() const { return section("apex"); }

}  // namespace stridemap
