#pragma once
/// @file
/// Guards that many models share, for a model to use instead of writing its own:
/// the flight apex, the contact of a point with flat ground, and of a point on the
/// mid-line of a pitched body with the ground (flat or a terrain). All fire on a + to -
/// crossing (guard.hpp).
#include <cmath>
#include <functional>
#include <string>
#include <utility>

#include "stridemap/core/sincos.hpp"
#include "stridemap/hybrid/guard.hpp"
#include "stridemap/hybrid/trig_form_guard.hpp"

namespace stridemap {

/// A guard on one coordinate, h = x[i], with its exact gradient and rate; what its
/// crossing does (the target phase, the status) is left to the derived guard.
class CoordinateGuard : public Guard {
 public:
  CoordinateGuard(std::string name, int coordinate, StrideStatus status = StrideStatus::kOk)
      : Guard(std::move(name), CrossingDirection::kDecreasing, status), i_(coordinate) {}
  double value(const CRef& x, const CRef&) const final { return x[i_]; }
  void gradient(const CRef&, const CRef&, VRef hx, VRef hp) const final {
    hx.setZero();
    hp.setZero();
    hx[i_] = 1.0;
  }
  void value_and_rate(const CRef& x, const CRef&, const CRef& f, double& h, double& hdot, VRef,
                      VRef) const final {
    h = x[i_];
    hdot = f[i_];
  }

 private:
  int i_;
};

/// Apex: h = x[i], the vertical velocity, fires at the top of a flight (+ to -). It
/// keeps the phase and the state: a marker (Guard::is_marker), watched only where it
/// ends the stride (a section's end guard), a policy acts on it, or a trajectory is
/// recorded.
class ApexGuard final : public CoordinateGuard {
 public:
  ApexGuard(std::string name, int vertical_velocity) : CoordinateGuard(std::move(name), vertical_velocity) {}
  int target_phase(int from) const override { return from; }
  bool is_marker() const override { return true; }
};

/// Ground contact of a point that must stay above the ground: h = x[i], its height,
/// fires (+ to -) as the failure @p status (a fall, by default); it ends the stride.
class GroundGuard final : public CoordinateGuard {
 public:
  GroundGuard(std::string name, int height, StrideStatus status = StrideStatus::kFell)
      : CoordinateGuard(std::move(name), height, status) {}
  int target_phase(int) const override { return -1; }
};

/// A point of a pitched rigid body's mid-line reaches the ground (a failure, a fall by
/// default): the CoM (s = 0) or a point at s d from it along the body axis, d = p[offset]
/// (a hip: s = +-1 with d the hip-to-CoM distance, or s = +-1/2 with d the hip
/// spacing), at (x[0] + s d cos(theta), x[y] + s d sin(theta)), theta = x[theta]
/// counter-clockwise: h = x[y] + s d sin(theta) - ground(x[0] + s d cos(theta)).
/// ``ground`` is the height of the ground at a horizontal position, piecewise constant
/// (a terrain of steps: its slope is taken as 0); empty, the ground is flat at 0.
class BodyPointGroundGuard final : public TrigFormGuard<BodyPointGroundGuard> {
 public:
  using Height = std::function<double(double)>;
  BodyPointGroundGuard(std::string name, int y, int theta, int offset, double s,
                       StrideStatus status = StrideStatus::kFell, Height ground = {})
      : TrigFormGuard(std::move(name), CrossingDirection::kDecreasing, status),
        y_(y), th_(theta), d_(offset), s_(s), ground_(std::move(ground)) {}
  void gradient(const CRef& x, const CRef& p, VRef hx, VRef hp) const override {
    double sn, c;
    sincos(x[th_], sn, c);
    hx.setZero();
    hp.setZero();
    hx[y_] = 1.0;
    hx[th_] = s_ * p[d_] * c;
    hp[d_] = s_ * sn;
  }
  int trig_state() const override { return th_; }
  /// The hot path (TrigFormGuard): h and dh/dt from sin and cos of theta.
  void trig_form(const CRef& x, const CRef& p, const double* f, double sn, double c, double& h,
                 double& hdot) const {
    const double sd = s_ * p[d_];
    h = x[y_] + sd * sn - (ground_ ? ground_(x[0] + sd * c) : 0.0);
    hdot = f ? f[y_] + sd * c * f[th_] : 0.0;
  }
  int target_phase(int) const override { return -1; }

 private:
  int y_, th_, d_;
  double s_;
  Height ground_;
};

}  // namespace stridemap
