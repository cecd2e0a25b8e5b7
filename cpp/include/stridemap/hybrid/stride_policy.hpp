#pragma once
/// @file
/// Stride policies: controllers that act at events (and at the start of a stride)
/// by writing the model's internal control slots, e.g. touchdown angles and
/// stance hip torques.
#include <string>
#include <vector>

#include "stridemap/core/types.hpp"

namespace stridemap {

class HybridSystem;

/// Event index passed to a policy at the start of a stride (after the lift).
constexpr int kStrideStart = -1;

/// Base class of stride policies.
///
/// A policy has named parameters theta (its gains and set points: the
/// variables of parameter Jacobians together with the model's physical
/// parameters). At the start of a stride and after the reset of every guard
/// listed by acts_on(), the simulator calls apply(), which returns the new
/// parameter vector p+ = pi(event, x, p, theta). Policies are immutable and are
/// constructed for one model (their slot indices are resolved then).
class StridePolicy {
 public:
  StridePolicy(std::vector<std::string> names, Vec values)
      : names_(std::move(names)), values_(std::move(values)) {}
  virtual ~StridePolicy() = default;
  StridePolicy(const StridePolicy&) = delete;
  StridePolicy& operator=(const StridePolicy&) = delete;

  virtual std::string name() const = 0;
  const std::vector<std::string>& parameter_names() const { return names_; }
  const Vec& parameters() const { return values_; }
  int num_parameters() const { return static_cast<int>(names_.size()); }

  /// True if the policy acts at @p event (a guard index or kStrideStart).
  virtual bool acts_on(int event) const = 0;
  /// p+ = pi(event, x, p, theta); @p phase is the phase entered by the event
  /// (the start phase for kStrideStart).
  virtual void apply(int event, int phase, const CRef& x, const CRef& p, const CRef& theta,
                     VRef p_plus) const = 0;
  /// Jacobians dp+/dx, dp+/dp, dp+/dtheta.
  virtual void apply_jacobian(int event, int phase, const CRef& x, const CRef& p,
                              const CRef& theta, MRef px, MRef pp, MRef ptheta) const = 0;

 private:
  std::vector<std::string> names_;
  Vec values_;
};

}  // namespace stridemap
