#pragma once
/// @file
/// Sagittal-plane quadruped bounding model with massless springy legs
/// (seed 003, Liu & Poulakakis, section II; Scout II parameters of Table I).
///
/// Conventions (SI units), written once here:
///  - state x = (x, y, theta, xd, yd, thetad): CoM position, torso pitch and
///    their rates (seed order q = (x_cm, y_cm, theta)); y is the CoM height above
///    flat ground; theta > 0 is nose up (counter-clockwise, x forward, y up).
///  - hips: anterior H_a = (x + L cos theta, y + L sin theta), posterior
///    H_p = (x - L cos theta, y - L sin theta).
///  - a leg angle gamma is measured from the vertical, positive when the toe is
///    ahead of the hip: hip->toe = l (sin gamma, -cos gamma). Touchdown angles
///    are positive and liftoff angles negative (seed eq. 25).
///  - hip torque tau: torque of the torso on the leg, counter-clockwise
///    positive; the torso receives -tau. Its power is tau (gammadot - thetadot).
///  - parameters (Table I, g = 9.81): mass m = 20.865 kg, inertia J = 1.39 kg m^2,
///    hip_to_com L = 0.276 m, leg_length l0 = 0.323 m, stiffness k = 7040 N/m,
///    gravity g = 9.81 m/s^2.
///  - internal slots: touchdown_anterior, touchdown_posterior (controls gamma_a,
///    gamma_p), torque_anterior, torque_posterior (controls, N m), toe_anterior,
///    toe_posterior (toe x positions, memory), had_anterior, had_posterior
///    (1 once the leg has had a stance in this stride).
///
/// Phases: flight (ballistic, closed form), stance_anterior, stance_posterior,
/// double_stance: every contact configuration, with every transition.
/// Guards (seed eqs 2-5, all + to -):
///  - touchdown_i: H_i,y - l0 cos(gamma_i) (toe height); reset places the toe at
///    H_i,x + l0 sin(gamma_i);
///  - liftoff_i: l0 - |H_i - T_i| (the leg back at its natural length);
///  - apex: yd in flight (no-op unless it ends the stride);
///  - failures: hip_anterior_ground, hip_posterior_ground (hip height),
///    com_ground (CoM height).
/// Stance force of leg i on the torso at its hip, with d = H - T, l = |d|,
/// u = d/l, n = (-u_y, u_x): F = k (l0 - l) u + (tau/l) n; the torso also gets
/// the reaction torque -tau:
///   m xdd = sum F_x,  m ydd = sum F_y - m g,  J thetadd = sum [(H - C) x F - tau].
/// Sections:
///  - "anterior_touchdown" (seed eqs 12-15): z = (y, theta, xd, yd, thetad) at the
///    anterior touchdown from flight; lift Sigma_sa puts the anterior toe at x = 0,
///    x = -L cos theta - sqrt(l0^2 - (y + L sin theta)^2) (eq. 13);
///  - "apex": z = (y, theta, xd, thetad) at the top of the flight after both legs
///    have had a stance (Poulakakis, Papadopoulos & Buehler, IJRR 2006).
///  - "anterior_touchdown_to_posterior_liftoff" and
///    "posterior_liftoff_to_anterior_touchdown": the two factors of the map (23),
///    z = (y, theta, xd, yd, thetad) at their start and end events.
#include <memory>
#include <string>

#include "stridemap/hybrid/hybrid_system.hpp"
#include "stridemap/hybrid/section.hpp"
#include "stridemap/models/parameter_struct.hpp"

namespace stridemap {

/// Physical parameters of the bounding model (Table I of seed 003, g = 9.81).
struct BoundingParameters {
  double mass = 20.865, inertia = 1.39, hip_to_com = 0.276, leg_length = 0.323,
         stiffness = 7040.0, gravity = 9.81;
  /// The fields in the order of the model's parameter vector (parameter_struct.hpp).
  static constexpr std::array<Field<BoundingParameters>, 6> kFields{
      {{"mass", &BoundingParameters::mass, "kg"},
       {"inertia", &BoundingParameters::inertia, "kg m^2"},
       {"hip_to_com", &BoundingParameters::hip_to_com, "m"},
       {"leg_length", &BoundingParameters::leg_length, "m"},
       {"stiffness", &BoundingParameters::stiffness, "N/m"},
       {"gravity", &BoundingParameters::gravity, "m/s^2"}}};
  Vec to_vector() const { return parameters_to_vector(*this); }
  static BoundingParameters from_vector(const CRef& v) {
    return parameters_from_vector<BoundingParameters>(v, "parameters");
  }
  static std::vector<std::string> names() { return parameter_field_names<BoundingParameters>(); }
  static std::vector<std::string> units() { return parameter_field_units<BoundingParameters>(); }
};

class Bounding final : public HybridSystem {
 public:
  static constexpr int kMass = 0, kInertia = 1, kHipToCom = 2, kLegLength = 3, kStiffness = 4,
                       kGravity = 5;
  static constexpr int kGammaA = 6, kGammaP = 7, kTauA = 8, kTauP = 9, kToeA = 10, kToeP = 11,
                       kHadA = 12, kHadP = 13;
  static constexpr int kFlight = 0, kStanceA = 1, kStanceP = 2, kDouble = 3;
  /// Leg identifiers.
  enum Leg { kAnterior = 0, kPosterior = 1 };

  using Parameters = BoundingParameters;
  explicit Bounding(const Parameters& parameters = Parameters());
  std::string name() const override { return "Bounding"; }
  void check_parameters(const CRef& parameters) const override;
  double energy(int phase, const CRef& x, const CRef& p) const override;
  void energy_gradient(int phase, const CRef& x, const CRef& p, VRef ex, VRef ep) const override;

  /// Angle of leg @p leg from the vertical, atan2(toe - H_x, H_y), for a leg whose
  /// toe is at p[toe slot]; with its gradients.
  static double leg_angle(Leg leg, const CRef& x, const CRef& p, VRef gx, VRef gp);
  /// Leg angle relative to the torso, phi = gamma - theta.
  static double relative_leg_angle(Leg leg, const CRef& x, const CRef& p) {
    Vec gx(6), gp(14);
    return leg_angle(leg, x, p, gx, gp) - x[2];
  }
  /// Whether leg @p leg is on the ground in @p phase.
  static bool in_stance(Leg leg, int phase) {
    return leg == kAnterior ? (phase == kStanceA || phase == kDouble)
                            : (phase == kStanceP || phase == kDouble);
  }

  int guard_touchdown(Leg leg) const { return leg == kAnterior ? td_a_ : td_p_; }
  int guard_liftoff(Leg leg) const { return leg == kAnterior ? lo_a_ : lo_p_; }
  int guard_apex() const { return apex_; }

  /// Section at anterior touchdown, z = (y, theta, xd, yd, thetad) (seed eqs 12-15).
  std::shared_ptr<const Section> anterior_touchdown_section() const;
  /// The factors of the return map (seed 003, eq. 23), on the same coordinates
  /// z = (y, theta, xd, yd, thetad): from anterior touchdown to posterior liftoff
  /// (F_sp o F_f o F_sa; P1 of (23) is G times this), and from posterior liftoff to
  /// anterior touchdown (the flight map F_f).
  std::shared_ptr<const Section> anterior_touchdown_to_posterior_liftoff_section() const;
  std::shared_ptr<const Section> posterior_liftoff_to_anterior_touchdown_section() const;
  /// Section at the flight apex after both stances, z = (y, theta, xd, thetad).
  std::shared_ptr<const Section> apex_section() const;

 private:
  int td_a_, td_p_, lo_a_, lo_p_, apex_, fall_a_, fall_p_, fall_c_;
};

}  // namespace stridemap
