#pragma once
/// @file
/// Small hybrid systems with known closed-form solutions, used only by the tests.
///
/// All are point masses of unit mass unless stated; SI units.
///  - BouncingBall: state (x, y, xd, yd), parameters (gravity g, restitution e);
///    one phase "flight" (an ODE phase, or the closed-form BallisticFlight) and one
///    guard "impact": h = y (+ to -) with the reset yd+ = -e yd back into the same
///    phase. Energy E = (xd^2 + yd^2)/2 + g y.
///  - SpringMass: x'' = -(k/m) x in one ODE phase "spring", state (x, xd),
///    parameters (mass m, stiffness k, offset c); one no-op guard "touch":
///    h = x + c (+ to -), which fires only if x reaches -c.
///    Energy E = m xd^2/2 + k x^2/2.
///  - TwoContacts: state (x, y, xd, yd) falling under gravity onto two contact
///    heights (parameters gravity, height_a, height_b; internal slots count_a,
///    count_b). Phases flight, stance_a, stance_b, stance_ab (free fall in every
///    phase: the phases only record which contacts were made); guards contact_a:
///    h = y - height_a and contact_b: h = y - height_b (both + to -); each reset
///    adds 1 to its counter. With height_a == height_b both fire at one instant.
///    Section "impact" (BallImpactSection): z = (xd, yd), the velocity just
///    before an impact; the lift applies the impact, x0 = (0, 0, xd, -e yd), and
///    the stride ends at the next impact, so in closed form P(z) = (xd, e yd),
///    the period is T = -2 e yd / g.
///  - LevelCrossing: state (x, y, xd, yd) under gravity (parameters gravity,
///    level c); one guard "level": h = s (y - c) (s = +1 or -1) with a chosen
///    crossing direction, from phase "flight" to the terminal phase "after"
///    (free fall, no guards).
///  - LevelAndMark: state (x, y, xd, yd) under gravity (parameters gravity, mark
///    X, level c); phase "flight" with the guards level: h = s (y - c) (s = +1 or
///    -1; + to -, into the terminal phase "after") and mark: h = X - x (+ to -, a
///    no-op event back into "flight"), in that order. With s = +1, c = 0 and a
///    start below the ground, rising, the level guard is masked until y has risen
///    above guard_tol, and fires on the way down.
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "stridemap/hybrid/ballistic_flight.hpp"
#include "stridemap/hybrid/guard.hpp"
#include "stridemap/hybrid/hybrid_system.hpp"
#include "stridemap/hybrid/phase.hpp"
#include "stridemap/hybrid/section.hpp"

namespace stridemap_test {

using stridemap::BallisticFlight;
using stridemap::CRef;
using stridemap::CrossingDirection;
using stridemap::Guard;
using stridemap::HybridSystem;
using stridemap::InvalidArgument;
using stridemap::Mat;
using stridemap::MRef;
using stridemap::Phase;
using stridemap::Section;
using stridemap::StrideStatus;
using stridemap::Vec;
using stridemap::VRef;

/// Free fall of a planar point mass, x = (x, y, xd, yd), as an ODE phase (no
/// closed form): f = (xd, yd, 0, -p[gravity_index]).
class FreeFallOde final : public Phase {
 public:
  FreeFallOde(std::string name, std::vector<int> guards, int gravity_index)
      : Phase(std::move(name), std::move(guards), StrideStatus::kNoTouchdown), ig_(gravity_index) {}
  void vector_field(const CRef& x, const CRef& p, VRef f) const override {
    f << x[2], x[3], 0.0, -p[ig_];
  }
  void jacobians(const CRef&, const CRef&, MRef fx, MRef fp) const override {
    fx.setZero();
    fx(0, 2) = fx(1, 3) = 1.0;
    fp.setZero();
    fp(3, ig_) = -1.0;
  }

 private:
  int ig_;
};

/// Curvature bound for guards h = +-(y - const) along the ballistic flow: |h''| = g.
inline BallisticFlight::CurvatureBound gravity_bound(int gravity_index) {
  return [gravity_index](const Guard&, const CRef&, const CRef& p, double) {
    return std::abs(p[gravity_index]);
  };
}

/// A free-fall phase, closed form or ODE.
inline std::unique_ptr<Phase> free_fall(bool closed_form, std::string name, std::vector<int> guards,
                                        int gravity_index) {
  if (closed_form)
    return std::make_unique<BallisticFlight>(std::move(name), std::move(guards), 2, gravity_index,
                                             gravity_bound(gravity_index));
  return std::make_unique<FreeFallOde>(std::move(name), std::move(guards), gravity_index);
}

// ---------------------------------------------------------------------------

class BouncingBall final : public HybridSystem {
 public:
  static constexpr int kGravity = 0, kRestitution = 1;
  static constexpr int kFlight = 0;
  static constexpr int kImpact = 0;

  /// Impact: h = y, reset yd+ = -e yd.
  class Impact final : public Guard {
   public:
    Impact() : Guard("impact", CrossingDirection::kDecreasing) {}
    double value(const CRef& x, const CRef&) const override { return x[1]; }
    void gradient(const CRef&, const CRef&, VRef hx, VRef hp) const override {
      hx.setZero();
      hp.setZero();
      hx[1] = 1.0;
    }
    int target_phase(int) const override { return kFlight; }
    void reset(const CRef& x, const CRef& p, VRef xp, VRef pp) const override {
      xp = x;
      pp = p;
      xp[3] = -p[kRestitution] * x[3];
    }
    void reset_jacobian(const CRef& x, const CRef& p, MRef D) const override {
      D.setIdentity();
      D(3, 3) = -p[kRestitution];
      D(3, 4 + kRestitution) = -x[3];
    }
  };

  explicit BouncingBall(bool closed_form, double gravity = 9.81, double restitution = 0.9)
      : closed_form_(closed_form) {
    set_states({"x", "y", "xd", "yd"});
    Vec v(2);
    v << gravity, restitution;
    set_parameters({"gravity", "restitution"}, v);
    set_internal({}, Vec());
    check_parameters(parameters());
    add_guard(std::make_unique<Impact>());
    add_phase(free_fall(closed_form, "flight", {kImpact}, kGravity));
  }
  std::string name() const override {
    return closed_form_ ? "BouncingBall(closed form)" : "BouncingBall(ODE)";
  }
  void check_parameters(const CRef& v) const override {
    if (!(v[kGravity] > 0.0)) throw InvalidArgument("gravity", "must be > 0");
    if (!(v[kRestitution] >= 0.0 && v[kRestitution] <= 1.0))
      throw InvalidArgument("restitution", "must lie in [0, 1]");
  }
  double energy(int, const CRef& x, const CRef& p) const override {
    return 0.5 * (x[2] * x[2] + x[3] * x[3]) + p[kGravity] * x[1];
  }
  void energy_gradient(int, const CRef& x, const CRef& p, VRef ex, VRef ep) const override {
    ex << 0.0, p[kGravity], x[2], x[3];
    ep.setZero();
    ep[kGravity] = x[1];
  }

 private:
  bool closed_form_;
};

/// The impact section of BouncingBall (see the file comment).
class BallImpactSection final : public Section {
 public:
  BallImpactSection()
      : Section("impact", {"xd", "yd"}, BouncingBall::kFlight, BouncingBall::kImpact,
                {BouncingBall::kFlight}) {}
  void lift(const CRef& z, const CRef& p, VRef x0, VRef p0) const override {
    if (!(z[1] < 0.0))
      stridemap::StrideError::raise(StrideStatus::kInvalidState,
                                    "the ball must be falling before an impact (yd < 0)", "flight",
                                    0.0, Vec(z));
    x0 << 0.0, 0.0, z[0], -p[BouncingBall::kRestitution] * z[1];
    p0 = p;
  }
  void lift_jacobian(const CRef& z, const CRef& p, MRef xz, MRef xp, MRef pz,
                     MRef pp) const override {
    xz.setZero();
    xz(2, 0) = 1.0;
    xz(3, 1) = -p[BouncingBall::kRestitution];
    xp.setZero();
    xp(3, BouncingBall::kRestitution) = -z[1];
    pz.setZero();
    pp.setIdentity();
  }
  void project(const CRef& x, const CRef&, VRef z) const override { z << x[2], x[3]; }
  void project_jacobian(const CRef&, const CRef&, MRef zx, MRef zp) const override {
    zx.setZero();
    zx(0, 2) = zx(1, 3) = 1.0;
    zp.setZero();
  }
};

// ---------------------------------------------------------------------------

class SpringMass final : public HybridSystem {
 public:
  static constexpr int kMass = 0, kStiffness = 1, kOffset = 2;

  class Spring final : public Phase {
   public:
    explicit Spring(std::vector<int> guards)
        : Phase("spring", std::move(guards), StrideStatus::kNoLiftoff) {}
    void vector_field(const CRef& x, const CRef& p, VRef f) const override {
      f << x[1], -p[kStiffness] / p[kMass] * x[0];
    }
    void jacobians(const CRef& x, const CRef& p, MRef fx, MRef fp) const override {
      const double m = p[kMass], k = p[kStiffness];
      fx << 0.0, 1.0, -k / m, 0.0;
      fp.setZero();
      fp(1, kMass) = k * x[0] / (m * m);
      fp(1, kStiffness) = -x[0] / m;
    }
  };

  /// Touch: h = x + c, a no-op event (back into the same phase).
  class Touch final : public Guard {
   public:
    Touch() : Guard("touch", CrossingDirection::kDecreasing) {}
    double value(const CRef& x, const CRef& p) const override { return x[0] + p[kOffset]; }
    void gradient(const CRef&, const CRef&, VRef hx, VRef hp) const override {
      hx << 1.0, 0.0;
      hp.setZero();
      hp[kOffset] = 1.0;
    }
    int target_phase(int from) const override { return from; }
  };

  SpringMass(double mass, double stiffness, double offset) {
    set_states({"x", "xd"});
    Vec v(3);
    v << mass, stiffness, offset;
    set_parameters({"mass", "stiffness", "offset"}, v);
    set_internal({}, Vec());
    add_guard(std::make_unique<Touch>());
    add_phase(std::make_unique<Spring>(std::vector<int>{0}));
  }
  std::string name() const override { return "SpringMass"; }
  double energy(int, const CRef& x, const CRef& p) const override {
    return 0.5 * p[kMass] * x[1] * x[1] + 0.5 * p[kStiffness] * x[0] * x[0];
  }
  void energy_gradient(int, const CRef& x, const CRef& p, VRef ex, VRef ep) const override {
    ex << p[kStiffness] * x[0], p[kMass] * x[1];
    ep.setZero();
    ep[kMass] = 0.5 * x[1] * x[1];
    ep[kStiffness] = 0.5 * x[0] * x[0];
  }
};

// ---------------------------------------------------------------------------

class TwoContacts final : public HybridSystem {
 public:
  static constexpr int kGravity = 0, kHeightA = 1, kHeightB = 2, kCountA = 3, kCountB = 4;
  static constexpr int kFlight = 0, kStanceA = 1, kStanceB = 2, kStanceAB = 3;
  static constexpr int kContactA = 0, kContactB = 1;

  /// Contact of side a (b): h = y - height, reset count += 1.
  class Contact final : public Guard {
   public:
    explicit Contact(bool a)
        : Guard(a ? "contact_a" : "contact_b", CrossingDirection::kDecreasing), a_(a) {}
    double value(const CRef& x, const CRef& p) const override {
      return x[1] - p[a_ ? kHeightA : kHeightB];
    }
    void gradient(const CRef&, const CRef&, VRef hx, VRef hp) const override {
      hx.setZero();
      hp.setZero();
      hx[1] = 1.0;
      hp[a_ ? kHeightA : kHeightB] = -1.0;
    }
    int target_phase(int from) const override {
      if (from == kFlight) return a_ ? kStanceA : kStanceB;
      if (from == (a_ ? kStanceB : kStanceA)) return kStanceAB;
      return -1;
    }
    void reset(const CRef& x, const CRef& p, VRef xp, VRef pp) const override {
      xp = x;
      pp = p;
      pp[a_ ? kCountA : kCountB] += 1.0;
    }

   private:
    bool a_;
  };

  /// @p b_first puts contact_b before contact_a in the flight phase's guard order.
  TwoContacts(bool closed_form, bool b_first, double gravity = 9.81, double height_a = 0.5,
              double height_b = 0.5)
      : closed_form_(closed_form) {
    set_states({"x", "y", "xd", "yd"});
    Vec v(3);
    v << gravity, height_a, height_b;
    set_parameters({"gravity", "height_a", "height_b"}, v);
    set_internal({"count_a", "count_b"}, Vec::Zero(2));
    add_guard(std::make_unique<Contact>(true));
    add_guard(std::make_unique<Contact>(false));
    const std::vector<int> order =
        b_first ? std::vector<int>{kContactB, kContactA} : std::vector<int>{kContactA, kContactB};
    add_phase(free_fall(closed_form, "flight", order, kGravity));
    add_phase(free_fall(closed_form, "stance_a", {kContactB}, kGravity));
    add_phase(free_fall(closed_form, "stance_b", {kContactA}, kGravity));
    add_phase(free_fall(closed_form, "stance_ab", {}, kGravity));
  }
  std::string name() const override {
    return closed_form_ ? "TwoContacts(closed form)" : "TwoContacts(ODE)";
  }

 private:
  bool closed_form_;
};

// ---------------------------------------------------------------------------

class LevelCrossing final : public HybridSystem {
 public:
  static constexpr int kGravity = 0, kLevel = 1;
  static constexpr int kFlight = 0, kAfter = 1;

  /// h = s (y - c).
  class Level final : public Guard {
   public:
    Level(double sign, CrossingDirection direction) : Guard("level", direction), s_(sign) {}
    double value(const CRef& x, const CRef& p) const override { return s_ * (x[1] - p[kLevel]); }
    void gradient(const CRef&, const CRef&, VRef hx, VRef hp) const override {
      hx.setZero();
      hp.setZero();
      hx[1] = s_;
      hp[kLevel] = -s_;
    }
    int target_phase(int) const override { return kAfter; }

   private:
    double s_;
  };

  /// @p after_ode makes the phase "after" an ODE phase even when "flight" is closed form.
  LevelCrossing(bool closed_form, double sign, CrossingDirection direction, double gravity,
                double level, bool after_ode = false) {
    set_states({"x", "y", "xd", "yd"});
    Vec v(2);
    v << gravity, level;
    set_parameters({"gravity", "level"}, v);
    set_internal({}, Vec());
    add_guard(std::make_unique<Level>(sign, direction));
    add_phase(free_fall(closed_form, "flight", {0}, kGravity));
    add_phase(free_fall(closed_form && !after_ode, "after", {}, kGravity));
  }
  std::string name() const override { return "LevelCrossing"; }
};

// ---------------------------------------------------------------------------

class LevelAndMark final : public HybridSystem {
 public:
  static constexpr int kGravity = 0, kMark = 1, kLevel = 2;
  static constexpr int kFlight = 0, kAfter = 1;
  static constexpr int kLevelGuard = 0, kMarkGuard = 1;

  /// h = s (y - c), into "after".
  class Level final : public Guard {
   public:
    explicit Level(double sign) : Guard("level", CrossingDirection::kDecreasing), s_(sign) {}
    double value(const CRef& x, const CRef& p) const override { return s_ * (x[1] - p[kLevel]); }
    void gradient(const CRef&, const CRef&, VRef hx, VRef hp) const override {
      hx.setZero();
      hp.setZero();
      hx[1] = s_;
      hp[kLevel] = -s_;
    }
    int target_phase(int) const override { return kAfter; }

   private:
    double s_;
  };

  /// h = X - x, a no-op event.
  class Mark final : public Guard {
   public:
    Mark() : Guard("mark", CrossingDirection::kDecreasing) {}
    double value(const CRef& x, const CRef& p) const override { return p[kMark] - x[0]; }
    void gradient(const CRef&, const CRef&, VRef hx, VRef hp) const override {
      hx.setZero();
      hp.setZero();
      hx[0] = -1.0;
      hp[kMark] = 1.0;
    }
    int target_phase(int from) const override { return from; }
  };

  LevelAndMark(bool closed_form, double gravity, double mark, double sign = 1.0, double level = 0.0) {
    set_states({"x", "y", "xd", "yd"});
    Vec v(3);
    v << gravity, mark, level;
    set_parameters({"gravity", "mark", "level"}, v);
    set_internal({}, Vec());
    add_guard(std::make_unique<Level>(sign));
    add_guard(std::make_unique<Mark>());
    add_phase(free_fall(closed_form, "flight", {kLevelGuard, kMarkGuard}, kGravity));
    add_phase(free_fall(closed_form, "after", {}, kGravity));
  }
  std::string name() const override { return "LevelAndMark"; }
};

}  // namespace stridemap_test
