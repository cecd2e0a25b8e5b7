#pragma once
/// @file
/// The spring-loaded inverted pendulum (SLIP): a point mass on a massless
/// spring leg, the one-leg template of running.
///
/// Conventions (SI units):
///  - state x = (x, y, xd, yd): horizontal and vertical position of the mass and
///    their rates; y is the height above flat ground.
///  - the touchdown angle gamma is measured from the vertical and is positive
///    when the toe is ahead of the mass: hip->toe = l (sin gamma, -cos gamma).
///  - parameters: mass m (80 kg), stiffness k (20 kN/m), leg_length l0 (1 m),
///    gravity g (9.81 m/s^2).
///  - internal slots: touchdown_angle (control), toe_x (memory), had_stance (memory).
///
/// Phases: flight (ballistic, closed form) and stance. Guards:
///  - touchdown (flight -> stance): y - l0 cos(gamma); reset places the toe at
///    x + l0 sin(gamma);
///  - liftoff (stance -> flight): l0 - |(x - toe_x, y)|, leg back at rest length;
///  - apex (flight, no-op unless it ends the stride): yd, + to -;
///  - fall (failure): y, the mass reaches the ground.
/// Stance: m xdd = k (l0 - l) (x - toe_x) / l, m ydd = k (l0 - l) y / l - m g.
/// Section "apex": z = (y, xd) at the flight apex after a stance; lift
/// x0 = (0, y, xd, 0).
#include <memory>

#include "stridemap/hybrid/hybrid_system.hpp"
#include "stridemap/hybrid/section.hpp"

namespace stridemap {

class Slip final : public HybridSystem {
 public:
  // Parameter indices into p.
  static constexpr int kMass = 0, kStiffness = 1, kLegLength = 2, kGravity = 3;
  static constexpr int kTouchdownAngle = 4, kToeX = 5, kHadStance = 6;
  // Phase indices.
  static constexpr int kFlight = 0, kStance = 1;

  Slip(double mass = 80.0, double stiffness = 20000.0, double leg_length = 1.0,
       double gravity = 9.81);
  std::string name() const override { return "SLIP"; }
  void check_parameters(const CRef& parameters) const override;
  double energy(int phase, const CRef& x, const CRef& p) const override;
  void energy_gradient(int phase, const CRef& x, const CRef& p, VRef ex, VRef ep) const override;

  int guard_touchdown() const { return touchdown_; }
  int guard_liftoff() const { return liftoff_; }
  int guard_apex() const { return apex_; }

  /// The apex section z = (y, xd).
  std::shared_ptr<const Section> apex_section() const;

 private:
  int touchdown_, liftoff_, apex_, fall_;
};

}  // namespace stridemap
