#pragma once
/// @file
/// The simplest stride policy: internal control slots (e.g. touchdown angles)
/// held at constant values, written at the start of every stride.
#include <string>
#include <vector>

#include "stridemap/hybrid/stride_policy.hpp"

namespace stridemap {

/// Sets p[slot_i] = theta_i at the start of each stride. The policy's
/// parameters are named after the slots, so dP/dtheta is the sensitivity of
/// the return map to those controls.
class FixedControls final : public StridePolicy {
 public:
  /// @p slots names internal slots of @p system; throws InvalidArgument if one
  /// is unknown or a value is not finite.
  FixedControls(const HybridSystem& system, const std::vector<std::string>& slots,
                const Vec& values);
  std::string name() const override { return "FixedControls"; }
  bool acts_on(int event) const override { return event == kStrideStart; }
  void apply(int event, int phase, const CRef& x, const CRef& p, const CRef& theta,
             VRef p_plus) const override;
  void apply_jacobian(int event, int phase, const CRef& x, const CRef& p, const CRef& theta, MRef px,
                      MRef pp, MRef ptheta) const override;

 private:
  std::vector<int> index_;
};

}  // namespace stridemap
