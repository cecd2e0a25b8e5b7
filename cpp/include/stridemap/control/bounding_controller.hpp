#pragma once
/// @file
/// Stride policies of seed 003 for the bounding model: the symmetric touchdown
/// policy (32)-(33), the stance energy controller (35) and the velocity
/// feedback (36), combined as in section IV-B.
#include "stridemap/hybrid/stride_policy.hpp"
#include "stridemap/models/bounding.hpp"

namespace stridemap {

/// Nominal values of a symmetric bounding gait used by the controller.
struct BoundingGaitReference {
  double gamma_a_td = 0.0;   ///< anterior touchdown angle of the gait, rad
  double gamma_p_td = 0.0;   ///< posterior touchdown angle of the gait, rad
  double gamma_p_lo = 0.0;   ///< posterior liftoff angle of the gait, rad
  double energy = 0.0;       ///< total energy of the gait, J
  double dphi_a = 0.0;       ///< change of the anterior leg angle relative to the torso in stance, rad
  double dphi_p = 0.0;       ///< same for the posterior leg, rad
  double forward_speed = 0.0;  ///< forward speed xd at anterior touchdown, m/s
};

/// The controller of seed 003, section IV:
///  - (32) at anterior liftoff: gamma_p^td = -gamma_a^lo + K_vel (xd_bar - xd)   [(36)]
///  - (33) at posterior liftoff: gamma_a^td = gamma_a_bar + c (gamma_p_lo_bar - gamma_p^lo)
///  - (35) at each touchdown of leg i: tau_i = -K (E - E_bar) / dphi_bar_i, held
///    constant through that leg's stance (E is the total energy at touchdown).
/// With K = K_vel = 0 this is the symmetric policy (32)-(33). Parameters
/// (theta): gamma_a_td_bar, gamma_p_td_bar, gamma_p_lo_bar, c, K, energy_bar,
/// dphi_a_bar, dphi_p_bar, K_vel, xd_bar.
class BoundingController final : public StridePolicy {
 public:
  BoundingController(const Bounding& model, const BoundingGaitReference& gait, double c, double K,
                     double K_vel);
  std::string name() const override { return "BoundingController"; }
  bool acts_on(int event) const override;
  void apply(int event, int phase, const CRef& x, const CRef& p, const CRef& theta,
             VRef p_plus) const override;
  void apply_jacobian(int event, int phase, const CRef& x, const CRef& p, const CRef& theta,
                      MRef px, MRef pp, MRef ptheta) const override;

  enum Theta { kGammaATd = 0, kGammaPTd, kGammaPLo, kC, kK, kEnergy, kDphiA, kDphiP, kKvel, kXd };

 private:
  const Bounding& model_;
  int td_a_, td_p_, lo_a_, lo_p_;
};

}  // namespace stridemap
