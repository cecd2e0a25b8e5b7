#pragma once
/// @file
/// TrigFormGuard: the hot path of a guard written once from the sine and cosine of
/// one state angle (a pitch), which the simulator evaluates once for all the guards
/// of a phase that share it (Guard::trig_state()).
#include "stridemap/core/sincos.hpp"
#include "stridemap/hybrid/guard.hpp"

namespace stridemap {

/// A guard whose value and rate take the state angle x[trig_state()] only through
/// its sine and cosine. Derived gives trig_state() and writes once
///   void trig_form(const CRef& x, const CRef& p, const double* f, double sn, double c,
///                  double& h, double& hdot) const;
/// with sn, c the sine and cosine of that angle: h the value, and hdot the rate along
/// the vector field value f (f null: the value alone, hdot not needed). TrigFormGuard
/// gives value(), value_and_rate() (one sincos) and value_and_rate_trig() from it;
/// the gradient, the target and the reset stay with Derived or @p Base (Guard, or
/// ad::AdGuard<Derived> / ad::AdResetGuard<Derived> for automatic differentiation).
/// The derivative factory (test_derivatives.cpp) checks the rate against the
/// gradient along f.
template <class Derived, class Base = Guard>
class TrigFormGuard : public Base {
 public:
  using Base::Base;
  double value(const CRef& x, const CRef& p) const override {
    double sn, c, h, hdot;
    sincos(x[this->trig_state()], sn, c);
    derived().trig_form(x, p, nullptr, sn, c, h, hdot);
    return h;
  }
  void value_and_rate(const CRef& x, const CRef& p, const CRef& f, double& h, double& hdot, VRef,
                      VRef) const override {
    double sn, c;
    sincos(x[this->trig_state()], sn, c);
    derived().trig_form(x, p, f.data(), sn, c, h, hdot);
  }
  void value_and_rate_trig(const CRef& x, const CRef& p, const CRef& f, double sn, double c, double& h,
                           double& hdot) const override {
    derived().trig_form(x, p, f.data(), sn, c, h, hdot);
  }

 private:
  const Derived& derived() const { return static_cast<const Derived&>(*this); }
};

}  // namespace stridemap
