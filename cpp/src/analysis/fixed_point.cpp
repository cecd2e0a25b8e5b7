#include "stridemap/analysis/fixed_point.hpp"

#include <nlopt.h>

#include <cmath>
#include <exception>
#include <limits>
#include <sstream>

#include "stridemap/core/interrupt.hpp"

namespace stridemap {

void FixedPointOptions::validate() const {
  if (!(tolerance > 0.0)) throw InvalidArgument("tolerance", "must be > 0");
  if (max_iterations < 1) throw InvalidArgument("max_iterations", "must be >= 1");
  if (!(initial_damping >= 0.0)) throw InvalidArgument("initial_damping", "must be >= 0");
}

namespace {

std::string sci(double v) {
  std::ostringstream os;
  os.precision(3);
  os << std::scientific << v;
  return os.str();
}

class FixCoordinate final : public StrideEquation {
 public:
  FixCoordinate(int i, double v) : i_(i), v_(v) {}
  std::string name() const override { return "z[" + std::to_string(i_) + "] = " + std::to_string(v_); }
  double value(const ReturnMap& map, const Vec& z, const Vec&, const StrideEvaluation&,
               Vec* grad) const override {
    if (i_ < 0 || i_ >= map.dim()) throw InvalidArgument("index", "coordinate out of range");
    if (grad) {
      grad->setZero(map.dim() + map.num_alpha());
      (*grad)[i_] = 1.0;
    }
    return z[i_] - v_;
  }

 private:
  int i_;
  double v_;
};

class FixParameter final : public StrideEquation {
 public:
  FixParameter(int i, double v) : i_(i), v_(v) {}
  std::string name() const override { return "alpha[" + std::to_string(i_) + "] = " + std::to_string(v_); }
  double value(const ReturnMap& map, const Vec&, const Vec& alpha, const StrideEvaluation&,
               Vec* grad) const override {
    if (i_ < 0 || i_ >= map.num_alpha()) throw InvalidArgument("index", "parameter out of range");
    if (grad) {
      grad->setZero(map.dim() + map.num_alpha());
      (*grad)[map.dim() + i_] = 1.0;
    }
    return alpha[i_] - v_;
  }

 private:
  int i_;
  double v_;
};

/// The residual r(u) and Jacobian of a fixed-point problem in u = [z; alpha_free].
class Problem {
 public:
  Problem(const ReturnMap& map, const Vec& alpha0, const std::vector<int>& free,
          const std::vector<std::shared_ptr<const StrideEquation>>& eqs, Workspace& ws)
      : map_(map), alpha0_(alpha0), free_(free), eqs_(eqs), ws_(ws) {
    for (int k : free_)
      if (k < 0 || k >= map.num_alpha()) throw InvalidArgument("free", "parameter index out of range");
    if (alpha0.size() != map.num_alpha())
      throw InvalidArgument("alpha", "expected size " + std::to_string(map.num_alpha()));
  }
  int nu() const { return map_.dim() + static_cast<int>(free_.size()); }
  int nr() const { return map_.dim() + static_cast<int>(eqs_.size()); }
  Vec pack(const Vec& z) const {
    Vec u(nu());
    u.head(map_.dim()) = z;
    for (std::size_t i = 0; i < free_.size(); ++i) u[map_.dim() + static_cast<int>(i)] = alpha0_[free_[i]];
    return u;
  }
  void unpack(const Vec& u, Vec& z, Vec& alpha) const {
    z = u.head(map_.dim());
    alpha = alpha0_;
    for (std::size_t i = 0; i < free_.size(); ++i) alpha[free_[i]] = u[map_.dim() + static_cast<int>(i)];
  }
  /// Evaluates r (and J if non-null); returns the stride.
  StrideEvaluation eval(const Vec& u, Vec& r, Mat* J) const {
    const int nz = map_.dim();
    Vec z, alpha;
    unpack(u, z, alpha);
    const bool need_alpha = J && (!free_.empty() || !eqs_.empty());
    StrideEvaluation ev = map_.evaluate(
        z, alpha,
        J ? (need_alpha ? Derivatives::kStateAndParameters : Derivatives::kState) : Derivatives::kNone,
        ws_);
    r.resize(nr());
    r.head(nz) = ev.z - z;
    if (J) {
      J->setZero(nr(), nu());
      J->topLeftCorner(nz, nz) = ev.jacobian - Mat::Identity(nz, nz);
      for (std::size_t i = 0; i < free_.size(); ++i)
        J->block(0, nz + static_cast<int>(i), nz, 1) = ev.parameter_jacobian.col(free_[i]);
    }
    Vec grad;
    for (std::size_t k = 0; k < eqs_.size(); ++k) {
      const int row = nz + static_cast<int>(k);
      r[row] = eqs_[k]->value(map_, z, alpha, ev, J ? &grad : nullptr);
      if (J) {
        J->block(row, 0, 1, nz) = grad.head(nz).transpose();
        for (std::size_t i = 0; i < free_.size(); ++i)
          (*J)(row, nz + static_cast<int>(i)) = grad[nz + free_[i]];
      }
    }
    return ev;
  }
  FixedPointResult result(const Vec& u, double res, int it) const {
    FixedPointResult out;
    unpack(u, out.z, out.alpha);
    out.residual = res;
    out.iterations = it;
    out.stride = map_.evaluate(out.z, out.alpha, Derivatives::kStateAndParameters, ws_);
    return out;
  }

 private:
  const ReturnMap& map_;
  Vec alpha0_;
  std::vector<int> free_;
  const std::vector<std::shared_ptr<const StrideEquation>>& eqs_;
  Workspace& ws_;
};

}  // namespace

std::shared_ptr<const StrideEquation> fix_coordinate(int index, double target) {
  if (!std::isfinite(target)) throw InvalidArgument("target", "must be finite");
  return std::make_shared<FixCoordinate>(index, target);
}
std::shared_ptr<const StrideEquation> fix_parameter(int index, double target) {
  if (!std::isfinite(target)) throw InvalidArgument("target", "must be finite");
  return std::make_shared<FixParameter>(index, target);
}

FixedPointResult solve_fixed_point(const ReturnMap& map, const Vec& z0, const Vec& alpha0,
                                   const std::vector<int>& free,
                                   const std::vector<std::shared_ptr<const StrideEquation>>& equations,
                                   const FixedPointOptions& options, Workspace& workspace) {
  options.validate();
  Problem prob(map, alpha0, free, equations, workspace);
  if (z0.size() != map.dim()) throw InvalidArgument("z0", "expected size " + std::to_string(map.dim()));
  Vec u = prob.pack(z0), r, r_new;
  Mat J;
  prob.eval(u, r, &J);
  double lambda = options.initial_damping;
  std::string last_failure;
  for (int it = 0; it < options.max_iterations; ++it) {
    const double norm = r.cwiseAbs().maxCoeff();
    if (norm <= options.tolerance) return prob.result(u, norm, it);
    const Mat A = J.transpose() * J;
    const Vec g = J.transpose() * r;
    const Vec d = A.diagonal().cwiseMax(1e-12 * (A.diagonal().maxCoeff() + 1e-300));
    bool accepted = false;
    while (lambda < 1e12) {
      Mat M = A;
      M.diagonal() += lambda * d;
      const Vec step = -M.ldlt().solve(g);
      const Vec u_new = u + step;
      try {
        prob.eval(u_new, r_new, nullptr);
      } catch (const StrideError& e) {
        last_failure = e.what();
        lambda = std::max(lambda * 10.0, 1e-6);
        continue;
      } catch (const InvalidArgument& e) {
        last_failure = e.what();
        lambda = std::max(lambda * 10.0, 1e-6);
        continue;
      }
      if (r_new.norm() < r.norm()) {
        u = u_new;
        prob.eval(u, r, &J);
        lambda = std::max(lambda / 10.0, 1e-15);
        accepted = true;
        break;
      }
      if (step.norm() <= 1e-15 * (1.0 + u.norm())) break;
      lambda = std::max(lambda * 10.0, 1e-6);
    }
    if (!accepted) {
      const double n = r.cwiseAbs().maxCoeff();
      if (n <= options.tolerance) return prob.result(u, n, it);
      throw ConvergenceError("fixed-point search stalled at max |residual| = " + sci(n) +
                             (last_failure.empty() ? "" : " (last failed trial: " + last_failure + ")"));
    }
  }
  const double n = r.cwiseAbs().maxCoeff();
  if (n <= options.tolerance) return prob.result(u, n, options.max_iterations);
  throw ConvergenceError("fixed-point search did not converge in " +
                         std::to_string(options.max_iterations) +
                         " iterations: max |residual| = " + sci(n));
}

namespace {
struct NloptData {
  const Problem* prob;
  nlopt_opt opt = nullptr;
  std::string failure;
  long evals = 0;
  std::exception_ptr interrupted;  ///< an Interrupted from a stride, rethrown after nlopt_optimize
};

double nlopt_objective(unsigned n, const double* x, double* grad, void* data) {
  auto* d = static_cast<NloptData*>(data);
  ++d->evals;
  Vec u = Eigen::Map<const Vec>(x, n), r;
  Mat J;
  try {
    d->prob->eval(u, r, grad ? &J : nullptr);
  } catch (const Interrupted&) {
    // Not a failed stride: stop the optimiser and let the caller rethrow it.
    d->interrupted = std::current_exception();
    nlopt_force_stop(d->opt);
    if (grad) std::fill(grad, grad + n, 0.0);
    return 0.0;
  } catch (const std::exception& e) {
    d->failure = e.what();
    if (grad) std::fill(grad, grad + n, 0.0);
    return 1e30;  // a failed stride: an infeasible point for the optimiser
  }
  if (grad) Eigen::Map<Vec>(grad, n) = 2.0 * J.transpose() * r;
  return r.squaredNorm();
}

void check_nlopt(nlopt_result res, const char* call) {
  if (res < 0 && res != NLOPT_ROUNDOFF_LIMITED && res != NLOPT_FORCED_STOP)
    throw ConvergenceError(std::string(call) + " failed with NLopt code " + std::to_string(res));
}
}  // namespace

FixedPointResult solve_fixed_point_bounded(
    const ReturnMap& map, const Vec& z0, const Vec& alpha0, const std::vector<int>& free,
    const std::vector<std::shared_ptr<const StrideEquation>>& equations, const Vec& lower,
    const Vec& upper, const FixedPointOptions& options, Workspace& workspace) {
  options.validate();
  Problem prob(map, alpha0, free, equations, workspace);
  if (z0.size() != map.dim()) throw InvalidArgument("z0", "expected size " + std::to_string(map.dim()));
  const int n = prob.nu();
  if (lower.size() != n) throw InvalidArgument("lower", "expected size " + std::to_string(n));
  if (upper.size() != n) throw InvalidArgument("upper", "expected size " + std::to_string(n));
  if ((lower.array() > upper.array()).any()) throw InvalidArgument("lower", "must be <= upper");
  Vec u = prob.pack(z0).cwiseMax(lower).cwiseMin(upper);
  nlopt_opt opt = nlopt_create(NLOPT_LD_SLSQP, static_cast<unsigned>(n));
  if (!opt) throw ConvergenceError("nlopt_create failed");
  NloptData data{&prob, opt, "", 0, nullptr};
  struct Guard {
    nlopt_opt o;
    ~Guard() { nlopt_destroy(o); }
  } guard{opt};
  check_nlopt(nlopt_set_lower_bounds(opt, lower.data()), "nlopt_set_lower_bounds");
  check_nlopt(nlopt_set_upper_bounds(opt, upper.data()), "nlopt_set_upper_bounds");
  check_nlopt(nlopt_set_min_objective(opt, nlopt_objective, &data), "nlopt_set_min_objective");
  check_nlopt(nlopt_set_stopval(opt, 0.01 * options.tolerance * options.tolerance), "nlopt_set_stopval");
  check_nlopt(nlopt_set_xtol_rel(opt, 1e-14), "nlopt_set_xtol_rel");
  check_nlopt(nlopt_set_maxeval(opt, 20 * options.max_iterations), "nlopt_set_maxeval");
  double fval = 0.0;
  const nlopt_result res = nlopt_optimize(opt, u.data(), &fval);
  if (data.interrupted) std::rethrow_exception(data.interrupted);
  check_nlopt(res, "nlopt_optimize");
  Vec r;
  prob.eval(u, r, nullptr);
  const double norm = r.cwiseAbs().maxCoeff();
  if (!(norm <= options.tolerance))
    throw ConvergenceError("bounded fixed-point search ended (NLopt code " + std::to_string(res) +
                           ") at max |residual| = " + sci(norm) +
                           (data.failure.empty() ? "" : "; last failed stride: " + data.failure));
  return prob.result(u, norm, static_cast<int>(data.evals));
}

}  // namespace stridemap
