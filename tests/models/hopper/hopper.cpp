#include "hopper.hpp"

#include <cmath>
#include <string>

#include "stridemap/hybrid/ballistic_flight.hpp"
#include "stridemap/hybrid/common_guards.hpp"
#include "stridemap/models/leg_length.hpp"

namespace stridemap::testing {

namespace {

using H = Hopper;

/// Touchdown: h = y - l0 cos(gamma). Reset: toe_x = x + l0 sin(gamma), had_stance = 1.
class Touchdown final : public Guard {
 public:
  Touchdown() : Guard("touchdown", CrossingDirection::kDecreasing) {}
  double value(const CRef& x, const CRef& p) const override {
    return x[1] - p[H::kLegLength] * std::cos(p[H::kTouchdownAngle]);
  }
  void gradient(const CRef&, const CRef& p, VRef hx, VRef hp) const override {
    hx.setZero();
    hp.setZero();
    hx[1] = 1.0;
    hp[H::kLegLength] = -std::cos(p[H::kTouchdownAngle]);
    hp[H::kTouchdownAngle] = p[H::kLegLength] * std::sin(p[H::kTouchdownAngle]);
  }
  int target_phase(int) const override { return H::kStance; }
  void reset(const CRef& x, const CRef& p, VRef xp, VRef pp) const override {
    xp = x;
    pp = p;
    pp[H::kToeX] = x[0] + p[H::kLegLength] * std::sin(p[H::kTouchdownAngle]);
    pp[H::kHadStance] = 1.0;
  }
  void reset_jacobian(const CRef&, const CRef& p, MRef D) const override {
    D.setIdentity();
    const int nx = 4, r = nx + H::kToeX;
    D.row(r).setZero();
    D(r, 0) = 1.0;
    D(r, nx + H::kLegLength) = std::sin(p[H::kTouchdownAngle]);
    D(r, nx + H::kTouchdownAngle) = p[H::kLegLength] * std::cos(p[H::kTouchdownAngle]);
    D.row(nx + H::kHadStance).setZero();
  }
};

/// Liftoff: h = l0 - |(x - toe_x, y)|.
class Liftoff final : public Guard {
 public:
  Liftoff() : Guard("liftoff", CrossingDirection::kDecreasing) {}
  double value(const CRef& x, const CRef& p) const override {
    return p[H::kLegLength] - std::hypot(x[0] - p[H::kToeX], x[1]);
  }
  void gradient(const CRef& x, const CRef& p, VRef hx, VRef hp) const override {
    const double dx = x[0] - p[H::kToeX], dy = x[1], l = std::hypot(dx, dy);
    hx.setZero();
    hp.setZero();
    hx[0] = -dx / l;
    hx[1] = -dy / l;
    hp[H::kToeX] = dx / l;
    hp[H::kLegLength] = 1.0;
  }
  int target_phase(int) const override { return H::kFlight; }
};

/// Stance: m xdd = F dx / l, m ydd = F dy / l - m g, F = k c + k3 c^3, c = l0 - l.
/// With a = F / (m l): da/dl = -(F' l + F) / (m l^2), F' = dF/dc = k + 3 k3 c^2.
class Stance final : public Phase {
 public:
  explicit Stance(std::vector<int> guards) : Phase("stance", std::move(guards), StrideStatus::kNoLiftoff) {}
  void vector_field(const CRef& x, const CRef& p, VRef f) const override {
    const double dx = x[0] - p[H::kToeX], dy = x[1], l = std::hypot(dx, dy);
    require_leg_length(l, 1e-9 * p[H::kLegLength], "leg length", x.data(), 4);
    const double c = p[H::kLegLength] - l;
    const double a = (p[H::kStiffness] * c + p[H::kHardening] * c * c * c) / (p[H::kMass] * l);
    f << x[2], x[3], a * dx, a * dy - p[H::kGravity];
  }
  void jacobians(const CRef& x, const CRef& p, MRef fx, MRef fp) const override {
    const double m = p[H::kMass], k = p[H::kStiffness], k3 = p[H::kHardening];
    const double dx = x[0] - p[H::kToeX], dy = x[1], l = std::hypot(dx, dy);
    const double c = p[H::kLegLength] - l;
    const double F = k * c + k3 * c * c * c, dF = k + 3.0 * k3 * c * c;
    const double a = F / (m * l), dadl = -(dF * l + F) / (m * l * l);
    const double ax = dadl * dx / l, ay = dadl * dy / l;
    set_zero(fx);
    fx(0, 2) = 1.0;
    fx(1, 3) = 1.0;
    fx(2, 0) = a + ax * dx;
    fx(2, 1) = ay * dx;
    fx(3, 0) = ax * dy;
    fx(3, 1) = a + ay * dy;
    set_zero(fp);
    fp(2, H::kToeX) = -fx(2, 0);
    fp(3, H::kToeX) = -fx(3, 0);
    fp(2, H::kMass) = -a / m * dx;
    fp(3, H::kMass) = -a / m * dy;
    fp(2, H::kStiffness) = c / (m * l) * dx;
    fp(3, H::kStiffness) = c / (m * l) * dy;
    fp(2, H::kHardening) = c * c * c / (m * l) * dx;
    fp(3, H::kHardening) = c * c * c / (m * l) * dy;
    fp(2, H::kLegLength) = dF / (m * l) * dx;
    fp(3, H::kLegLength) = dF / (m * l) * dy;
    fp(3, H::kGravity) = -1.0;
  }
  int kinematic_rows() const override { return 2; }
};

/// Section at the flight apex: z = (y, xd), lift x0 = (0, y, xd, 0).
class ApexSection final : public Section {
 public:
  explicit ApexSection(int apex_guard) : Section("apex", {"y", "xd"}, H::kFlight, apex_guard, {H::kFlight}) {}
  bool accepts(const CRef&, const CRef& p) const override { return p[H::kHadStance] > 0.5; }
  void lift(const CRef& z, const CRef& p, VRef x0, VRef p0) const override {
    if (!(z[0] > 0.0))
      StrideError::raise(StrideStatus::kInvalidState, "apex height y must be > 0", "flight", 0.0, Vec(z));
    x0 << 0.0, z[0], z[1], 0.0;
    p0 = p;
    p0[H::kToeX] = 0.0;
    p0[H::kHadStance] = 0.0;
  }
  void lift_jacobian(const CRef&, const CRef&, MRef xz, MRef xp, MRef pz, MRef pp) const override {
    xz.setZero();
    xz(1, 0) = 1.0;
    xz(2, 1) = 1.0;
    xp.setZero();
    pz.setZero();
    pp.setIdentity();
    pp(H::kToeX, H::kToeX) = 0.0;
    pp(H::kHadStance, H::kHadStance) = 0.0;
  }
  void project(const CRef& x, const CRef&, VRef z) const override { z << x[1], x[2]; }
  void project_jacobian(const CRef&, const CRef&, MRef zx, MRef zp) const override {
    zx.setZero();
    zx(0, 1) = 1.0;
    zx(1, 2) = 1.0;
    zp.setZero();
  }
};

}  // namespace

Hopper::Hopper(double mass, double stiffness, double hardening, double leg_length, double gravity) {
  set_states({"x", "y", "xd", "yd"});
  Vec v(5);
  v << mass, stiffness, hardening, leg_length, gravity;
  set_parameters({"mass", "stiffness", "hardening", "leg_length", "gravity"}, v,
                 {"kg", "N/m", "N/m^3", "m", "m/s^2"});
  set_internal({"touchdown_angle", "toe_x", "had_stance"}, Vec::Zero(3));
  check_parameters(parameters());
  touchdown_ = add_guard(std::make_unique<Touchdown>());
  liftoff_ = add_guard(std::make_unique<Liftoff>());
  apex_ = add_guard(std::make_unique<ApexGuard>("apex", 3));
  fall_ = add_guard(std::make_unique<GroundGuard>("fall", 1));
  // |h''| along the ballistic flow: the touchdown and fall guards are y(t), |y''| = g;
  // the apex guard yd(t) is linear.
  auto bound = [](const Guard& g, const CRef&, const CRef& p, double) {
    return g.name() == "apex" ? 0.0 : p[kGravity];
  };
  add_phase(std::make_unique<BallisticFlight>("flight", std::vector<int>{touchdown_, apex_, fall_}, 2,
                                              kGravity, bound));
  add_phase(std::make_unique<Stance>(std::vector<int>{liftoff_, fall_}));
  add_section(std::make_shared<ApexSection>(apex_));
}

void Hopper::check_parameters(const CRef& v) const {
  const char* names[] = {"mass", "stiffness", "hardening", "leg_length", "gravity"};
  for (int i = 0; i < 5; ++i) {
    const bool ok = std::isfinite(v[i]) && (i == kHardening ? v[i] >= 0.0 : v[i] > 0.0);
    if (!ok) throw InvalidArgument(names[i], "must be finite and > 0 (hardening >= 0), got " + std::to_string(v[i]));
  }
}

double Hopper::energy(int phase, const CRef& x, const CRef& p) const {
  const double m = p[kMass], g = p[kGravity];
  double e = 0.5 * m * (x[2] * x[2] + x[3] * x[3]) + m * g * x[1];
  if (phase == kStance) {
    const double c = p[kLegLength] - std::hypot(x[0] - p[kToeX], x[1]);
    e += 0.5 * p[kStiffness] * c * c + 0.25 * p[kHardening] * c * c * c * c;
  }
  return e;
}

void Hopper::energy_gradient(int phase, const CRef& x, const CRef& p, VRef ex, VRef ep) const {
  const double m = p[kMass], g = p[kGravity];
  ex.setZero();
  ep.setZero();
  ex[1] = m * g;
  ex[2] = m * x[2];
  ex[3] = m * x[3];
  ep[kMass] = 0.5 * (x[2] * x[2] + x[3] * x[3]) + g * x[1];
  ep[kGravity] = m * x[1];
  if (phase == kStance) {
    const double dx = x[0] - p[kToeX], dy = x[1], l = std::hypot(dx, dy);
    const double c = p[kLegLength] - l;
    const double F = p[kStiffness] * c + p[kHardening] * c * c * c;  // dE/dc
    ex[0] -= F * dx / l;
    ex[1] -= F * dy / l;
    ep[kToeX] = F * dx / l;
    ep[kLegLength] = F;
    ep[kStiffness] = 0.5 * c * c;
    ep[kHardening] = 0.25 * c * c * c * c;
  }
}

std::shared_ptr<const Section> Hopper::apex_section() const { return section("apex"); }

}  // namespace stridemap::testing
