#pragma once
/// @file
/// Guards: the threshold functions h(x, p) whose zero crossing ends a phase.
#include <string>

#include "stridemap/core/errors.hpp"
#include "stridemap/core/types.hpp"

namespace stridemap {

/// Which zero crossings of a guard fire it. Guards in stridemap are written to be
/// positive inside the phase that watches them, so most fire `kDecreasing` (+ to -).
enum class CrossingDirection : int { kDecreasing = -1, kEither = 0, kIncreasing = 1 };

/// A guard h(x, p) with its gradient, crossing direction, target phase and reset
/// Delta(x, p) -> (x+, p+).
///
/// The parameter vector p holds the model's physical parameters followed by its
/// internal slots (controls such as touchdown angles, and memory such as toe
/// positions). Resets may change both x and p. A guard whose `failure()` is not
/// kOk ends the stride with that failure (e.g. kFell) instead of a transition.
class Guard {
 public:
  Guard(std::string name, CrossingDirection direction, StrideStatus failure = StrideStatus::kOk)
      : name_(std::move(name)), direction_(direction), failure_(failure) {}
  virtual ~Guard() = default;
  Guard(const Guard&) = delete;
  Guard& operator=(const Guard&) = delete;

  const std::string& name() const { return name_; }
  CrossingDirection direction() const { return direction_; }
  StrideStatus failure() const { return failure_; }
  bool is_failure() const { return failure_ != StrideStatus::kOk; }

  /// Guard value h(x, p).
  virtual double value(const CRef& x, const CRef& p) const = 0;
  /// Gradients dh/dx (size nx) and dh/dp (size np).
  virtual void gradient(const CRef& x, const CRef& p, VRef hx, VRef hp) const = 0;
  /// The value h(x, p) and the rate dh/dt = dh/dx . f along the vector field
  /// value @p f (size nx), which the event searches evaluate at every step. The
  /// default uses value() and gradient() with the caller's scratch vectors
  /// @p hx (nx) and @p hp (np); a model overrides it where the shared terms
  /// (e.g. the trigonometry of a pitch angle) serve both.
  virtual void value_and_rate(const CRef& x, const CRef& p, const CRef& f, double& h,
                              double& hdot, VRef hx, VRef hp) const {
    h = value(x, p);
    gradient(x, p, hx, hp);
    hdot = hx.dot(f);
  }
  /// Phase entered when this guard fires while in phase @p from (-1 for failures).
  virtual int target_phase(int from) const = 0;
  /// Reset map (x+, p+) = Delta(x, p). The default is the identity.
  virtual void reset(const CRef& x, const CRef& p, VRef x_plus, VRef p_plus) const {
    x_plus = x;
    p_plus = p;
  }
  /// Jacobian of the reset, d(x+, p+)/d(x, p), square of size nx + np. The
  /// default is the identity.
  virtual void reset_jacobian(const CRef& x, const CRef& p, MRef D) const {
    (void)x;
    (void)p;
    D.setIdentity();
  }

 private:
  std::string name_;
  CrossingDirection direction_;
  StrideStatus failure_;
};

}  // namespace stridemap
