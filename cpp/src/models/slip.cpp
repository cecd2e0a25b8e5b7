#include "stridemap/models/slip.hpp"

#include <cmath>

#include "stridemap/core/multiversion.hpp"
#include "stridemap/hybrid/ballistic_flight.hpp"
#include "stridemap/hybrid/common_guards.hpp"
#include "stridemap/models/leg_length.hpp"

namespace stridemap {

namespace {

using S = Slip;

/// Touchdown: h = y - l0 cos(gamma). Reset: toe_x = x + l0 sin(gamma), had_stance = 1.
class Touchdown final : public Guard {
 public:
  Touchdown() : Guard("touchdown", CrossingDirection::kDecreasing) {}
  double value(const CRef& x, const CRef& p) const override {
    return x[1] - p[S::kLegLength] * std::cos(p[S::kTouchdownAngle]);
  }
  void gradient(const CRef&, const CRef& p, VRef hx, VRef hp) const override {
    hx.setZero();
    hp.setZero();
    hx[1] = 1.0;
    hp[S::kLegLength] = -std::cos(p[S::kTouchdownAngle]);
    hp[S::kTouchdownAngle] = p[S::kLegLength] * std::sin(p[S::kTouchdownAngle]);
  }
  int target_phase(int) const override { return S::kStance; }
  void reset(const CRef& x, const CRef& p, VRef xp, VRef pp) const override {
    xp = x;
    pp = p;
    pp[S::kToeX] = x[0] + p[S::kLegLength] * std::sin(p[S::kTouchdownAngle]);
    pp[S::kHadStance] = 1.0;
  }
  void reset_jacobian(const CRef&, const CRef& p, MRef D) const override {
    D.setIdentity();
    const int nx = 4, r = nx + S::kToeX;
    D.row(r).setZero();
    D(r, 0) = 1.0;
    D(r, nx + S::kLegLength) = std::sin(p[S::kTouchdownAngle]);
    D(r, nx + S::kTouchdownAngle) = p[S::kLegLength] * std::cos(p[S::kTouchdownAngle]);
    D.row(nx + S::kHadStance).setZero();
  }
};

/// Liftoff: h = l0 - sqrt((x - toe_x)^2 + y^2).
class Liftoff final : public Guard {
 public:
  Liftoff() : Guard("liftoff", CrossingDirection::kDecreasing) {}
  double value(const CRef& x, const CRef& p) const override {
    const double dx = x[0] - p[S::kToeX], dy = x[1];
    return p[S::kLegLength] - std::sqrt(dx * dx + dy * dy);
  }
  void gradient(const CRef& x, const CRef& p, VRef hx, VRef hp) const override {
    const double dx = x[0] - p[S::kToeX], dy = x[1], l = std::sqrt(dx * dx + dy * dy);
    hx.setZero();
    hp.setZero();
    hx[0] = -dx / l;
    hx[1] = -dy / l;
    hp[S::kToeX] = dx / l;
    hp[S::kLegLength] = 1.0;
  }
  int target_phase(int) const override { return S::kFlight; }
};

/// The stance field on arrays (l = |toe -> CoM|; the leg's length is far from overflow or
/// underflow, so sqrt(dx^2 + dy^2) serves, not the slower std::hypot).
STRIDEMAP_MULTIVERSION void stance_field(const double* x, const double* p, double* f) {
  const double m = p[S::kMass], k = p[S::kStiffness], l0 = p[S::kLegLength], g = p[S::kGravity];
  const double dx = x[0] - p[S::kToeX], dy = x[1], l = std::sqrt(dx * dx + dy * dy);
  require_leg_length(l, 1e-9 * l0, "leg length", x, 4);
  const double c = k * (l0 - l) / (m * l);
  f[0] = x[2];
  f[1] = x[3];
  f[2] = c * dx;
  f[3] = c * dy - g;
}

/// Stance: m xdd = k (l0 - l) dx / l, m ydd = k (l0 - l) y / l - m g.
class Stance final : public Phase {
 public:
  Stance(std::vector<int> guards) : Phase("stance", std::move(guards), StrideStatus::kNoLiftoff) {
    set_field_kernel(&kernel);
  }
  void vector_field(const CRef& x, const CRef& p, VRef f) const override {
    stance_field(x.data(), p.data(), f.data());
  }
  void jacobians(const CRef& x, const CRef& p, MRef fx, MRef fp) const override {
    const double m = p[S::kMass], k = p[S::kStiffness], l0 = p[S::kLegLength];
    const double dx = x[0] - p[S::kToeX], dy = x[1], l = std::sqrt(dx * dx + dy * dy);
    const double c = k * (l0 - l) / (m * l);
    // d c / d l = -k l0 / (m l^2); dl/d(dx, dy) = (dx, dy)/l.
    const double dcdl = -k * l0 / (m * l * l);
    const double cx = dcdl * dx / l, cy = dcdl * dy / l;
    set_zero(fx);
    fx(0, 2) = 1.0;
    fx(1, 3) = 1.0;
    fx(2, 0) = c + cx * dx;
    fx(2, 1) = cy * dx;
    fx(3, 0) = cx * dy;
    fx(3, 1) = c + cy * dy;
    set_zero(fp);
    fp(2, S::kToeX) = -fx(2, 0);
    fp(3, S::kToeX) = -fx(3, 0);
    fp(2, S::kMass) = -c * dx / m;
    fp(3, S::kMass) = -c * dy / m;
    fp(2, S::kStiffness) = c / k * dx;
    fp(3, S::kStiffness) = c / k * dy;
    fp(2, S::kLegLength) = k / (m * l) * dx;
    fp(3, S::kLegLength) = k / (m * l) * dy;
    fp(3, S::kGravity) = -1.0;
  }

 private:
  static void kernel(const Phase&, const double* x, const double* p, double* f) { stance_field(x, p, f); }
};

/// Section at the flight apex: z = (y, xd), lift x0 = (0, y, xd, 0).
class ApexSection final : public Section {
 public:
  ApexSection(int apex_guard)
      : Section("apex", {"y", "xd"}, S::kFlight, apex_guard, {S::kFlight}) {}
  bool accepts(const CRef&, const CRef& p) const override { return p[S::kHadStance] > 0.5; }
  void lift(const CRef& z, const CRef& p, VRef x0, VRef p0) const override {
    if (!(z[0] > 0.0))
      StrideError::raise(StrideStatus::kInvalidState, "apex height y must be > 0", "flight", 0.0,
                         Vec(z));
    x0 << 0.0, z[0], z[1], 0.0;
    p0 = p;
    p0[S::kToeX] = 0.0;
    p0[S::kHadStance] = 0.0;
  }
  void lift_jacobian(const CRef&, const CRef&, MRef xz, MRef xp, MRef pz, MRef pp) const override {
    xz.setZero();
    xz(1, 0) = 1.0;
    xz(2, 1) = 1.0;
    xp.setZero();
    pz.setZero();
    pp.setIdentity();
    pp(S::kToeX, S::kToeX) = 0.0;
    pp(S::kHadStance, S::kHadStance) = 0.0;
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

Slip::Slip(double mass, double stiffness, double leg_length, double gravity) {
  set_states({"x", "y", "xd", "yd"});
  Vec v(4);
  v << mass, stiffness, leg_length, gravity;
  set_parameters({"mass", "stiffness", "leg_length", "gravity"}, v, {"kg", "N/m", "m", "m/s^2"});
  Vec d(3);
  d << 0.0, 0.0, 0.0;
  set_internal({"touchdown_angle", "toe_x", "had_stance"}, d);
  check_parameters(parameters());
  touchdown_ = add_guard(std::make_unique<Touchdown>());
  liftoff_ = add_guard(std::make_unique<Liftoff>());
  apex_ = add_guard(std::make_unique<ApexGuard>("apex", 3));
  fall_ = add_guard(std::make_unique<GroundGuard>("fall", 1));
  const Guard* apex = &guard(apex_);  // compared by address: the bound runs in every flight
  auto bound = [apex](const Guard& g, const CRef&, const CRef& p, double) {
    // |h''| along the ballistic flow: touchdown and fall guards are y(t) (|y''| = g);
    // the apex guard yd(t) is linear.
    return &g == apex ? 0.0 : p[kGravity];
  };
  add_phase(std::make_unique<BallisticFlight>("flight", std::vector<int>{touchdown_, apex_, fall_},
                                              2, kGravity, bound));
  add_phase(std::make_unique<Stance>(std::vector<int>{liftoff_, fall_}));
  add_section(std::make_shared<ApexSection>(apex_));
}

void Slip::check_parameters(const CRef& v) const {
  const char* names[] = {"mass", "stiffness", "leg_length", "gravity"};
  for (int i = 0; i < 4; ++i)
    if (!(v[i] > 0.0) || !std::isfinite(v[i]))
      throw InvalidArgument(names[i], "must be finite and > 0, got " + format_value(v[i]));
}

double Slip::energy(int phase, const CRef& x, const CRef& p) const {
  const double m = p[kMass], k = p[kStiffness], l0 = p[kLegLength], g = p[kGravity];
  double e = 0.5 * m * (x[2] * x[2] + x[3] * x[3]) + m * g * x[1];
  if (phase == kStance) {
    const double l = std::hypot(x[0] - p[kToeX], x[1]);
    e += 0.5 * k * (l0 - l) * (l0 - l);
  }
  return e;
}

void Slip::energy_gradient(int phase, const CRef& x, const CRef& p, VRef ex, VRef ep) const {
  const double m = p[kMass], k = p[kStiffness], l0 = p[kLegLength], g = p[kGravity];
  ex.setZero();
  ep.setZero();
  ex[1] = m * g;
  ex[2] = m * x[2];
  ex[3] = m * x[3];
  ep[kMass] = 0.5 * (x[2] * x[2] + x[3] * x[3]) + g * x[1];
  ep[kGravity] = m * x[1];
  if (phase == kStance) {
    const double dx = x[0] - p[kToeX], dy = x[1], l = std::hypot(dx, dy);
    const double dEdl = -k * (l0 - l);
    ex[0] += dEdl * dx / l;
    ex[1] += dEdl * dy / l;
    ep[kToeX] = -dEdl * dx / l;
    ep[kStiffness] = 0.5 * (l0 - l) * (l0 - l);
    ep[kLegLength] = k * (l0 - l);
  }
}

std::shared_ptr<const Section> Slip::apex_section() const { return section("apex"); }

}  // namespace stridemap
