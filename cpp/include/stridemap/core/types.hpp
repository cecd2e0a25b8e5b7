#pragma once
/// @file
/// Basic linear-algebra aliases used throughout the stridemap core.
#include <Eigen/Dense>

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

}  // namespace stridemap
