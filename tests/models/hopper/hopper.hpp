#pragma once
/// @file
/// A test-only model built from the public headers alone (docs/adding_a_model.md): a
/// planar one-legged hopper, a point mass on a massless leg whose spring hardens,
/// F = k c + k3 c^3 with the compression c = l0 - l.
///
/// Conventions (SI units):
///  - state x = (x, y, xd, yd): the mass's position and velocity, y above flat ground;
///  - the touchdown angle gamma is from the vertical, positive with the toe ahead of the
///    mass: mass->toe = l0 (sin gamma, -cos gamma);
///  - parameters: mass m = 10 kg, stiffness k = 4000 N/m, hardening k3 = 4e5 N/m^3,
///    leg_length l0 = 0.5 m, gravity g = 9.81 m/s^2;
///  - internal slots: touchdown_angle (control), toe_x (memory), had_stance (memory).
///
/// Phases: flight (ballistic, closed form) and stance. Guards:
///  - touchdown (flight -> stance): y - l0 cos(gamma); reset places the toe at
///    x + l0 sin(gamma) and sets had_stance;
///  - liftoff (stance -> flight): l0 - |(x - toe_x, y)|, the leg back at rest length;
///  - apex (ApexGuard on yd) and fall (GroundGuard on y), from common_guards.hpp.
/// Stance: m xdd = F (x - toe_x) / l, m ydd = F y / l - m g. The stride conserves the
/// energy E = m (xd^2 + yd^2) / 2 + m g y (+ k c^2 / 2 + k3 c^4 / 4 in stance).
/// Section "apex": z = (y, xd) at the flight apex after a stance; lift x0 = (0, y, xd, 0).
#include <memory>

#include "stridemap/hybrid/hybrid_system.hpp"
#include "stridemap/hybrid/section.hpp"

namespace stridemap::testing {

class Hopper final : public HybridSystem {
 public:
  static constexpr int kMass = 0, kStiffness = 1, kHardening = 2, kLegLength = 3, kGravity = 4;
  static constexpr int kTouchdownAngle = 5, kToeX = 6, kHadStance = 7;
  static constexpr int kFlight = 0, kStance = 1;

  Hopper(double mass = 10.0, double stiffness = 4000.0, double hardening = 4e5,
         double leg_length = 0.5, double gravity = 9.81);
  std::string name() const override { return "Hopper"; }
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

}  // namespace stridemap::testing
