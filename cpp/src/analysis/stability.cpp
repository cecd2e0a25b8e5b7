#include "stridemap/analysis/stability.hpp"

#include <algorithm>
#include <vector>

#include "stridemap/core/errors.hpp"

namespace stridemap {

StabilityReport analyze_stability(const Mat& A) {
  if (A.rows() != A.cols() || A.rows() == 0) throw InvalidArgument("A", "must be square and non-empty");
  if (!A.allFinite()) throw InvalidArgument("A", "must be finite");
  Eigen::EigenSolver<Mat> es(A, false);
  if (es.info() != Eigen::Success) throw ConvergenceError("eigenvalue computation failed");
  std::vector<std::complex<double>> ev(es.eigenvalues().data(),
                                       es.eigenvalues().data() + es.eigenvalues().size());
  std::stable_sort(ev.begin(), ev.end(), [](const auto& a, const auto& b) {
    return std::abs(a) > std::abs(b);
  });
  StabilityReport r;
  r.eigenvalues = Eigen::Map<Eigen::VectorXcd>(ev.data(), static_cast<Eigen::Index>(ev.size()));
  r.spectral_radius = std::abs(ev.front());
  r.abs_determinant = std::abs(A.partialPivLu().determinant());
  return r;
}

}  // namespace stridemap
