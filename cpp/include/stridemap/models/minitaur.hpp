#pragma once
/// @file
/// Sagittal Minitaur bounding model with massless virtual spring legs on five-bar
/// linkages (seed 002, a thesis: chapter 2, sections 3.1-3.2).
///
/// Conventions (SI units), written once here:
///  - state x = (x, y, theta, xd, yd, thetad): torso CoM position, pitch theta =
///    q3 (counter-clockwise positive, x forward, y up) and their rates.
///  - hips on the mid-line: anterior H_a = C + (L/2) e(theta), posterior
///    H_p = C - (L/2) e(theta), L = hip_spacing, e(a) = (cos a, sin a).
///  - a leg angle theta_i is the angle of the toe-to-hip vector from the ground's
///    +x axis (pi/2 vertical, > pi/2 with the toe ahead of the hip), so a toe at
///    touchdown is T = H - l e(theta_td).
///  - section "posterior_liftoff": z = (q1p, q2p, q3, dq1p, dq2p, dq3), the
///    thesis' coordinates (Table 2.1) at the end of the posterior stance: the
///    posterior motor angles (five_bar_leg.hpp) and the pitch, with their rates.
///    The lift places the posterior toe on the ground at x = start_x and starts
///    the stride in flight_1; the projection inverts the five-bar kinematics.
///  - physical parameters: mass, inertia (defaults: half of Table 2.2's torso,
///    2.3 kg and 0.027232 kg m^2 -- the thesis' tables are fixed points of this
///    torso, see docs/minitaur.md), hip_spacing = L_tor = 0.4344 m, gravity 9.8,
///    start_x (m, the posterior toe's x at the start of a stride; the map only
///    depends on it through the terrain).
///  - internal slots (controls, written by a stride policy or left at the passive
///    gait (4.1)): stiffness_posterior/anterior k (N/m), rest_length_posterior/
///    anterior l (m, also the touchdown length), touchdown_posterior/anterior
///    theta_td (rad), pivot_posterior/anterior d (m, virtual pivot point); memory:
///    toe_posterior_x/y, toe_anterior_x/y (m); thrust_posterior/anterior p (-, the
///    spring force ratio of alpha_1 in (4.8), applied in the decompression half of
///    each stance; 1 by default).
///
/// Phases (2.38), in this order: flight_1 (after posterior liftoff; ballistic,
/// closed form), stance_anterior, flight_2, stance_posterior; each stance is split
/// at maximum compression into stance_i (compression) and stance_i_thrust
/// (decompression, where the spring force is multiplied by the thrust ratio p_i).
/// Guards (all + to -):
///  - max_compression_i: -(H_i - T_i) . dH_i/dt (the leg stops shortening);
///  - touchdown_i: H_i,y - l_i sin(theta_td_i) - h(T_x) (toe height above the
///    terrain h at the toe's x); reset places the toe;
///  - liftoff_i: l_i - |H_i - T_i| (the spring back at its rest length);
///  - constraints of section 4.1.1: double_stance_posterior / double_stance_anterior
///    (the other leg, held at its touchdown angle and length, crosses the ground
///    during a stance) lead to the terminal phase double_stance, order_posterior
///    (the posterior leg crosses the ground in flight_1, before the anterior
///    stance) to phase_order; each ends the stride at once with
///    ConstraintViolationError. Like every touchdown guard they fire on a crossing
///    only: a toe that starts a phase below the ground is masked until it is above;
///    the anterior leg is not watched in flight_2 (it swings);
///  - failures kFell: hip_anterior_ground, hip_posterior_ground, com_ground.
/// Stance force of leg i with the virtual pivot point (3.11)-(3.13), s = +1
/// anterior, -1 posterior, d = H - T, l = |d|, u = d/l: the pivot V_i =
/// H_i - s d_i e(theta) lies on the mid-line at d_i from the hip towards the CoM;
/// the ground reaction force points from the toe to V_i with the spring force as
/// its component along the leg (the VPP of Maus et al. 2010):
///   F = p k (l0 - l) w / (u . w), w = V - T;  M = (V - C) x F  (p = 1 in compression),
///   m xdd = F_x, m ydd = F_y - m g, J thetadd = M.
/// d = 0 is the passive virtual spring leg.
#include <memory>
#include <string>

#include "stridemap/hybrid/hybrid_system.hpp"
#include "stridemap/hybrid/section.hpp"
#include "stridemap/models/five_bar_leg.hpp"
#include "stridemap/models/parameter_struct.hpp"
#include "stridemap/models/terrain.hpp"

namespace stridemap {

/// Physical parameters of the Minitaur model.
struct MinitaurParameters {
  double mass = 2.3;           ///< kg (half of M_tor = 4.6 of Table 2.2)
  double inertia = 0.027232;   ///< kg m^2 (half of I_tor = 0.054464)
  double hip_spacing = 0.4344; ///< L_tor, m
  double gravity = 9.8;        ///< m/s^2 (section 2.1)
  double start_x = 0.0;        ///< m
  /// The full torso of Table 2.2 (4.6 kg, 0.054464 kg m^2).
  static MinitaurParameters full_torso() {
    MinitaurParameters q;
    q.mass = 4.6;
    q.inertia = 0.054464;
    return q;
  }
  /// The fields in the order of the model's parameter vector (parameter_struct.hpp).
  static constexpr std::array<Field<MinitaurParameters>, 5> kFields{
      {{"mass", &MinitaurParameters::mass, "kg"},
       {"inertia", &MinitaurParameters::inertia, "kg m^2"},
       {"hip_spacing", &MinitaurParameters::hip_spacing, "m"},
       {"gravity", &MinitaurParameters::gravity, "m/s^2"},
       {"start_x", &MinitaurParameters::start_x, "m"}}};
  Vec to_vector() const { return parameters_to_vector(*this); }
  static MinitaurParameters from_vector(const CRef& v) {
    return parameters_from_vector<MinitaurParameters>(v, "parameters");
  }
  static std::vector<std::string> names() { return parameter_field_names<MinitaurParameters>(); }
  static std::vector<std::string> units() { return parameter_field_units<MinitaurParameters>(); }
};

/// Everything measured at one instant of a stance (per-stride diagnostics).
struct LegLoad {
  double q1 = 0.0, q2 = 0.0;       ///< motor angles, rad
  double dq1 = 0.0, dq2 = 0.0;     ///< motor speeds (relative to the torso), rad/s
  double tau1 = 0.0, tau2 = 0.0;   ///< motor torques tau = J^T F (2.2), N m
  double grf_x = 0.0, grf_y = 0.0; ///< ground reaction force on the robot (the stance force), N
  double length = 0.0, angle = 0.0;  ///< virtual leg length (m) and angle theta_v (rad)
};

class Minitaur final : public HybridSystem {
 public:
  static constexpr int kMass = 0, kInertia = 1, kHipSpacing = 2, kGravity = 3, kStartX = 4;
  static constexpr int kKp = 5, kKa = 6, kLp = 7, kLa = 8, kTdP = 9, kTdA = 10, kDp = 11, kDa = 12,
                       kToePx = 13, kToePy = 14, kToeAx = 15, kToeAy = 16, kThrustP = 17,
                       kThrustA = 18;
  static constexpr int kNumP = 19;
  /// Size of the state x.
  static constexpr int kNumX = 6;
  static constexpr int kFlight1 = 0, kStanceA = 1, kFlight2 = 2, kStanceP = 3;
  /// Terminal phases entered when a constraint of section 4.1.1 is violated; their
  /// only guard fails at once with kConstraintViolated.
  static constexpr int kDoubleStance = 4, kPhaseOrder = 5;
  /// The decompression (thrust) half of each stance, after maximum compression.
  static constexpr int kStanceAThrust = 6, kStancePThrust = 7;
  enum Leg { kAnterior = 0, kPosterior = 1 };

  using Parameters = MinitaurParameters;
  explicit Minitaur(const Parameters& parameters = Parameters(), const FiveBarLeg& leg = FiveBarLeg(),
                    const Terrain& terrain = Terrain());
  std::string name() const override { return "Minitaur"; }
  void check_parameters(const CRef& parameters) const override;
  double energy(int phase, const CRef& x, const CRef& p) const override;
  void energy_gradient(int phase, const CRef& x, const CRef& p, VRef ex, VRef ep) const override;

  const FiveBarLeg& leg() const { return leg_; }
  const Terrain& terrain() const { return terrain_; }

  int guard_touchdown(Leg leg) const { return leg == kAnterior ? td_a_ : td_p_; }
  int guard_liftoff(Leg leg) const { return leg == kAnterior ? lo_a_ : lo_p_; }

  /// Section at posterior liftoff, z = (q1p, q2p, q3, dq1p, dq2p, dq3).
  std::shared_ptr<const Section> posterior_liftoff_section() const;

  /// Angle theta of the toe-to-hip vector of leg @p leg whose toe is at the
  /// toe slots of p (used by the symmetric policy (4.7)).
  static double leg_angle(Leg leg, const CRef& x, const CRef& p);
  /// The same with its gradients.
  static double leg_angle(Leg leg, const CRef& x, const CRef& p, VRef gx, VRef gp);

  /// Torso state (x, y, theta, xd, yd, thetad) of the section state z with the
  /// posterior toe at @p toe (the lift), and its inverse (the projection).
  Vec torso_state(const Vec& z, const Eigen::Vector2d& toe, double hip_spacing) const;
  Vec section_state(const Vec& x, const Eigen::Vector2d& toe, double hip_spacing) const;

  /// Stance force and moment on the torso of leg @p leg (3.11)-(3.13) at (x, p);
  /// F (N) and M (N m about the CoM).
  /// @p thrust: in the decompression half (the thrust ratio applies).
  void stance_force(Leg leg, const CRef& x, const CRef& p, Eigen::Vector2d& F, double& M,
                    bool thrust = false) const;
  /// Motor angles, speeds and torques and the ground reaction force of a stance leg.
  LegLoad leg_load(Leg leg, const CRef& x, const CRef& p, bool thrust = false) const;

 private:
  FiveBarLeg leg_;
  Terrain terrain_;
  int td_a_, td_p_, lo_a_, lo_p_, mc_a_, mc_p_, ds_p_, ds_a_, order_p_, fall_a_, fall_p_, fall_c_;
};

}  // namespace stridemap
