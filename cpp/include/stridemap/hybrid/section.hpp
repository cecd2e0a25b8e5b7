#pragma once
/// @file
/// Poincare sections: where a stride starts and ends, and the projection Pi and
/// lift Sigma between the full hybrid state and the section coordinates z
/// (seed 003, eqs 12-15).
#include <string>
#include <vector>

#include "stridemap/core/types.hpp"

namespace stridemap {

/// A Poincare section of a hybrid system.
///
/// A stride starts in start_phase() at the state lifted from z and ends when
/// end_guard() fires from one of end_phases() and accepts() holds. The stride's
/// end state is the state at that instant (before any reset).
class Section {
 public:
  Section(std::string name, std::vector<std::string> coordinates, int start_phase, int end_guard,
          std::vector<int> end_phases)
      : name_(std::move(name)),
        coordinates_(std::move(coordinates)),
        start_phase_(start_phase),
        end_guard_(end_guard),
        end_phases_(std::move(end_phases)) {}
  virtual ~Section() = default;
  Section(const Section&) = delete;
  Section& operator=(const Section&) = delete;

  const std::string& name() const { return name_; }
  const std::vector<std::string>& coordinates() const { return coordinates_; }
  int dim() const { return static_cast<int>(coordinates_.size()); }
  int start_phase() const { return start_phase_; }
  int end_guard() const { return end_guard_; }
  const std::vector<int>& end_phases() const { return end_phases_; }

  /// Whether a firing of end_guard() at (x, p) ends the stride (e.g. "both legs
  /// have had a stance" for an apex section). Default: always.
  virtual bool accepts(const CRef& x, const CRef& p) const {
    (void)x;
    (void)p;
    return true;
  }
  /// Lift Sigma: (z, p) -> (x0, p0); p0 may set memory slots (toe positions).
  /// Throws InvalidStateError if z lies outside the section's domain.
  virtual void lift(const CRef& z, const CRef& p, VRef x0, VRef p0) const = 0;
  /// Jacobians of the lift: dx0/dz, dx0/dp, dp0/dz, dp0/dp.
  virtual void lift_jacobian(const CRef& z, const CRef& p, MRef xz, MRef xp, MRef pz,
                             MRef pp) const = 0;
  /// Projection Pi: z = Pi(x, p).
  virtual void project(const CRef& x, const CRef& p, VRef z) const = 0;
  /// Jacobians of the projection, dz/dx and dz/dp.
  virtual void project_jacobian(const CRef& x, const CRef& p, MRef zx, MRef zp) const = 0;

 private:
  std::string name_;
  std::vector<std::string> coordinates_;
  int start_phase_;
  int end_guard_;
  std::vector<int> end_phases_;
};

}  // namespace stridemap
