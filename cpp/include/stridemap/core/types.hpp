#pragma once
/// @file
/// Basic linear-algebra aliases used throughout the stridemap core.
#include <Eigen/Dense>

#include <algorithm>

namespace stridemap {

using Vec = Eigen::VectorXd;
using Mat = Eigen::MatrixXd;
/// Read-only view of a vector (binds to Vec, Map, segments without copying).
using CRef = Eigen::Ref<const Vec>;
/// Writable view of a vector.
using VRef = Eigen::Ref<Vec>;
/// Writable view of a matrix.
using MRef = Eigen::Ref<Mat>;
/// Read-only view of a matrix.
using CMRef = Eigen::Ref<const Mat>;

/// Sets every entry of @p m to zero, in one fill when its columns are contiguous
/// (Eigen's setZero() on a view with a run-time outer stride handles alignment
/// column by column, which dominates at the small sizes of the models' Jacobians).
inline void set_zero(MRef m) {
  if (m.outerStride() == m.rows())
    std::fill_n(m.data(), m.size(), 0.0);
  else
    m.setZero();
}

}  // namespace stridemap
