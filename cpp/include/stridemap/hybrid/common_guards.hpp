#pragma once
/// @file
/// Guards that many models share, for a model to use instead of writing its own:
/// the flight apex and the contact of a point with the ground. Both watch one state
/// and fire on a + to - crossing (guard.hpp).
#include <string>
#include <utility>

#include "stridemap/hybrid/guard.hpp"

namespace stridemap {

/// Apex: h = x[i], the vertical velocity, fires at the top of a flight (+ to -). It
/// keeps the phase and the state: a no-op unless it ends the stride (a section's end
/// guard).
class ApexGuard final : public Guard {
 public:
  ApexGuard(std::string name, int vertical_velocity)
      : Guard(std::move(name), CrossingDirection::kDecreasing), i_(vertical_velocity) {}
  double value(const CRef& x, const CRef&) const override { return x[i_]; }
  void gradient(const CRef&, const CRef&, VRef hx, VRef hp) const override {
    hx.setZero();
    hp.setZero();
    hx[i_] = 1.0;
  }
  int target_phase(int from) const override { return from; }

 private:
  int i_;
};

/// Ground contact of a point that must stay above the ground: h = x[i], its height,
/// fires (+ to -) as the failure @p status (a fall, by default); it ends the stride.
class GroundGuard final : public Guard {
 public:
  GroundGuard(std::string name, int height, StrideStatus status = StrideStatus::kFell)
      : Guard(std::move(name), CrossingDirection::kDecreasing, status), i_(height) {}
  double value(const CRef& x, const CRef&) const override { return x[i_]; }
  void gradient(const CRef&, const CRef&, VRef hx, VRef hp) const override {
    hx.setZero();
    hp.setZero();
    hx[i_] = 1.0;
  }
  int target_phase(int) const override { return -1; }

 private:
  int i_;
};

}  // namespace stridemap
