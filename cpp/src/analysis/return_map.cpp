#include "stridemap/analysis/return_map.hpp"

#include <algorithm>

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

StrideEvaluation ReturnMap::evaluate(const Vec& z, const Vec& alpha, Derivatives derivatives,
                                     Workspace& workspace, Trajectory* trajectory) const {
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

  Vec p = sys.initial_p();
  p.head(nphys) = alpha.head(nphys);
  Vec x0(nx), p0(np);
  section_->lift(z, p, x0, p0);
  Vec q0(np + nth);
  q0 << p0, alpha.tail(nth);

  const int ncols = derivatives == Derivatives::kNone ? 0
                    : derivatives == Derivatives::kState ? nz
                                                         : nz + na;
  Mat S0;
  if (ncols > 0) {
    Mat xz(nx, nz), xp(nx, np), pz(np, nz), pp(np, np);
    section_->lift_jacobian(z, p, xz, xp, pz, pp);
    S0 = Mat::Zero(nx + np + nth, ncols);
    S0.block(0, 0, nx, nz) = xz;
    S0.block(nx, 0, np, nz) = pz;
    if (ncols > nz) {
      S0.block(0, nz, nx, nphys) = xp.leftCols(nphys);
      S0.block(nx, nz, np, nphys) = pp.leftCols(nphys);
      if (nth > 0) S0.block(nx + np, nz + nphys, nth, nth).setIdentity();
    }
  }
  StrideEvaluation ev;
  ev.simulation = simulate(sys, policy_.get(), section_.get(), section_->start_phase(), x0, q0,
                           ncols > 0 ? &S0 : nullptr, std::numeric_limits<double>::infinity(),
                           options_, workspace, trajectory);
  const SimulationResult& sim = ev.simulation;
  const Vec p_end = sim.q.head(np);
  ev.z.resize(nz);
  section_->project(sim.x, p_end, ev.z);
  ev.period = sim.t;
  if (ncols > 0) {
    Mat zx(nz, nx), zp(nz, np);
    section_->project_jacobian(sim.x, p_end, zx, zp);
    Mat dz = zx * sim.S.topRows(nx) + zp * sim.S.middleRows(nx, np);
    ev.jacobian = dz.leftCols(nz);
    if (ncols > nz) ev.parameter_jacobian = dz.rightCols(na);
    ev.period_gradient = sim.dt;
  }
  return ev;
}

void ReturnMap::evaluate_into(const Vec& z, const Vec& alpha, Derivatives derivatives,
                              Workspace& workspace, StrideEvaluation& out,
                              Trajectory* trajectory) const {
  out = evaluate(z, alpha, derivatives, workspace, trajectory);
}

}  // namespace stridemap
