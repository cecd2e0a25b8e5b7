#pragma once
/// @file
/// Linear stability of a fixed point from the Jacobian of its return map.
#include <complex>

#include "stridemap/core/types.hpp"

namespace stridemap {

struct StabilityReport {
  Eigen::VectorXcd eigenvalues;  ///< sorted by decreasing modulus
  double spectral_radius = 0.0;  ///< max |lambda|
  double abs_determinant = 0.0;  ///< |det A| (seed 003, eq. 17)
};

/// Eigenvalues (by decreasing modulus), spectral radius and |det A| of a square
/// matrix; throws InvalidArgument if @p A is not square or not finite.
StabilityReport analyze_stability(const Mat& A);

}  // namespace stridemap
