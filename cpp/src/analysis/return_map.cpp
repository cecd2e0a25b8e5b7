#include "stridemap/analysis/return_map.hpp"

#include <algorithm>
#include <cstdio>
#include <limits>
#include <string>
#include <memory>
#include <utility>
#include <vector>

namespace stridemap {

ReturnMap::ReturnMap(std::shared_ptr<const HybridSystem> system,
                     std::shared_ptr<const StridePolicy> policy,
                     std::shared_ptr<const Section> section, SimulationOptions options)
    : system_(std::move(system)),
      policy_(std::move(policy)),
      section_(std::move(section)),
      options_(options) {
  if (!system_) throw InvalidArgument("system", "must not be null");
  if (!section_) throw InvalidArgument("section", "must not be null");
  options_.validate();
  confirm_options_ = options_;
  if (options_.confirm_failures == FailureCheck::kTighter) {
    confirm_options_.rtol = std::max(1e-2 * options_.rtol, std::min(options_.rtol, 1e-13));
    confirm_options_.atol = std::max(1e-2 * options_.atol, std::min(options_.atol, 1e-13));
  } else if (options_.confirm_failures == FailureCheck::kOtherBackend) {
    confirm_options_.integrator =
        options_.integrator == IntegratorKind::kDop853 ? IntegratorKind::kCvodes : IntegratorKind::kDop853;
  }
  confirm_options_.confirm_failures = FailureCheck::kNone;
  alpha_names_ = system_->parameter_names();
  const int nth = policy_ ? policy_->num_parameters() : 0;
  alpha_.resize(system_->num_parameters() + nth);
  alpha_.head(system_->num_parameters()) = system_->parameters();
  if (policy_) {
    for (const auto& n : policy_->parameter_names()) alpha_names_.push_back(n);
    alpha_.tail(nth) = policy_->parameters();
  }
}

int ReturnMap::alpha_index(const std::string& name) const {
  auto it = std::find(alpha_names_.begin(), alpha_names_.end(), name);
  if (it == alpha_names_.end()) {
    std::string known;
    for (const auto& n : alpha_names_) known += (known.empty() ? "" : ", ") + n;
    throw InvalidArgument("parameter", "unknown name '" + name + "' (known: " + known + ")");
  }
  return static_cast<int>(it - alpha_names_.begin());
}

namespace {

std::string format_tolerance(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

/// Working memory of one evaluation (lift, projection and their Jacobians).
struct MapMemory {
  Vec p, x0, p0, q0;
  Mat S0, xz, xp, pz, pp, zx, zp, dz;
};

/// One MapMemory per number of derivative columns.
struct MapMemoryPool {
  std::vector<std::pair<int, std::unique_ptr<MapMemory>>> by_columns;
  MapMemory& get(int columns) {
    for (auto& e : by_columns)
      if (e.first == columns) return *e.second;
    by_columns.emplace_back(columns, std::make_unique<MapMemory>());
    return *by_columns.back().second;
  }
};

}  // namespace

void ReturnMap::evaluate_into(const Vec& z, const Vec& alpha, Derivatives derivatives,
                              Workspace& workspace, StrideEvaluation& out,
                              Trajectory* trajectory) const {
  const HybridSystem& sys = *system_;
  const int nz = dim(), nx = sys.num_states(), np = sys.num_p(), nphys = sys.num_parameters();
  const int nth = policy_ ? policy_->num_parameters() : 0, na = num_alpha();
  if (z.size() != nz) throw InvalidArgument("z", "expected size " + std::to_string(nz) +
                                                     ", got " + std::to_string(z.size()));
  if (!z.allFinite()) throw InvalidArgument("z", "must be finite");
  if (alpha.size() != na) throw InvalidArgument("alpha", "expected size " + std::to_string(na));
  for (int i = 0; i < na; ++i)
    if (!std::isfinite(alpha[i]))
      throw InvalidArgument(alpha_names_[static_cast<std::size_t>(i)], "must be finite");
  if (&alpha != &alpha_ && alpha.head(nphys) != sys.parameters()) sys.check_parameters(alpha.head(nphys));

  const int ncols = derivatives == Derivatives::kNone ? 0
                    : derivatives == Derivatives::kState ? nz
                                                         : nz + na;
  MapMemory& m = workspace.scratch<MapMemoryPool>().get(ncols);
  m.p.resize(np);
  m.p.head(nphys) = alpha.head(nphys);
  m.p.tail(np - nphys) = sys.internal_defaults();
  m.x0.resize(nx);
  m.p0.resize(np);
  section_->lift(z, m.p, m.x0, m.p0);
  m.q0.resize(np + nth);
  m.q0.head(np) = m.p0;
  m.q0.tail(nth) = alpha.tail(nth);

  if (ncols > 0) {
    m.xz.resize(nx, nz);
    m.xp.resize(nx, np);
    m.pz.resize(np, nz);
    m.pp.resize(np, np);
    section_->lift_jacobian(z, m.p, m.xz, m.xp, m.pz, m.pp);
    m.S0.resize(nx + np + nth, ncols);
    m.S0.setZero();
    m.S0.block(0, 0, nx, nz) = m.xz;
    m.S0.block(nx, 0, np, nz) = m.pz;
    if (ncols > nz) {
      m.S0.block(0, nz, nx, nphys) = m.xp.leftCols(nphys);
      m.S0.block(nx, nz, np, nphys) = m.pp.leftCols(nphys);
      if (nth > 0) m.S0.block(nx + np, nz + nphys, nth, nth).setIdentity();
    }
  }
  out.failure_refuted = false;
  const Mat* S0 = ncols > 0 ? &m.S0 : nullptr;
  const double t_final = std::numeric_limits<double>::infinity();
  try {
    simulate_into(sys, policy_.get(), section_.get(), section_->start_phase(), m.x0, m.q0, S0,
                  t_final, options_, workspace, out.simulation, trajectory);
  } catch (const StrideError& first) {
    if (options_.confirm_failures == FailureCheck::kNone) throw;
    if (trajectory) *trajectory = Trajectory();
    try {
      simulate_into(sys, policy_.get(), section_.get(), section_->start_phase(), m.x0, m.q0, S0,
                    t_final, confirm_options_, workspace, out.simulation, trajectory);
    } catch (const StrideError& second) {
      // Both runs fail: the confirming run's failure is reported (the more accurate
      // run), unless it is a failure of the integration itself where the first run's
      // was a failure of the stride (a fall, a missed liftoff, ...): that one is kept.
      const bool keep_first = second.status() == StrideStatus::kIntegratorFailure &&
                              first.status() != StrideStatus::kIntegratorFailure;
      const StrideError& shown = keep_first ? first : second;
      const StrideError& other = keep_first ? second : first;
      const SimulationOptions& shown_opt = keep_first ? options_ : confirm_options_;
      const SimulationOptions& other_opt = keep_first ? confirm_options_ : options_;
      shown.raise_with_note(" (" + std::string(keep_first ? "seen by " : "confirmed by ") +
                            integrator_name(shown_opt.integrator) + " at rtol " +
                            format_tolerance(shown_opt.rtol) + "; the " +
                            (keep_first ? "confirming run, " : "first run, ") +
                            integrator_name(other_opt.integrator) + " at rtol " +
                            format_tolerance(other_opt.rtol) + ": " + status_name(other.status()) +
                            " in phase " + other.phase() + " at t = " + format_tolerance(other.time()) +
                            " s)");
    }
    out.failure_refuted = true;
  }
  const SimulationResult& sim = out.simulation;
  const auto p_end = sim.q.head(np);
  out.z.resize(nz);
  section_->project(sim.x, p_end, out.z);
  out.period = sim.t;
  if (ncols > 0) {
    m.zx.resize(nz, nx);
    m.zp.resize(nz, np);
    section_->project_jacobian(sim.x, p_end, m.zx, m.zp);
    m.dz.resize(nz, ncols);
    m.dz.noalias() = m.zx * sim.S.topRows(nx);
    m.dz.noalias() += m.zp * sim.S.middleRows(nx, np);
    out.jacobian = m.dz.leftCols(nz);
    if (ncols > nz)
      out.parameter_jacobian = m.dz.rightCols(na);
    else
      out.parameter_jacobian.resize(0, 0);
    out.period_gradient = sim.dt;
  } else {
    out.jacobian.resize(0, 0);
    out.parameter_jacobian.resize(0, 0);
    out.period_gradient.resize(0);
  }
}

StrideEvaluation ReturnMap::evaluate(const Vec& z, const Vec& alpha, Derivatives derivatives,
                                     Workspace& workspace, Trajectory* trajectory) const {
  StrideEvaluation ev;
  evaluate_into(z, alpha, derivatives, workspace, ev, trajectory);
  return ev;
}

}  // namespace stridemap
