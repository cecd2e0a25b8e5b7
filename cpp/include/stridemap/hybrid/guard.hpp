#pragma once
/// @file
/// Guards: the threshold functions h(x, p) whose zero crossing ends a phase.
#include <stdexcept>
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
  /// Whether this is a marker: a guard whose event changes nothing (its target is
  /// the phase it fires in and its reset the identity), such as a flight apex. The
  /// simulator watches a marker only where a section ends at it, the policy acts
  /// on it or a trajectory is recorded; elsewhere its event would only split the
  /// phase. A no-op guard that
  /// splits a phase on purpose (to restart the integrator past a kink of the
  /// vector field) is not a marker. Default: false.
  virtual bool is_marker() const { return false; }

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
  /// The index of a state angle (e.g. a pitch) whose sine and cosine
  /// value_and_rate_trig() takes, or -1 (the default) when the guard has no such
  /// form. The simulator then evaluates sin and cos of that angle once for all the
  /// guards of a phase that share it.
  virtual int trig_state() const { return -1; }
  /// value_and_rate() given sn = sin(x[trig_state()]) and c = cos(x[trig_state()]);
  /// called only for a guard whose trig_state() is >= 0, which overrides it.
  virtual void value_and_rate_trig(const CRef& x, const CRef& p, const CRef& f, double sn, double c,
                                   double& h, double& hdot) const {
    (void)x, (void)p, (void)f, (void)sn, (void)c, (void)h, (void)hdot;
    throw std::logic_error("guard '" + name_ + "' has no trigonometric form (trig_state() < 0)");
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
