#pragma once
/// @file
/// The virtual pivot point stride policy of seed 002 (sections 3.2 and 4.1.4)
/// for the Minitaur model.
#include "stridemap/hybrid/stride_policy.hpp"
#include "stridemap/models/minitaur.hpp"

namespace stridemap {

/// Writes the stance parameters of a stride at its start (posterior liftoff):
/// the stiffnesses k_p, k_a, the virtual pivot distances d_p, d_a (3.11)-(3.13),
/// the rest/touchdown lengths and the touchdown angles.
///
/// Parameters theta (in this order; they are the alpha of (4.8) and the columns
/// of dP/dalpha):
///  - symmetric (the reduced set alpha_3 and its subset alpha_4): k_p, k_a, d_p,
///    d_a, l_p, theta_td_p; the anterior leg follows the symmetry (4.7) of the
///    same stride, l_a = l_p and theta_td_a = pi - theta_lo_p, with theta_lo_p the
///    posterior leg angle at the start of the stride (its liftoff);
///  - not symmetric (alpha_2): k_p, k_a, d_p, d_a, l_p, theta_td_p, l_a, theta_td_a;
///  - with @p thrust (alpha_1 when not symmetric), then p_p, p_a: the spring force
///    ratios of the decompression halves of the stances (4.8).
/// d = 0 and p = 1 is the passive gait.
class VirtualPivot final : public StridePolicy {
 public:
  /// @p values in the order above; throws InvalidArgument naming a non-finite
  /// value, a stiffness or length <= 0, or a wrong size.
  VirtualPivot(const Minitaur& model, const Vec& values, bool symmetric, bool thrust = false);
  std::string name() const override { return "VirtualPivot"; }
  bool symmetric() const { return symmetric_; }
  bool thrust() const { return thrust_; }
  bool acts_on(int event) const override { return event == kStrideStart; }
  void apply(int event, int phase, const CRef& x, const CRef& p, const CRef& theta,
             VRef p_plus) const override;
  void apply_jacobian(int event, int phase, const CRef& x, const CRef& p, const CRef& theta,
                      MRef px, MRef pp, MRef ptheta) const override;

  enum Theta { kKp = 0, kKa, kDp, kDa, kLp, kTdP, kLa, kTdA };

 private:
  bool symmetric_;
  bool thrust_;
};

}  // namespace stridemap
