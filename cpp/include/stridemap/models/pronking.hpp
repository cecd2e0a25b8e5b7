#pragma once
/// @file
/// Planar quadruped pronking model with leg mass, leg damping and hip torques
/// (seed 000, Cherouvim & Papadopoulos, section II; the robot of section V).
///
/// Conventions (SI units), written once here:
///  - state x = (x, y, theta, xd, yd, thetad, clock_back, clock_front): body CoM
///    position, body pitch and their rates, and one clock per leg (time since
///    that leg's last liftoff; clockd = 1 in every phase). y is the body CoM
///    height above flat ground; theta > 0 is nose up (counter-clockwise, x
///    forward, y up).
///  - hips at C + s d (cos theta, sin theta), s = -1 back, s = +1 front (d: half
///    the hip spacing).
///  - a leg angle gamma is absolute, measured from the vertical, positive when the
///    toe is ahead of the hip: hip->toe = l (sin gamma, -cos gamma) (touchdown
///    angles positive, liftoff angles negative, gamma decreasing in stance: seed
///    eq. 11). gamma_dif = gamma_b - gamma_f, gamma_sum = gamma_b + gamma_f (eq. 7).
///  - hip torque tau: torque of the body on the leg, counter-clockwise positive; the
///    body receives -tau. This is the sign of the seed's (1)-(3).
///  - each model leg stands for two physical legs (twice their mass, inertia and
///    stiffness, seed section II-B); its CoM is at l1 from the hip on the leg axis.
///  - parameters: body_mass m_b = 13 kg, body_inertia I_b = 0.81 kg m^2,
///    half_hip_spacing d = 0.25 m, leg_length L = 0.25 m, stiffness k = 14 kN/m,
///    damping b = 20 N s/m, leg_mass m_l = 1.22 kg (2 x 0.61 kg), leg_inertia
///    I_l = m_l L^2 / 12 = 6.354e-3 kg m^2 and leg_com l1 = L / 2 = 0.125 m (each
///    physical leg a uniform rod of length L: the seed gives neither I_l nor l1),
///    gravity g = 9.81 m/s^2, positioning_time T_p = 0.05 s (duration of the leg
///    positioning after liftoff, not given by the seed).
///  - internal slots: touchdown_back, touchdown_front (commanded touchdown angles),
///    torque_back, torque_front (stance hip torques, N m), toe_back, toe_front (toe
///    x positions), had_back, had_front (1 once the leg has had a stance in this
///    stride), swing_angle_back/front and swing_rate_back/front (leg angle and rate
///    at the start of the leg's air trajectory).
///
/// Phases: flight, stance_back, stance_front, double_stance: every contact
/// configuration, with every transition (a pitching pronk is a bound, Fig 1b).
///  - stance (seed eqs 1-3): massless legs; see pronking::stance_rhs. The seed's
///    (1)-(2) weigh the body mass m_b against the total weight m g: kept by default
///    (seed_mass_form = true), switchable to m on both sides.
///  - flight (seed eqs 4-5): the system CoM (body plus legs) is ballistic and the
///    angular momentum about it is conserved while each leg in the air follows the
///    prescribed C^4 trajectory pronking::swing from its liftoff angle and rate to
///    its commanded touchdown angle over T_p (then holds it). A leg in the air
///    during a single stance follows the same trajectory (massless, as in stance).
/// Guards (all + to -):
///  - touchdown_i: H_i,y - L cos(gamma_i(clock_i)), the toe of the leg at rest
///    length reaches the ground; reset places the toe at H_i,x + L sin(gamma_i),
///    had_i = 1;
///  - liftoff_i: k (L - l_i) - b ld_i, the axial leg force vanishes. With damping
///    the force reaches zero while the leg is still compressed (ld > 0); carrying on
///    to the rest length would make the toe pull on the ground over the end of
///    the stance (a unilateral contact cannot). With b = 0 it is the rest-length
///    condition. The reset starts the leg's air trajectory: swing_angle_i = gamma_i,
///    swing_rate_i = gammad_i (the massless leg's stance angle and rate),
///    clock_i = 0. The toe of the leg that leaves compressed is below the ground;
///    the touchdown guard is masked until it is positive again (simulator.hpp).
///  - apex: yd in flight (no-op unless it ends the stride);
///  - positioned_back, positioned_front: T_p - clock_i in flight (no-op), the end of
///    a leg's positioning, where the trajectory's fifth derivative jumps;
///  - failures: hip_back_ground, hip_front_ground (hip height), com_ground.
/// Simultaneous touchdown of both legs (a level pronk): touchdown_back fires
/// first (guard order of the flight), the front guard is then at zero and moving
/// down and fires at once from stance_back: the double stance is entered
/// deterministically, with a zero-length back stance in between.
/// Section "apex": z = (y, theta, xd, thetad, gamma_b_td, gamma_f_td) at yd = 0 in
/// the flight after both legs have had a stance and both have been positioned
/// (clocks >= T_p); the commanded touchdown angles, chosen at the previous
/// liftoff, are part of the state of the stride. The lift sets x = 0, yd = 0 and
/// the clocks to T_p (the legs at rest at their touchdown angles).
#include <memory>
#include <string>

#include "stridemap/hybrid/hybrid_system.hpp"
#include "stridemap/hybrid/section.hpp"
#include "stridemap/models/parameter_struct.hpp"

namespace stridemap {

/// Physical parameters of the pronking model (seed 000, section V; see the file
/// comment for the choices of leg_inertia, leg_com and positioning_time).
struct PronkingParameters {
  double body_mass = 13.0, body_inertia = 0.81, half_hip_spacing = 0.25, leg_length = 0.25,
         stiffness = 14000.0, damping = 20.0, leg_mass = 1.22,
         leg_inertia = 1.22 * 0.25 * 0.25 / 12.0, leg_com = 0.125, gravity = 9.81,
         positioning_time = 0.05;
  /// The fields in the order of the model's parameter vector (parameter_struct.hpp).
  static constexpr std::array<Field<PronkingParameters>, 11> kFields{
      {{"body_mass", &PronkingParameters::body_mass, "kg"},
       {"body_inertia", &PronkingParameters::body_inertia, "kg m^2"},
       {"half_hip_spacing", &PronkingParameters::half_hip_spacing, "m"},
       {"leg_length", &PronkingParameters::leg_length, "m"},
       {"stiffness", &PronkingParameters::stiffness, "N/m"},
       {"damping", &PronkingParameters::damping, "N s/m"},
       {"leg_mass", &PronkingParameters::leg_mass, "kg"},
       {"leg_inertia", &PronkingParameters::leg_inertia, "kg m^2"},
       {"leg_com", &PronkingParameters::leg_com, "m"},
       {"gravity", &PronkingParameters::gravity, "m/s^2"},
       {"positioning_time", &PronkingParameters::positioning_time, "s"}}};
  Vec to_vector() const { return parameters_to_vector(*this); }
  static PronkingParameters from_vector(const CRef& v) {
    return parameters_from_vector<PronkingParameters>(v, "parameters");
  }
  static std::vector<std::string> names() { return parameter_field_names<PronkingParameters>(); }
  static std::vector<std::string> units() { return parameter_field_units<PronkingParameters>(); }
};

class Pronking final : public HybridSystem {
 public:
  static constexpr int kBodyMass = 0, kBodyInertia = 1, kHalfHipSpacing = 2, kLegLength = 3,
                       kStiffness = 4, kDamping = 5, kLegMass = 6, kLegInertia = 7, kLegCom = 8,
                       kGravity = 9, kPositioningTime = 10;
  static constexpr int kGammaB = 11, kGammaF = 12, kTauB = 13, kTauF = 14, kToeB = 15,
                       kToeF = 16, kHadB = 17, kHadF = 18, kSwingAngleB = 19, kSwingAngleF = 20,
                       kSwingRateB = 21, kSwingRateF = 22;
  static constexpr int kFlight = 0, kStanceB = 1, kStanceF = 2, kDouble = 3;
  enum Leg { kBack = 0, kFront = 1 };

  using Parameters = PronkingParameters;
  explicit Pronking(const Parameters& parameters = Parameters(), bool seed_mass_form = true);
  std::string name() const override { return "Pronking"; }
  bool seed_mass_form() const { return seed_mass_form_; }
  void check_parameters(const CRef& parameters) const override;
  /// Stance: 1/2 M_x |v|^2 + 1/2 I_b thetad^2 + m g y + sum 1/2 k (L - l_i)^2 (conserved
  /// for b = 0, tau = 0). Flight: the kinetic energy of body and legs plus m g y_cm
  /// of the system CoM (not conserved while the legs are driven).
  double energy(int phase, const CRef& x, const CRef& p) const override;
  void energy_gradient(int phase, const CRef& x, const CRef& p, VRef ex, VRef ep) const override;

  /// Angular momentum of body plus legs about the system CoM (seed eq. 4), with the
  /// legs on their air trajectories.
  static double angular_momentum(const CRef& x, const CRef& p);
  /// D1, D2, D3 of eq. (4) at (theta, gamma_b, gamma_f) for the parameters in p.
  static void angular_momentum_coefficients(double theta, double gamma_b, double gamma_f,
                                            const CRef& p, double& D1, double& D2, double& D3);
  /// Angle and rate of a leg in the air (its prescribed trajectory).
  static void air_leg_angle(Leg leg, const CRef& x, const CRef& p, double& gamma,
                            double& gammad);
  /// Angle from the vertical and its rate of a leg whose toe is at p[toe slot].
  static void stance_leg_angle(Leg leg, const CRef& x, const CRef& p, double& gamma,
                               double& gammad);
  static bool in_stance(Leg leg, int phase) {
    return leg == kBack ? (phase == kStanceB || phase == kDouble)
                        : (phase == kStanceF || phase == kDouble);
  }

  /// Body inertia for which gamma_dif = 0 keeps a massless-leg pronk level in
  /// steady state (seed eqs 25-28): omega T = pi (n = 1) with omega of (16) is
  /// pi^2 I^2 - 2 d^2 k T^2 I + b^2 d^4 T^2 = 0, whose larger root is
  ///   I_b = (d^2 k T^2 + sqrt(d^4 k^2 T^4 - pi^2 b^2 d^4 T^2)) / pi^2,
  /// with the double-stance duration T = pi sqrt(m / 2k); this equals (28),
  /// I_b = (1 + sqrt(1 - 2 b^2/(m k))) m d^2 / 2. Two seed formulas are garbled:
  /// (27) reads T = pi m / (2k), which is dimensionally wrong (pi sqrt(m / 2k) is half
  /// the period of the vertical oscillation (13) on two legs), and (26) as printed,
  /// (d^2 k T^2 - sqrt(d^4 k^2 T^4 - 4 pi^2 b^2 d^4 T^2)) / (4 pi^2), is the smaller root of
  /// the n = 2 equation (omega T = 2 pi), which does not give (28).
  static double design_inertia(double stiffness, double mass, double damping,
                               double half_hip_spacing);

  int guard_touchdown(Leg leg) const { return leg == kBack ? td_b_ : td_f_; }
  int guard_liftoff(Leg leg) const { return leg == kBack ? lo_b_ : lo_f_; }
  int guard_apex() const { return apex_; }
  int guard_positioned(Leg leg) const { return leg == kBack ? pos_b_ : pos_f_; }

  /// Section at the flight apex, z = (y, theta, xd, thetad, gamma_b_td, gamma_f_td).
  std::shared_ptr<const Section> apex_section() const;

 private:
  bool seed_mass_form_;
  int td_b_, td_f_, lo_b_, lo_f_, apex_, pos_b_, pos_f_, fall_b_, fall_f_, fall_c_;
};

}  // namespace stridemap
