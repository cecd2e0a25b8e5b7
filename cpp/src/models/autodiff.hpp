#pragma once
/// @file
/// Forward-mode automatic differentiation (Eigen's AutoDiffScalar) for models
/// whose functions are written once, templated on the scalar: the value with
/// T = double and exact Jacobians with T = AD. Private to the core.
#include <unsupported/Eigen/AutoDiff>

#include "stridemap/core/types.hpp"

namespace stridemap::ad {

/// Most independent variables (and entries of a vector) handled: the storage is
/// fixed at this size on the stack, so that the models' value and derivative
/// paths allocate nothing.
constexpr int kMaxVariables = 40;
using Deriv = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxVariables, 1>;
using AD = Eigen::AutoDiffScalar<Deriv>;
template <class T>
using VecT = Eigen::Matrix<T, Eigen::Dynamic, 1, 0, kMaxVariables, 1>;
template <class T>
using V2 = Eigen::Matrix<T, 2, 1>;
using RowT = Eigen::Matrix<double, 1, Eigen::Dynamic, Eigen::RowMajor, 1, kMaxVariables>;
using MatT = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxVariables, kMaxVariables>;

/// A double vector in the fixed storage (the argument of the templates' double
/// instantiation).
inline VecT<double> local(const CRef& v) { return VecT<double>(v); }

/// Independent variables u (the derivative of u_i is the i-th unit vector of
/// size @p n, offset by @p offset).
template <class V>
inline VecT<AD> seed(const V& u, int n, int offset = 0) {
  VecT<AD> a(u.size());
  for (Eigen::Index i = 0; i < u.size(); ++i)
    a[i] = AD(u[i], n, static_cast<Eigen::Index>(offset) + i);
  return a;
}

/// The derivative vector of @p a as a row of size n (zeros for a constant).
inline RowT grad(const AD& a, int n) {
  if (a.derivatives().size() == 0) return RowT::Zero(n);
  return a.derivatives().transpose();
}

inline MatT jacobian(const VecT<AD>& a, int n) {
  MatT J(a.size(), n);
  for (Eigen::Index i = 0; i < a.size(); ++i) J.row(i) = grad(a[i], n);
  return J;
}

inline double value_of(double a) { return a; }
inline double value_of(const AD& a) { return a.value(); }

}  // namespace stridemap::ad
