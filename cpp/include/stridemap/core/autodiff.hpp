#pragma once
/// @file
/// Forward-mode automatic differentiation (Eigen's AutoDiffScalar) for the models
/// whose functions are written once, as templates over the scalar T: T = double
/// gives the value, T = AD its exact first derivatives with respect to every seeded
/// variable, T = Dual one directional derivative.
///
/// Storage is fixed at a maximum size, on the stack, so that the value and
/// derivative paths of a model allocate nothing:
///  - kMaxDirections = 64 derivative directions (AD). The largest use is the pronk
///    controller's Jacobian, nx + np + ntheta = 8 + 23 + 15 = 46 directions;
///  - kMaxEntries = 32 entries of a VecT (the largest is the pronking p, 23).
/// seed(), Seeded, local() and AdGuard::value_and_rate() check these sizes and
/// throw std::length_error (a std::logic_error) naming the size and the limit,
/// before anything is written.
///
/// Stack use: an AD is 544 bytes and a VecT<AD> of full capacity ~17 KB, whatever
/// its size. A model's derivative path holds a few of them (the pronk controller's
/// Jacobian, the largest, about 100 KB); the 8 MB stacks of the Python and
/// std::thread threads hold this easily, a thread with a small custom stack may not.
///
/// Eigen's atan2 for AutoDiffScalar returns a heap-allocated dynamic derivative
/// vector whatever its arguments' derivative type; the non-template overloads
/// below keep the fixed storage. They are chosen for arguments of exactly AD (or
/// Dual): the templates pass atan2 exact T arguments, e.g. atan2(T(a), T(b)).
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>  // before the AutoDiff module, which does not include it
#include <unsupported/Eigen/AutoDiff>

#include "stridemap/core/types.hpp"

namespace stridemap::ad {

/// Most derivative directions of an AD (independent variables seeded at once).
constexpr int kMaxDirections = 64;
/// Most entries of a VecT.
constexpr int kMaxEntries = 32;

using Deriv = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxDirections, 1>;
/// Value and first derivatives with respect to up to kMaxDirections variables.
using AD = Eigen::AutoDiffScalar<Deriv>;
/// Value and one directional derivative.
using Dual = Eigen::AutoDiffScalar<Eigen::Matrix<double, 1, 1>>;

/// A vector of up to kMaxEntries scalars, on the stack.
template <class T>
using VecT = Eigen::Matrix<T, Eigen::Dynamic, 1, 0, kMaxEntries, 1>;
/// The templates' read-only vector argument: CRef for T = double, and a view of a
/// VecT<AD> (or VecT<Dual>) without copying.
template <class T>
using CRefT = Eigen::Ref<const Eigen::Matrix<T, Eigen::Dynamic, 1>>;
/// The templates' writable vector argument: VRef for T = double.
template <class T>
using RefT = Eigen::Ref<Eigen::Matrix<T, Eigen::Dynamic, 1>>;

inline double value_of(double a) { return a; }
template <class D>
double value_of(const Eigen::AutoDiffScalar<D>& a) {
  return a.value();
}

/// Throws std::length_error unless @p size <= @p max.
inline void check_size(const char* what, Eigen::Index size, int max) {
  if (size > max)
    throw std::length_error(std::string("stridemap::ad: ") + what + " " + std::to_string(size) +
                            " exceeds the maximum " + std::to_string(max) +
                            " of the fixed automatic-differentiation storage (core/autodiff.hpp)");
}

/// A double vector in the fixed storage (checked: at most kMaxEntries entries).
inline VecT<double> local(const CRef& v) {
  check_size("vector size", v.size(), kMaxEntries);
  return VecT<double>(v);
}

/// The entries of @p u as independent variables: the derivative vector of a_i is
/// the unit vector of direction first + i among @p n. Checked: n <= kMaxDirections,
/// u.size() <= kMaxEntries and first + u.size() <= n.
inline VecT<AD> seed(const CRef& u, int n, int first = 0) {
  check_size("number of directions", n, kMaxDirections);
  check_size("vector size", u.size(), kMaxEntries);
  if (first < 0 || first + u.size() > n)
    throw std::logic_error("stridemap::ad: directions " + std::to_string(first) + " .. " +
                           std::to_string(first + u.size() - 1) + " outside the " +
                           std::to_string(n) + " seeded");
  VecT<AD> a(u.size());
  for (Eigen::Index i = 0; i < u.size(); ++i) {
    a[i].value() = u[i];
    a[i].derivatives().setZero(n);
    a[i].derivatives()[first + i] = 1.0;
  }
  return a;
}

/// The state and parameter vectors as independent variables: x_i is direction i,
/// p_j direction nx + j, of n = nx + np.
struct Seeded {
  Seeded(const CRef& xv, const CRef& pv)
      : n(static_cast<int>(xv.size() + pv.size())),
        x(seed(xv, n)),
        p(seed(pv, n, static_cast<int>(xv.size()))) {}
  int n;
  VecT<AD> x, p;
};

/// d a / d u_j for the directions j = first ... first + out.size() - 1 into @p out
/// (a vector, or a row or column of a matrix); zeros for a constant (an AD with an
/// empty derivative vector).
template <class Out>
void derivatives_into(const AD& a, Eigen::Index first, Out&& out) {
  const Deriv& d = a.derivatives();
  if (d.size() == 0) {
    out.setZero();
    return;
  }
  if (first + out.size() > d.size())
    throw std::logic_error("stridemap::ad: derivative directions " + std::to_string(first) +
                           " .. " + std::to_string(first + out.size() - 1) + " of " +
                           std::to_string(d.size()) + " seeded");
  for (Eigen::Index j = 0; j < out.size(); ++j) out(j) = d(first + j);
}

/// J(i, j) = d a_i / d u_{first + j} for the rows i < J.rows() and the columns of J.
inline void jacobian_into(const VecT<AD>& a, Eigen::Index first, MRef J) {
  for (Eigen::Index i = 0; i < J.rows(); ++i) derivatives_into(a[i], first, J.row(i));
}

/// Value and first derivatives with respect to exactly N variables, in fixed-size
/// storage: the loops over the directions have a compile-time trip count (unrolled,
/// vectorised), where AD loops over a run-time size.
template <int N>
using ADN = Eigen::AutoDiffScalar<Eigen::Matrix<double, N, 1>>;

namespace detail {

/// Zero derivatives of @p a: n of them for AD, all N for ADN<N>.
template <class T>
void zero_derivatives(T& a, Eigen::Index n) {
  if constexpr (T::DerType::SizeAtCompileTime == Eigen::Dynamic)
    a.derivatives().setZero(n);
  else
    a.derivatives().setZero();
}

template <class T, class Rhs>
void column_jacobians_t(Rhs& rhs, const CRef& x, const CRef& p, const std::vector<int>& columns, MRef fx,
                        MRef fp) {
  const Eigen::Index nx = x.size(), np = p.size(), nf = fx.rows();
  const Eigen::Index n = nx + static_cast<Eigen::Index>(columns.size());
  VecT<T> xs(nx), ps(np), f(nf);
  for (Eigen::Index i = 0; i < nx; ++i) {
    xs[i].value() = x[i];
    zero_derivatives(xs[i], n);
    xs[i].derivatives()[i] = 1.0;
  }
  for (Eigen::Index j = 0; j < np; ++j) {
    ps[j].value() = p[j];
    zero_derivatives(ps[j], n);
  }
  for (std::size_t k = 0; k < columns.size(); ++k) {
    const int j = columns[k];
    if (j < 0 || j >= np)
      throw std::logic_error("stridemap::ad: parameter column " + std::to_string(j) + " outside the " +
                             std::to_string(np) + " parameters");
    ps[j].derivatives()[nx + static_cast<Eigen::Index>(k)] = 1.0;
  }
  rhs(xs, ps, f);
  for (Eigen::Index i = 0; i < nf; ++i) {
    const auto& d = f[i].derivatives();
    const bool constant = d.size() == 0;  // a dynamic AD left without derivatives
    for (Eigen::Index j = 0; j < nx; ++j) fx(i, j) = constant ? 0.0 : d[j];
    for (std::size_t k = 0; k < columns.size(); ++k)
      fp(i, columns[k]) = constant ? 0.0 : d[nx + static_cast<Eigen::Index>(k)];
  }
}

template <class T, class Rhs>
void directional_t(Rhs& rhs, const CRef& x, const CRef& p, int nc, const double* Sx, const Mat& Sp,
                   const std::vector<int>& active, double* dSx) {
  const Eigen::Index nx = x.size(), np = p.size();
  VecT<T> xs(nx), ps(np), f(nx);
  for (Eigen::Index i = 0; i < nx; ++i) {
    xs[i].value() = x[i];
    zero_derivatives(xs[i], nc);
    for (int c = 0; c < nc; ++c) xs[i].derivatives()[c] = Sx[c * nx + i];
  }
  for (Eigen::Index j = 0; j < np; ++j) {
    ps[j].value() = p[j];
    zero_derivatives(ps[j], nc);
  }
  for (int j : active) {
    if (j < 0 || j >= np)
      throw std::logic_error("stridemap::ad: parameter row " + std::to_string(j) + " outside the " +
                             std::to_string(np) + " parameters");
    for (int c = 0; c < nc; ++c) ps[j].derivatives()[c] = Sp(j, c);
  }
  rhs(xs, ps, f);
  for (Eigen::Index i = 0; i < nx; ++i) {
    const auto& d = f[i].derivatives();
    for (int c = 0; c < nc; ++c) dSx[c * nx + i] = d.size() == 0 ? 0.0 : d[c];
  }
}

}  // namespace detail

/// The directional derivatives dSx = f_x Sx + f_p Sp of f = rhs(x, p) (rhs as for
/// column_jacobians()) along the nc columns of Sx (nx x nc, column-major) and of the
/// rows @p active of Sp (the other rows zero), into dSx (nx x nc, column-major): nc
/// directions in the fixed storage ADN<8>, ADN<16> or ADN<32> that holds them.
/// Returns false (nothing written) for more than 32 columns.
template <class Rhs>
bool directional_derivatives(Rhs&& rhs, const CRef& x, const CRef& p, int nc, const double* Sx, const Mat& Sp,
                             const std::vector<int>& active, double* dSx) {
  check_size("vector size", x.size(), kMaxEntries);
  check_size("vector size", p.size(), kMaxEntries);
  if (nc <= 8)
    detail::directional_t<ADN<8>>(rhs, x, p, nc, Sx, Sp, active, dSx);
  else if (nc <= 16)
    detail::directional_t<ADN<16>>(rhs, x, p, nc, Sx, Sp, active, dSx);
  else if (nc <= 32)
    detail::directional_t<ADN<32>>(rhs, x, p, nc, Sx, Sp, active, dSx);
  else
    return false;
  return true;
}

/// df/dx into @p fx and the columns @p columns of df/dp into @p fp (the other
/// columns are not written) of a model function written once as a template, called
/// as rhs(x, p, f) with VecT<T> arguments for an AD type T (a generic lambda): by
/// forward AD seeded with the state and those parameters only, n = nx +
/// columns.size() directions, in the fixed storage ADN<16> or ADN<32> that holds
/// them (AD beyond). For the variational equations, whose term f_p S_p needs only
/// the parameters that vary.
template <class Rhs>
void column_jacobians(Rhs&& rhs, const CRef& x, const CRef& p, const std::vector<int>& columns, MRef fx,
                      MRef fp) {
  check_size("vector size", x.size(), kMaxEntries);
  check_size("vector size", p.size(), kMaxEntries);
  check_size("vector size", fx.rows(), kMaxEntries);
  const Eigen::Index n = x.size() + static_cast<Eigen::Index>(columns.size());
  check_size("number of directions", n, kMaxDirections);
  if (n <= 16)
    detail::column_jacobians_t<ADN<16>>(rhs, x, p, columns, fx, fp);
  else if (n <= 32)
    detail::column_jacobians_t<ADN<32>>(rhs, x, p, columns, fx, fp);
  else
    detail::column_jacobians_t<AD>(rhs, x, p, columns, fx, fp);
}

/// atan2(a, b) with its derivative (b da - a db) / (a^2 + b^2) in the storage of
/// the arguments' type; an argument with an empty derivative vector is a constant.
template <class S>
S atan2_same_storage(const S& a, const S& b) {
  using std::atan2;
  S r(atan2(a.value(), b.value()));
  const double r2 = a.value() * a.value() + b.value() * b.value();
  const auto& da = a.derivatives();
  const auto& db = b.derivatives();
  if (da.size() == 0 && db.size() == 0) return r;
  if (db.size() == 0)
    r.derivatives() = da * b.value() / r2;
  else if (da.size() == 0)
    r.derivatives() = -a.value() * db / r2;
  else
    r.derivatives() = (da * b.value() - a.value() * db) / r2;
  return r;
}

}  // namespace stridemap::ad

namespace Eigen {

/// atan2 for the fixed-storage AD types: exact-type arguments choose these over
/// Eigen's template, which would return a dynamic (heap) derivative vector.
inline stridemap::ad::AD atan2(const stridemap::ad::AD& a, const stridemap::ad::AD& b) {
  return stridemap::ad::atan2_same_storage(a, b);
}
inline stridemap::ad::Dual atan2(const stridemap::ad::Dual& a, const stridemap::ad::Dual& b) {
  return stridemap::ad::atan2_same_storage(a, b);
}
template <int N>
stridemap::ad::ADN<N> atan2(const stridemap::ad::ADN<N>& a, const stridemap::ad::ADN<N>& b) {
  return stridemap::ad::atan2_same_storage(a, b);
}

}  // namespace Eigen
