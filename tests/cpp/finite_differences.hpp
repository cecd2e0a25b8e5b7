#pragma once
/// @file
/// Central finite differences and a Jacobian comparison for gtest.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

#include "stridemap/core/types.hpp"

namespace stridemap_test {

/// Central-difference Jacobian of @p f: R^n -> R^m at @p u, with the step
/// h_j = rel_step * max(1, |u_j|) in coordinate j. Truncation error O(h^2 f''');
/// roundoff (or integration noise) delta in f gives an error delta / h.
template <class F>
stridemap::Mat central_difference(F&& f, const stridemap::Vec& u, double rel_step) {
  const stridemap::Vec f0 = f(u);
  stridemap::Mat J(f0.size(), u.size());
  for (Eigen::Index j = 0; j < u.size(); ++j) {
    const double h = rel_step * std::max(1.0, std::abs(u[j]));
    stridemap::Vec up = u, um = u;
    up[j] += h;
    um[j] -= h;
    J.col(j) = (f(up) - f(um)) / (up[j] - um[j]);
  }
  return J;
}

/// Compares an analytic Jacobian with a finite-difference one entry by entry:
/// |A_ij - F_ij| <= atol + rtol (|F_ij| + row_i), where row_i = max_j |F_ij|.
/// The row term reflects that the finite-difference error of row i scales with
/// the size of that output (its roundoff / integration noise), not with the
/// size of the individual entry.
inline ::testing::AssertionResult jacobian_near(const stridemap::Mat& analytic,
                                                const stridemap::Mat& fd, double rtol,
                                                double atol) {
  if (analytic.rows() != fd.rows() || analytic.cols() != fd.cols()) {
    return ::testing::AssertionFailure()
           << "shape " << analytic.rows() << "x" << analytic.cols() << " vs finite differences "
           << fd.rows() << "x" << fd.cols();
  }
  if (!analytic.allFinite()) return ::testing::AssertionFailure() << "non-finite analytic Jacobian";
  int bad = 0;
  std::ostringstream os;
  os.precision(10);
  double worst = 0.0;
  for (Eigen::Index i = 0; i < fd.rows(); ++i) {
    const double row = fd.row(i).cwiseAbs().maxCoeff();
    for (Eigen::Index j = 0; j < fd.cols(); ++j) {
      const double err = std::abs(analytic(i, j) - fd(i, j));
      const double tol = atol + rtol * (std::abs(fd(i, j)) + row);
      worst = std::max(worst, err / tol);
      if (!(err <= tol)) {
        if (++bad <= 12)
          os << "\n  (" << i << ", " << j << "): analytic " << analytic(i, j) << ", finite differences "
             << fd(i, j) << ", |difference| " << err << " > tolerance " << tol;
      }
    }
  }
  if (bad == 0) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << bad << " entries differ (worst error/tolerance " << worst
                                       << "):" << os.str();
}

/// [a; b]
inline stridemap::Vec stack(const stridemap::Vec& a, const stridemap::Vec& b) {
  stridemap::Vec v(a.size() + b.size());
  v << a, b;
  return v;
}

}  // namespace stridemap_test
