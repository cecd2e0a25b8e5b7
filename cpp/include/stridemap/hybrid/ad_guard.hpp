#pragma once
/// @file
/// Guards written once as templates over the scalar type, with their derivatives by
/// automatic differentiation (core/autodiff.hpp): AdGuard (value, gradient, rate) and
/// AdResetGuard (and the reset's Jacobian).
#include "stridemap/core/autodiff.hpp"
#include "stridemap/hybrid/guard.hpp"

namespace stridemap::ad {

/// A guard written once, in Derived, as
///   template <class T> T eval(const CRefT<T>& x, const CRefT<T>& p) const;
/// value() evaluates it in double, gradient() in AD (every direction of (x, p)),
/// value_and_rate() in Dual with the direction (f, 0): h and dh/dt = dh/dx . f in
/// one evaluation.
template <class Derived>
class AdGuard : public Guard {
 public:
  using Guard::Guard;
  double value(const CRef& x, const CRef& p) const override {
    return self().template eval<double>(x, p);
  }
  void gradient(const CRef& x, const CRef& p, VRef hx, VRef hp) const override {
    const Seeded s(x, p);
    const AD h = self().template eval<AD>(s.x, s.p);
    derivatives_into(h, 0, hx);
    derivatives_into(h, x.size(), hp);
  }
  void value_and_rate(const CRef& x, const CRef& p, const CRef& f, double& h, double& hdot, VRef,
                      VRef) const override {
    check_size("vector size", x.size(), kMaxEntries);
    check_size("vector size", p.size(), kMaxEntries);
    VecT<Dual> xd(x.size()), pd(p.size());
    for (Eigen::Index i = 0; i < x.size(); ++i)
      xd[i] = Dual(x[i], Eigen::Matrix<double, 1, 1>(f[i]));
    for (Eigen::Index j = 0; j < p.size(); ++j) pd[j] = Dual(p[j]);
    const Dual v = self().template eval<Dual>(xd, pd);
    h = v.value();
    hdot = v.derivatives()[0];
  }

 protected:
  const Derived& self() const { return static_cast<const Derived&>(*this); }
};

/// An AdGuard whose reset is written once, in Derived, as
///   template <class T> void reset_t(const CRefT<T>& x, const CRefT<T>& p,
///                                   RefT<T> x_plus, RefT<T> p_plus) const;
/// which writes the entries that change (x_plus and p_plus arrive as copies of x
/// and p); the reset Jacobian is its AD derivative.
template <class Derived>
class AdResetGuard : public AdGuard<Derived> {
 public:
  using AdGuard<Derived>::AdGuard;
  void reset(const CRef& x, const CRef& p, VRef x_plus, VRef p_plus) const override {
    x_plus = x;
    p_plus = p;
    this->self().template reset_t<double>(x, p, x_plus, p_plus);
  }
  void reset_jacobian(const CRef& x, const CRef& p, MRef D) const override {
    const Seeded s(x, p);
    VecT<AD> xo = s.x, po = s.p;
    this->self().template reset_t<AD>(s.x, s.p, xo, po);
    jacobian_into(xo, 0, D.topRows(x.size()));
    jacobian_into(po, 0, D.bottomRows(p.size()));
  }
};

}  // namespace stridemap::ad
