#pragma once
/// @file
/// Pitch control of the pronk by the difference of the touchdown angles (seed
/// 000, Cherouvim & Papadopoulos, sections III-IV), with a speed and height law
/// for the sum of the touchdown angles and the stance hip torque (the seed leaves
/// that design open; ours is documented below).
#include "stridemap/hybrid/stride_policy.hpp"
#include "stridemap/models/pronking.hpp"

namespace stridemap {

/// Gains and set points of the pronking controller.
struct PronkControlGains {
  double forward_speed = 0.8;    ///< commanded forward speed xd_cmd, m/s
  double apex_height = 0.29;     ///< commanded apex height of the body CoM y_cmd, m
  double speed_gain = 0.15;      ///< K_v: touchdown-angle correction per speed error, rad/(m/s)
  double energy_gain = 0.5;      ///< K_E: fraction of the energy error corrected per stance
  double max_gamma_dif = 10.0 * M_PI / 180.0;  ///< limit of |gamma_dif| (seed section V), rad
  /// Leg-positioning pitch feedback added to the seed's law (ours; the defaults 1, 0, 0
  /// are the seed's controller):
  double seed_law_gain = 1.0;    ///< w: weight of the seed's (18) in gamma_dif, 1
  double pitch_gain = 0.0;       ///< k_theta: gamma_dif per predicted touchdown pitch, rad/rad
  double pitch_rate_gain = 0.0;  ///< k_thetad: gamma_dif per predicted touchdown pitch rate, s
};

/// The stride policy. It acts at two events:
///  - entering flight (the last liftoff): it commands the next touchdown angles,
///    gamma_b,td = gamma_bar + gamma_dif/2, gamma_f,td = gamma_bar - gamma_dif/2;
///  - a touchdown from flight (entering a single stance): it sets the constant
///    stance hip torque tau_b = tau_f = tau for this stance.
/// Every quantity is computed with the controller's own model parameters, which
/// may differ from the plant's (seed Fig 7).
///
/// Predictions at liftoff (with g0 = asin(xd T_st / (2 L)), T_st = pi sqrt(m_b / (2 k))
/// the corrected (27)): the vertical touchdown speed v_td and the fall time T_fl of the
/// CoM to the height L cos(g0); the stance duration T_s from the vertical dynamics (13)
/// on two legs up to the liftoff condition k (L - y) - b yd = 0 (a damped oscillation,
/// Newton's method; gravity makes it ~13 % longer than T_st, and (18) is very sensitive
/// to it, omega T being near pi); the stance torque tau^ by the torque law below.
///
/// gamma_bar = gamma_sum / 2 (our design): neutral-point foot placement, compensation
/// of the torques' thrust (their horizontal impulse -2 tau T_s / L against the weight
/// impulse m g (T_s + T_fl) tilted by the offset) and speed feedback,
///   gamma_bar = asin(xd T_s / (2 L)) - 2 tau^ T_s / (L m g (T_s + T_fl)) + K_v (xd - xd_cmd).
///
/// gamma_dif (seed eqs 14-21):
///  - the next touchdown state: the flight conserves H (4) (evaluated with the legs'
///    actual air rates), so thetad_td = H / D3 and theta_td = theta + (H T_fl -
///    D1 dgamma_b - D2 dgamma_f) / D3, with D_i at (theta, gamma_bar, gamma_bar) and
///    dgamma_i the remaining leg travel;
///  - a0, a1 of (17) from the linear pitch dynamics (14) over T_s with tau_sum = 2 tau^
///    (pitch_coefficients);
///  - thetad_lo,des = -(D1 + D2) gammad_lo / D3 with gammad_lo = -xd / L (20)-(21),
///    D_i at (theta_td, gamma_lo, gamma_lo), gamma_lo = gamma_bar - xd T_s / L (11);
///  - gamma_seed = 2 asin((thetad_lo,des - a0) / a1) (18), limited to |gamma_seed| <=
///    max_gamma_dif (the argument of asin is clipped, which is the same);
///  - gamma_dif = w gamma_seed + k_theta theta_td + k_thetad thetad_td, limited to
///    |gamma_dif| <= max_gamma_dif (a zero derivative where it saturates); zero when
///    pitch control is off. With the defaults w = 1, k_theta = k_thetad = 0 this is the
///    seed's controller. The feedback of the predicted touchdown pitch state (ours) is
///    linear in the state the seed's law already predicts, so it stays a leg-positioning
///    law (the touchdown angles are its only pitch input); its gains are tuned on the
///    exact apex map (python/stridemap/pronk_tuning.py, docs/pronking.md).
///
/// tau (our design), set at the touchdown: the torque that returns a fraction K_E of
/// the energy error and the estimated damping loss in one stance, tau = (K_E (E_cmd -
/// E) + b yd_td^2 T_st) / (2 dphi), with E = m (xd^2 + yd^2)/2 + I_b thetad^2/2 + m g y,
/// E_cmd = m xd_cmd^2/2 + m g y_cmd, and dphi = -sqrt(xd^2 + 0.1^2) T_st / L the
/// predicted sweep of each leg (11) (smoothed near xd = 0); the damping loss of two legs
/// with ld ~ yd_td cos(omega t) is b yd_td^2 T_st. tau^ at liftoff is the same law with
/// the current E and yd_td = -v_td.
///
/// The policy is memoryless (a function of the event state), so its steady speed has
/// an offset; the scenario driver (python/stridemap/pronk_scenarios.py) removes it with
/// an outer integral loop over strides on xd_cmd.
///
/// Parameters theta: the controller's model (body_mass, body_inertia,
/// half_hip_spacing, leg_length, stiffness, damping, leg_mass, leg_inertia,
/// leg_com, gravity), then speed_gain, energy_gain, forward_speed, apex_height,
/// max_gamma_dif, seed_law_gain, pitch_gain, pitch_rate_gain.
class PronkPitchControl final : public StridePolicy {
 public:
  PronkPitchControl(const Pronking& plant, const PronkingParameters& controller_model,
                    const PronkControlGains& gains, bool pitch_control = true);
  std::string name() const override { return "PronkPitchControl"; }
  bool pitch_control() const { return pitch_control_; }
  bool acts_on(int event) const override;
  void apply(int event, int phase, const CRef& x, const CRef& p, const CRef& theta,
             VRef p_plus) const override;
  void apply_jacobian(int event, int phase, const CRef& x, const CRef& p, const CRef& theta,
                      MRef px, MRef pp, MRef ptheta) const override;

  enum Theta {
    kBodyMass = 0, kBodyInertia, kHalfHipSpacing, kLegLength, kStiffness, kDamping, kLegMass,
    kLegInertia, kLegCom, kGravity, kSpeedGain, kEnergyGain, kForwardSpeed, kApexHeight,
    kMaxGammaDif, kSeedLawGain, kPitchGain, kPitchRateGain, kNumTheta
  };

  /// a0 and a1 of (17): the pitch rate at t = T_st of the linear double-stance pitch
  /// dynamics (14),
  ///   I_b thetadd + 2 d^2 b thetad + 2 d^2 k theta = 2 k L d sin(gamma_sum/2 - xd t / L) S - tau_sum,
  /// is thetad(T_st) = a0 + a1 S with S = sin(gamma_dif / 2). With alpha = b d^2 / I_b and
  /// omega of (16), the free response of e = theta + tau_sum / (2 d^2 k) gives
  ///   a0 = exp(-alpha T) (thetad_td cos(omega T) - (alpha thetad_td + 2 d^2 k e_td / I_b)
  ///        sin(omega T) / omega),
  /// which is (A3); a1 is the forced response with zero initial conditions: the
  /// particular solution P cos(phi) + Q sin(phi), phi = gamma_sum/2 - xd t / L,
  /// P = F c Om / N, Q = F Dk / N (F = 2 k L d, c = 2 d^2 b, Om = xd / L, Dk = 2 d^2 k -
  /// I_b Om^2, N = Dk^2 + c^2 Om^2, the denominator of (A1)-(A4) divided by L^4) plus
  /// the free response that cancels its initial values. Throws InvalidArgument
  /// if the pitch oscillation is not underdamped.
  static void pitch_coefficients(double theta_td, double thetad_td, double tau_sum,
                                 double forward_speed, double gamma_sum, double stance_time,
                                 double body_inertia, double half_hip_spacing, double stiffness,
                                 double damping, double leg_length, double& a0, double& a1);

  /// The commanded touchdown angles (gamma_b, gamma_f) that apply() would write at
  /// a liftoff into flight from (x, p) (for diagnostics and tests).
  void touchdown_command(const CRef& x, const CRef& p, double& gamma_b, double& gamma_f) const;

 private:
  int td_b_, td_f_, lo_b_, lo_f_;
  bool pitch_control_;
  bool seed_mass_form_;
};

}  // namespace stridemap
