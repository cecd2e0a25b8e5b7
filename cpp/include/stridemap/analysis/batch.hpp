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
  /// Per sample: 1 where the first run of the stride failed and the confirming run
  /// completed it (StrideEvaluation::failure_refuted), else 0.
  std::vector<char> refuted;
};

/// The number of worker threads batch_evaluate() uses for @p requested threads
/// (0: all hardware threads) and @p rows samples: at most the hardware's threads
/// and at most the rows, at least 1. Throws InvalidArgument for requested < 0.
int batch_threads(int requested, Eigen::Index rows);

/// Evaluates the map for every row of @p z (N x nz), with parameter rows from
/// @p alphas (N x nalpha) when non-null, on batch_threads(threads, N) threads,
/// each with its own Workspace. A failed stride gives a status code instead of
/// an exception: its StrideStatus, kInvalidParameter for an alpha row that the
/// model rejects, kInvalidState for a non-finite z row. @p cancel, when set,
/// stops the workers within their current stride; every sample not completed
/// gets kCancelled. Throws std::runtime_error if a worker thread cannot be
/// started (the started ones are stopped and joined first).
BatchResult batch_evaluate(const ReturnMap& map, const Mat& z, const Mat* alphas, bool jacobian,
                           int threads, const std::atomic<bool>* cancel = nullptr);

}  // namespace stridemap
