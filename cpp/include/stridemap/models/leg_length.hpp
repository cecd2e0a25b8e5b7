#pragma once
/// @file
/// The check every model with a leg makes before it divides by the leg's length: the
/// unit vector along the leg, d / |d|, is undefined when the hip reaches the toe.
#include <string>

#include "stridemap/core/errors.hpp"
#include "stridemap/core/types.hpp"

namespace stridemap {

/// Throws StrideError kFell ("<what> reached zero", with the state x[0..n)) unless the
/// leg length @p l exceeds @p floor (for a spring leg, 1e-9 of its rest length).
/// Allocates nothing unless it throws.
inline void require_leg_length(double l, double floor, const char* what, const double* x = nullptr, int n = 0) {
  if (!(l > floor))
    StrideError::raise(StrideStatus::kFell, std::string(what) + " reached zero", "", 0.0,
                       n > 0 ? Vec(Eigen::Map<const Vec>(x, n)) : Vec());
}

}  // namespace stridemap
