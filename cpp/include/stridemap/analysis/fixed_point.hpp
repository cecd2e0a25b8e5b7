#pragma once
/// @file
/// Fixed points of return maps: z - P(z, alpha) = 0, with user-chosen extra
/// equations and free parameters, by Gauss-Newton with Levenberg-Marquardt
/// damping on the exact Jacobians; and a bound-constrained variant (NLopt).
#include <memory>
#include <string>
#include <vector>

#include "stridemap/analysis/return_map.hpp"

namespace stridemap {

/// An extra equation r(z, alpha) = 0 of a fixed-point problem.
class StrideEquation {
 public:
  virtual ~StrideEquation() = default;
  virtual std::string name() const = 0;
  /// Value, and its gradient with respect to [z; alpha] (size nz + nalpha) if
  /// @p grad is non-null. @p eval is the stride from z (with sensitivities for
  /// columns [z; alpha] when a gradient is requested).
  virtual double value(const ReturnMap& map, const Vec& z, const Vec& alpha,
                       const StrideEvaluation& eval, Vec* grad) const = 0;
};

/// r = z[index] - target (e.g. fix the forward speed).
std::shared_ptr<const StrideEquation> fix_coordinate(int index, double target);
/// r = alpha[index] - target.
std::shared_ptr<const StrideEquation> fix_parameter(int index, double target);

/// Options of the fixed-point search. The attainable residual is bounded below
/// by the integration error of the map: for a conservative model the computed
/// map conserves energy only to about rtol, so z = P(z) has an exact solution
/// only up to that drift (~1e-10 per stride at rtol = 1e-10). The default
/// tolerance sits two orders above it.
struct FixedPointOptions {
  double tolerance = 1e-8;   ///< on max |residual|
  int max_iterations = 50;
  double initial_damping = 1e-6;
  void validate() const;
};

struct FixedPointResult {
  Vec z;                   ///< the fixed point
  Vec alpha;               ///< parameters (free ones solved for)
  double residual = 0.0;   ///< max |residual| at the solution
  int iterations = 0;
  StrideEvaluation stride; ///< the stride from the fixed point, with dP/dz and dP/dalpha
};

/// Solves z = P(z, alpha) together with @p equations for z and the entries
/// @p free of alpha, from the guess (z0, alpha0). Unknowns: nz + |free|;
/// equations: nz + |equations| (overdetermined systems are solved in the
/// least-squares sense, which is how the energy-redundant equation of a
/// conservative map is handled). Throws ConvergenceError when it does not
/// converge to @p options.tolerance.
FixedPointResult solve_fixed_point(const ReturnMap& map, const Vec& z0, const Vec& alpha0,
                                   const std::vector<int>& free,
                                   const std::vector<std::shared_ptr<const StrideEquation>>& equations,
                                   const FixedPointOptions& options, Workspace& workspace);

/// Like solve_fixed_point, minimising the squared residual with NLopt's SLSQP
/// under bounds lower <= [z; alpha_free] <= upper.
FixedPointResult solve_fixed_point_bounded(
    const ReturnMap& map, const Vec& z0, const Vec& alpha0, const std::vector<int>& free,
    const std::vector<std::shared_ptr<const StrideEquation>>& equations, const Vec& lower,
    const Vec& upper, const FixedPointOptions& options, Workspace& workspace);

}  // namespace stridemap
