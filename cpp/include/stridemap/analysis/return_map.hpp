#pragma once
/// @file
/// Poincare return maps P(z, alpha) with their exact Jacobians DP = dP/dz and
/// dP/dalpha (seed 003, eq. 15: P = Pi o F o Sigma).
#include <memory>
#include <string>
#include <vector>

#include "stridemap/hybrid/stride_policy.hpp"
#include "stridemap/hybrid/hybrid_system.hpp"
#include "stridemap/hybrid/section.hpp"
#include "stridemap/hybrid/simulator.hpp"

namespace stridemap {

/// What derivatives a return-map evaluation computes.
enum class Derivatives { kNone, kState, kStateAndParameters };

/// One evaluation of the return map.
struct StrideEvaluation {
  Vec z;            ///< P(z, alpha)
  Mat jacobian;     ///< dP/dz (nz x nz), if requested
  Mat parameter_jacobian;  ///< dP/dalpha (nz x nalpha), if requested
  double period = 0.0;     ///< stride duration, s
  Vec period_gradient;     ///< d period / d[z; alpha] (as many entries as columns computed)
  SimulationResult simulation;  ///< events, phase sequence, final state and sensitivities
  /// The first run of this stride failed and the confirming run
  /// (SimulationOptions::confirm_failures) completed it: the result is the
  /// confirming run's.
  bool failure_refuted = false;
};

/// The return map of a model, a stride policy and a section.
///
/// The parameters alpha are the model's physical parameters followed by the
/// policy's parameters; alpha() gives their values. The map is immutable and
/// thread-safe; each thread passes its own Workspace.
class ReturnMap {
 public:
  ReturnMap(std::shared_ptr<const HybridSystem> system, std::shared_ptr<const StridePolicy> policy,
            std::shared_ptr<const Section> section, SimulationOptions options = {});

  const HybridSystem& system() const { return *system_; }
  const StridePolicy* policy() const { return policy_.get(); }
  const Section& section() const { return *section_; }
  const SimulationOptions& options() const { return options_; }
  std::shared_ptr<const HybridSystem> system_ptr() const { return system_; }
  std::shared_ptr<const StridePolicy> policy_ptr() const { return policy_; }
  std::shared_ptr<const Section> section_ptr() const { return section_; }

  int dim() const { return section_->dim(); }
  int num_alpha() const { return static_cast<int>(alpha_names_.size()); }
  const std::vector<std::string>& alpha_names() const { return alpha_names_; }
  /// Index of a parameter in alpha; throws InvalidArgument if unknown.
  int alpha_index(const std::string& name) const;
  const Vec& alpha() const { return alpha_; }
  /// The options of the run that confirms a failure (the same as options() for
  /// FailureCheck::kNone).
  const SimulationOptions& confirmation_options() const { return confirm_options_; }

  /// Evaluates P(z, alpha). Throws InvalidArgument for a wrong size or non-finite
  /// input, a StrideError subclass if the stride fails.
  ///
  /// A failed stride is confirmed before it is reported (options().confirm_failures):
  /// the stride is run again with the confirmation options (confirmation_options());
  /// if that run fails too, its failure is thrown (the more accurate of the two, with
  /// "confirmed by ..." and the first run's failure in the message; but where it is an
  /// IntegratorError and the first run's failure was not, the first run's, "seen by
  /// ..."); if it completes, its stride is the result and
  /// StrideEvaluation::failure_refuted is set. Failures of the lift (a z outside
  /// the section's domain) are not re-run: they do not depend on the integration.
  StrideEvaluation evaluate(const Vec& z, const Vec& alpha, Derivatives derivatives,
                            Workspace& workspace, Trajectory* trajectory = nullptr) const;
  /// As evaluate(), into @p out, reusing its storage: once @p out and @p workspace
  /// have seen a stride of the same shape, a stride allocates no memory.
  void evaluate_into(const Vec& z, const Vec& alpha, Derivatives derivatives, Workspace& workspace,
                     StrideEvaluation& out, Trajectory* trajectory = nullptr) const;
  /// Evaluates with the default alpha.
  StrideEvaluation evaluate(const Vec& z, Derivatives derivatives, Workspace& workspace,
                            Trajectory* trajectory = nullptr) const {
    return evaluate(z, alpha_, derivatives, workspace, trajectory);
  }

 private:
  std::shared_ptr<const HybridSystem> system_;
  std::shared_ptr<const StridePolicy> policy_;
  std::shared_ptr<const Section> section_;
  SimulationOptions options_, confirm_options_;
  std::vector<std::string> alpha_names_;
  Vec alpha_;
};

}  // namespace stridemap
