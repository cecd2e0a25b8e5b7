#pragma once
/// @file
/// Parallel evaluation of a return map over many states or parameter sets.
#include <atomic>
#include <string>
#include <vector>

#include "stridemap/analysis/return_map.hpp"

namespace stridemap {

struct BatchResult {
  Mat z;                     ///< N x nz images (NaN rows where a stride failed)
  Mat jacobians;             ///< N x (nz*nz), row-major dP/dz per sample, if requested
  Vec period;                ///< N stride periods (NaN where failed)
  std::vector<int> status;   ///< StrideStatus per sample
  std::vector<std::string> message;  ///< failure message per sample ("" when ok)
};

/// Evaluates the map for every row of @p z (N x nz), with parameter rows from
/// @p alphas (N x nalpha) when non-null, on @p threads threads (0: hardware
/// concurrency), each with its own Workspace. A failed stride gives a status
/// code instead of an exception. @p cancel, when set, stops the workers after
/// their current stride (remaining samples get kIntegratorFailure, "cancelled").
BatchResult batch_evaluate(const ReturnMap& map, const Mat& z, const Mat* alphas, bool jacobian,
                           int threads, const std::atomic<bool>* cancel = nullptr);

}  // namespace stridemap
