#pragma once
/// @file
/// A hybrid dynamical system: phases, guards (with resets), named states and
/// parameters. Models derive from HybridSystem and are immutable once built:
/// all working memory of a simulation lives in a Workspace (simulator.hpp), so
/// one model serves many threads.
#include <memory>
#include <string>
#include <vector>

#include "stridemap/hybrid/guard.hpp"
#include "stridemap/hybrid/phase.hpp"
#include "stridemap/hybrid/section.hpp"

namespace stridemap {

/// Base class of all models.
///
/// The parameter vector p = [physical | internal]: the first num_parameters()
/// entries are the model's physical parameters (named, user-visible, and the
/// variables of parameter Jacobians); the remaining entries are internal slots
/// written by resets and stride policies: controls (touchdown angles, hip
/// torques) and memory (toe positions, which legs have had a stance).
class HybridSystem {
 public:
  virtual ~HybridSystem() = default;
  HybridSystem(const HybridSystem&) = delete;
  HybridSystem& operator=(const HybridSystem&) = delete;

  /// Model name, e.g. "Bounding".
  virtual std::string name() const = 0;

  int num_states() const { return static_cast<int>(state_names_.size()); }
  int num_parameters() const { return static_cast<int>(parameter_names_.size()); }
  int num_internal() const { return static_cast<int>(internal_names_.size()); }
  /// Size of the full parameter vector p (physical + internal).
  int num_p() const { return num_parameters() + num_internal(); }
  const std::vector<std::string>& state_names() const { return state_names_; }
  const std::vector<std::string>& parameter_names() const { return parameter_names_; }
  /// The SI unit of each parameter, in the order of parameter_names() ("" where the
  /// model gives none).
  const std::vector<std::string>& parameter_units() const { return parameter_units_; }
  const std::vector<std::string>& internal_names() const { return internal_names_; }
  /// Physical parameter values of this model instance.
  const Vec& parameters() const { return parameters_; }
  /// The full parameter vector with the internal slots at their defaults.
  Vec initial_p() const;
  /// The default values of the internal slots.
  const Vec& internal_defaults() const { return internal_defaults_; }

  int num_phases() const { return static_cast<int>(phases_.size()); }
  const Phase& phase(int i) const { return *phases_.at(static_cast<std::size_t>(i)); }
  int num_guards() const { return static_cast<int>(guards_.size()); }
  const Guard& guard(int i) const { return *guards_.at(static_cast<std::size_t>(i)); }
  /// Largest number of guards watched by any one phase.
  int max_guards_per_phase() const;

  /// The Poincare sections the model declares (registered by its constructor with
  /// add_section()), by name; throws InvalidArgument naming the known ones if unknown.
  std::shared_ptr<const Section> section(const std::string& name) const;
  /// The names of the declared sections, in the order of declaration.
  std::vector<std::string> section_names() const;

  /// Index of a phase / guard / physical parameter / internal slot (into p) by
  /// name; throws InvalidArgument naming @p what if unknown.
  int phase_index(const std::string& name) const;
  int guard_index(const std::string& name) const;
  int parameter_index(const std::string& name) const;
  int internal_index(const std::string& name) const;

  /// Checks a physical parameter vector (e.g. positive masses); throws
  /// InvalidArgument naming the first invalid parameter. Called for every
  /// parameter vector that differs from the model's own.
  virtual void check_parameters(const CRef& parameters) const { (void)parameters; }

  /// Total mechanical energy in phase @p phase (J); models without an energy
  /// return NaN.
  virtual double energy(int phase, const CRef& x, const CRef& p) const;
  /// Gradient of energy() with respect to x and p.
  virtual void energy_gradient(int phase, const CRef& x, const CRef& p, VRef ex, VRef ep) const;

 protected:
  HybridSystem() = default;
  void set_states(std::vector<std::string> names) { state_names_ = std::move(names); }
  /// Declares the physical parameters; throws InvalidArgument naming the first
  /// non-finite value.
  /// Declares the physical parameters: names, values and SI units (one per name, e.g.
  /// "N/m"; empty: none given, each unit "").
  void set_parameters(std::vector<std::string> names, Vec values, std::vector<std::string> units = {});
  void set_internal(std::vector<std::string> names, Vec defaults);
  int add_phase(std::unique_ptr<Phase> phase);
  int add_guard(std::unique_ptr<Guard> guard);
  /// Declares a section (its name unique among the model's sections); sections are
  /// immutable and shared by every map built on them.
  void add_section(std::shared_ptr<const Section> section);
  /// Throws InvalidArgument unless parameter @p name is > 0 (or >= 0).
  void require_positive(const std::string& name, bool allow_zero = false) const;

 private:
  std::vector<std::string> state_names_;
  std::vector<std::string> parameter_names_, parameter_units_;
  std::vector<std::string> internal_names_;
  Vec parameters_;
  Vec internal_defaults_;
  std::vector<std::unique_ptr<Phase>> phases_;
  std::vector<std::unique_ptr<Guard>> guards_;
  std::vector<std::shared_ptr<const Section>> sections_;
};

}  // namespace stridemap
