#include "stridemap/analysis/minimize.hpp"

#include <nlopt.h>

#include <algorithm>
#include <cmath>
#include <exception>

#include "stridemap/core/errors.hpp"

namespace stridemap {

namespace {

nlopt_algorithm algorithm_of(const std::string& name, const char* argument) {
  // nlopt_algorithm_from_string returns -1 for an unknown name.
  const int a = static_cast<int>(nlopt_algorithm_from_string(name.c_str()));
  if (a < 0 || a >= static_cast<int>(NLOPT_NUM_ALGORITHMS))
    throw InvalidArgument(argument, "unknown NLopt algorithm '" + name + "'");
  return static_cast<nlopt_algorithm>(a);
}

struct Data {
  const Objective* f;
  nlopt_opt opt;
  MinimizeResult* result;
  std::exception_ptr error;
  Vec x, g;
};

double callback(unsigned n, const double* x, double* grad, void* data) {
  auto* d = static_cast<Data*>(data);
  d->x = Eigen::Map<const Vec>(x, n);
  double value = 0.0;
  try {
    if (grad) d->g.setZero(n);
    value = (*d->f)(d->x, grad ? &d->g : nullptr);
    if (!std::isfinite(value))
      throw InvalidArgument("objective", "returned " + std::to_string(value) +
                                             " (a non-finite value; map failures to a finite penalty)");
    if (grad) {
      if (d->g.size() != static_cast<Eigen::Index>(n) || !d->g.allFinite())
        throw InvalidArgument("gradient", "expected " + std::to_string(n) + " finite values");
      Eigen::Map<Vec>(grad, n) = d->g;
    }
  } catch (...) {
    d->error = std::current_exception();
    nlopt_force_stop(d->opt);
    if (grad) std::fill(grad, grad + n, 0.0);
    return 0.0;
  }
  d->result->history_f.push_back(value);
  d->result->history_x.push_back(d->x);
  ++d->result->evaluations;
  return value;
}

// One inequality constraint c(x) <= 0: its callback records failures like the objective's.
struct ConstraintData {
  const Objective* c;
  Data* owner;
};

double constraint_callback(unsigned n, const double* x, double* grad, void* data) {
  auto* cd = static_cast<ConstraintData*>(data);
  Data* d = cd->owner;
  if (d->error) {  // an earlier callback failed: NLopt is stopping
    if (grad) std::fill(grad, grad + n, 0.0);
    return 0.0;
  }
  Vec xv = Eigen::Map<const Vec>(x, n);
  double value = 0.0;
  try {
    Vec g;
    if (grad) g.setZero(n);
    value = (*cd->c)(xv, grad ? &g : nullptr);
    if (!std::isfinite(value))
      throw InvalidArgument("constraints", "a constraint returned " + std::to_string(value) +
                                               " (a non-finite value)");
    if (grad) {
      if (g.size() != static_cast<Eigen::Index>(n) || !g.allFinite())
        throw InvalidArgument("constraints", "a constraint's gradient: expected " + std::to_string(n) +
                                                 " finite values");
      Eigen::Map<Vec>(grad, n) = g;
    }
  } catch (...) {
    d->error = std::current_exception();
    nlopt_force_stop(d->opt);
    if (grad) std::fill(grad, grad + n, 0.0);
    return 0.0;
  }
  ++d->result->constraint_evaluations;
  return value;
}

void check(nlopt_result r, const char* call) {
  if (r == NLOPT_INVALID_ARGS) throw InvalidArgument("options", std::string(call) + ": NLopt rejected the arguments");
  if (r < 0) throw ConvergenceError(std::string(call) + " failed: " + nlopt_code_message(r));
}

}  // namespace

void MinimizeOptions::validate() const {
  algorithm_of(algorithm, "algorithm");
  if (!local_algorithm.empty()) algorithm_of(local_algorithm, "local_algorithm");
  if (max_evaluations < 1) throw InvalidArgument("max_evaluations", "must be >= 1");
  if (!(xtol_rel >= 0) || !std::isfinite(xtol_rel)) throw InvalidArgument("xtol_rel", "must be finite and >= 0");
  if (!(ftol_rel >= 0) || !std::isfinite(ftol_rel)) throw InvalidArgument("ftol_rel", "must be finite and >= 0");
  if (!(ftol_abs >= 0) || !std::isfinite(ftol_abs)) throw InvalidArgument("ftol_abs", "must be finite and >= 0");
  if (std::isnan(stopval)) throw InvalidArgument("stopval", "must not be NaN");
  if (initial_step.size() && !(initial_step.array() > 0).all())
    throw InvalidArgument("initial_step", "must be positive");
}

bool minimize_algorithm_known(const std::string& algorithm) {
  const int a = static_cast<int>(nlopt_algorithm_from_string(algorithm.c_str()));
  return a >= 0 && a < static_cast<int>(NLOPT_NUM_ALGORITHMS);
}

bool minimize_algorithm_uses_gradient(const std::string& algorithm) {
  algorithm_of(algorithm, "algorithm");
  // NLopt's naming: the second letter is D (derivative-based) or N (derivative-free).
  return algorithm.size() > 1 && algorithm[1] == 'D';
}

std::vector<std::string> minimize_algorithms() {
  std::vector<std::string> names;
  for (int a = 0; a < static_cast<int>(NLOPT_NUM_ALGORITHMS); ++a)
    names.emplace_back(nlopt_algorithm_to_string(static_cast<nlopt_algorithm>(a)));
  return names;
}

std::string nlopt_code_message(int code) {
  switch (code) {
    case NLOPT_SUCCESS: return "success (1)";
    case NLOPT_STOPVAL_REACHED: return "stopval reached (2)";
    case NLOPT_FTOL_REACHED: return "ftol reached (3)";
    case NLOPT_XTOL_REACHED: return "xtol reached (4)";
    case NLOPT_MAXEVAL_REACHED: return "maximum number of evaluations reached (5)";
    case NLOPT_MAXTIME_REACHED: return "maximum time reached (6)";
    case NLOPT_FAILURE: return "generic failure (-1)";
    case NLOPT_INVALID_ARGS: return "invalid arguments (-2)";
    case NLOPT_OUT_OF_MEMORY: return "out of memory (-3)";
    case NLOPT_ROUNDOFF_LIMITED: return "roundoff limited: no further progress possible (-4)";
    case NLOPT_FORCED_STOP: return "forced stop (-5)";
    default: return "unknown NLopt code (" + std::to_string(code) + ")";
  }
}

MinimizeResult minimize(const Objective& f, const Vec& x0, const Vec& lower, const Vec& upper,
                        const MinimizeOptions& options) {
  return minimize(f, x0, lower, upper, options, {}, 1e-8);
}

MinimizeResult minimize(const Objective& f, const Vec& x0, const Vec& lower, const Vec& upper,
                        const MinimizeOptions& options, const std::vector<Objective>& inequality,
                        double constraint_tolerance) {
  options.validate();
  if (!(constraint_tolerance > 0) || !std::isfinite(constraint_tolerance))
    throw InvalidArgument("constraint_tolerance", "must be finite and > 0");
  for (const Objective& c : inequality)
    if (!c) throw InvalidArgument("constraints", "an empty constraint function");
  const Eigen::Index n = x0.size();
  if (n < 1) throw InvalidArgument("x0", "expected at least one parameter");
  if (!x0.allFinite()) throw InvalidArgument("x0", "must be finite");
  if (lower.size() != n) throw InvalidArgument("lower", "expected size " + std::to_string(n));
  if (upper.size() != n) throw InvalidArgument("upper", "expected size " + std::to_string(n));
  if (!lower.allFinite() || !upper.allFinite()) throw InvalidArgument("bounds", "must be finite");
  if (!(lower.array() < upper.array()).all()) throw InvalidArgument("bounds", "each lower bound must be < its upper bound");
  if (options.initial_step.size() && options.initial_step.size() != n)
    throw InvalidArgument("initial_step", "expected size " + std::to_string(n));

  nlopt_opt opt = nlopt_create(algorithm_of(options.algorithm, "algorithm"), static_cast<unsigned>(n));
  if (!opt) throw ConvergenceError("nlopt_create failed for " + options.algorithm);
  nlopt_opt local = nullptr;
  struct Destroy {
    nlopt_opt& a;
    nlopt_opt& b;
    ~Destroy() {
      nlopt_destroy(a);
      if (b) nlopt_destroy(b);
    }
  } destroy{opt, local};

  MinimizeResult result;
  Data data{&f, opt, &result, nullptr, Vec(), Vec()};
  check(nlopt_set_lower_bounds(opt, lower.data()), "nlopt_set_lower_bounds");
  check(nlopt_set_upper_bounds(opt, upper.data()), "nlopt_set_upper_bounds");
  check(nlopt_set_min_objective(opt, callback, &data), "nlopt_set_min_objective");
  check(nlopt_set_maxeval(opt, options.max_evaluations), "nlopt_set_maxeval");
  check(nlopt_set_xtol_rel(opt, options.xtol_rel), "nlopt_set_xtol_rel");
  check(nlopt_set_ftol_rel(opt, options.ftol_rel), "nlopt_set_ftol_rel");
  check(nlopt_set_ftol_abs(opt, options.ftol_abs), "nlopt_set_ftol_abs");
  check(nlopt_set_stopval(opt, options.stopval), "nlopt_set_stopval");
  if (options.initial_step.size()) check(nlopt_set_initial_step(opt, options.initial_step.data()), "nlopt_set_initial_step");
  std::vector<ConstraintData> constraint_data;
  constraint_data.reserve(inequality.size());
  for (const Objective& c : inequality) {
    constraint_data.push_back(ConstraintData{&c, &data});
    const nlopt_result r =
        nlopt_add_inequality_constraint(opt, constraint_callback, &constraint_data.back(), constraint_tolerance);
    if (r == NLOPT_INVALID_ARGS)
      throw InvalidArgument("constraints", "the algorithm " + options.algorithm +
                                               " does not accept inequality constraints (use LD_SLSQP, LD_MMA, "
                                               "LD_CCSAQ, LN_COBYLA, GN_ISRES or AUGLAG)");
    check(r, "nlopt_add_inequality_constraint");
  }
  if (!options.local_algorithm.empty()) {
    local = nlopt_create(algorithm_of(options.local_algorithm, "local_algorithm"), static_cast<unsigned>(n));
    if (!local) throw ConvergenceError("nlopt_create failed for " + options.local_algorithm);
    check(nlopt_set_xtol_rel(local, options.xtol_rel), "nlopt_set_xtol_rel (local)");
    check(nlopt_set_ftol_rel(local, options.ftol_rel), "nlopt_set_ftol_rel (local)");
    check(nlopt_set_local_optimizer(opt, local), "nlopt_set_local_optimizer");
  }

  Vec x = x0.cwiseMax(lower).cwiseMin(upper);
  double fval = 0.0;
  const nlopt_result code = nlopt_optimize(opt, x.data(), &fval);
  if (data.error) std::rethrow_exception(data.error);
  if (code == NLOPT_INVALID_ARGS)
    throw InvalidArgument("algorithm", "NLopt rejected the problem for " + options.algorithm +
                                           " (e.g. an algorithm that needs a local optimiser without one)");
  if (code < 0 && code != NLOPT_ROUNDOFF_LIMITED)
    throw ConvergenceError("nlopt_optimize (" + options.algorithm + ") failed: " + nlopt_code_message(code));
  if (result.evaluations == 0) throw ConvergenceError("nlopt_optimize returned without evaluating the objective");
  result.x = x;
  result.fun = fval;
  if (!inequality.empty()) {  // the constraints at the result, evaluated once more
    result.max_constraint = -HUGE_VAL;
    for (const Objective& c : inequality) result.max_constraint = std::max(result.max_constraint, c(x, nullptr));
  }
  result.code = static_cast<int>(code);
  result.message = nlopt_code_message(code);
  return result;
}

}  // namespace stridemap
