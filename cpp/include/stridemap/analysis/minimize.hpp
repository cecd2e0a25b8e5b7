#pragma once
/// @file
/// Bound-constrained minimisation of a scalar objective over NLopt, for controller tuning.
///
/// `minimize` runs one NLopt algorithm (by its NLopt name, e.g. "LN_BOBYQA", "LN_COBYLA",
/// "LD_MMA", "LD_SLSQP", "GN_DIRECT_L", "GN_CRS2_LM") on f(x) with lower <= x <= upper and
/// records every evaluation. Every NLopt call's return code is checked:
/// - codes 1-6 (success, stopval, ftol, xtol, maxeval, maxtime reached) return the best point;
/// - NLOPT_ROUNDOFF_LIMITED (-4) also returns the best point, with the code, since the point
///   is still the best one found (NLopt's documentation: "the result is usually useful");
/// - NLOPT_INVALID_ARGS (-2) throws InvalidArgument, NLOPT_FAILURE (-1) and
///   NLOPT_OUT_OF_MEMORY (-3) throw ConvergenceError naming the code;
/// - an exception thrown by the objective stops the optimiser (NLOPT_FORCED_STOP) and is
///   rethrown unchanged after it returns.
/// Inequality constraints c_i(x) <= 0 (same signature as the objective; gradients are asked
/// for when the algorithm uses them) are accepted by the algorithms NLopt allows them for
/// (LD_SLSQP, LD_MMA, LD_CCSAQ, LN_COBYLA, GN_ISRES, GN_ORIG_DIRECT(_L), AUGLAG); any other
/// algorithm given constraints is an InvalidArgument. They turn a minimax problem
/// min_x max_k f_k(x) into a smooth one, min_{x,t} t with f_k(x) - t <= 0 (the epigraph form),
/// which the gradient-based algorithms solve exactly where the f_k are smooth.
/// The objective must be finite at every point it returns; a non-finite value is an
/// InvalidArgument naming x (a failed stride should be mapped to a finite penalty by the
/// objective itself, since NLopt's algorithms do not accept infinities).
#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "stridemap/core/types.hpp"

namespace stridemap {

/// f(x); when @p grad is not null, also the gradient df/dx into *grad (size of x).
using Objective = std::function<double(const Vec& x, Vec* grad)>;

/// Options of minimize().
struct MinimizeOptions {
  std::string algorithm = "LN_BOBYQA";  ///< NLopt's name of the algorithm
  std::string local_algorithm;          ///< for algorithms that need one (e.g. "G_MLSL_LDS", "AUGLAG")
  int max_evaluations = 200;            ///< >= 1
  double xtol_rel = 1e-8;               ///< relative tolerance on x (0 disables)
  double ftol_rel = 0.0;                ///< relative tolerance on f (0 disables)
  double ftol_abs = 0.0;                ///< absolute tolerance on f (0 disables)
  double stopval = -HUGE_VAL;           ///< stop once f <= stopval
  Vec initial_step;                     ///< empty: NLopt's default (from the bounds)
  void validate() const;
};

/// Result of minimize().
struct MinimizeResult {
  Vec x;                           ///< the best point found
  double fun = 0.0;                ///< f(x)
  int code = 0;                    ///< NLopt's return code (nlopt_result)
  std::string message;             ///< what the code means
  int evaluations = 0;             ///< objective evaluations
  std::vector<double> history_f;   ///< f at every evaluation, in order
  std::vector<Vec> history_x;      ///< x at every evaluation, in order
  int constraint_evaluations = 0;  ///< evaluations of the constraints (all of them, together)
  double max_constraint = 0.0;     ///< max_i c_i(x) at the result (0 without constraints)
};

/// Whether @p algorithm (an NLopt name) is known to this NLopt, and whether it uses gradients.
bool minimize_algorithm_known(const std::string& algorithm);
bool minimize_algorithm_uses_gradient(const std::string& algorithm);
/// All algorithm names of this NLopt.
std::vector<std::string> minimize_algorithms();
/// The meaning of an NLopt return code.
std::string nlopt_code_message(int code);

/// Minimises @p f over lower <= x <= upper from @p x0 (clipped to the bounds).
MinimizeResult minimize(const Objective& f, const Vec& x0, const Vec& lower, const Vec& upper,
                        const MinimizeOptions& options);

/// The same, subject to @p inequality constraints c_i(x) <= 0, each satisfied to
/// @p constraint_tolerance (> 0) at NLopt's stopping point.
MinimizeResult minimize(const Objective& f, const Vec& x0, const Vec& lower, const Vec& upper,
                        const MinimizeOptions& options, const std::vector<Objective>& inequality,
                        double constraint_tolerance = 1e-8);

}  // namespace stridemap
