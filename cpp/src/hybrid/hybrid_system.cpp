#include "stridemap/hybrid/hybrid_system.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace stridemap {

namespace {
int find_name(const std::vector<std::string>& names, const std::string& name,
              const std::string& what) {
  auto it = std::find(names.begin(), names.end(), name);
  if (it == names.end()) {
    std::string known;
    for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
    throw InvalidArgument(what, "unknown name '" + name + "' (known: " + known + ")");
  }
  return static_cast<int>(it - names.begin());
}
}  // namespace

Vec HybridSystem::initial_p() const {
  Vec p(num_p());
  p << parameters_, internal_defaults_;
  return p;
}

int HybridSystem::max_guards_per_phase() const {
  std::size_t m = 0;
  for (const auto& ph : phases_) m = std::max(m, ph->guards().size());
  return static_cast<int>(m);
}

int HybridSystem::phase_index(const std::string& name) const {
  std::vector<std::string> names;
  for (const auto& ph : phases_) names.push_back(ph->name());
  return find_name(names, name, "phase");
}

int HybridSystem::guard_index(const std::string& name) const {
  std::vector<std::string> names;
  for (const auto& g : guards_) names.push_back(g->name());
  return find_name(names, name, "guard");
}

int HybridSystem::parameter_index(const std::string& name) const {
  return find_name(parameter_names_, name, "parameter");
}

int HybridSystem::internal_index(const std::string& name) const {
  return num_parameters() + find_name(internal_names_, name, "internal");
}

double HybridSystem::energy(int, const CRef&, const CRef&) const {
  return std::numeric_limits<double>::quiet_NaN();
}

void HybridSystem::energy_gradient(int, const CRef&, const CRef&, VRef ex, VRef ep) const {
  ex.setConstant(std::numeric_limits<double>::quiet_NaN());
  ep.setConstant(std::numeric_limits<double>::quiet_NaN());
}

void HybridSystem::set_parameters(std::vector<std::string> names, Vec values, std::vector<std::string> units) {
  if (static_cast<Eigen::Index>(names.size()) != values.size())
    throw std::logic_error("set_parameters: size mismatch");
  if (units.empty()) units.assign(names.size(), "");
  if (units.size() != names.size()) throw std::logic_error("set_parameters: units size mismatch");
  for (std::size_t i = 0; i < names.size(); ++i)
    if (!std::isfinite(values[static_cast<Eigen::Index>(i)]))
      throw InvalidArgument(names[i], "must be finite");
  parameter_names_ = std::move(names);
  parameter_units_ = std::move(units);
  parameters_ = std::move(values);
}

void HybridSystem::set_internal(std::vector<std::string> names, Vec defaults) {
  if (static_cast<Eigen::Index>(names.size()) != defaults.size())
    throw std::logic_error("set_internal: size mismatch");
  internal_names_ = std::move(names);
  internal_defaults_ = std::move(defaults);
}

int HybridSystem::add_phase(std::unique_ptr<Phase> phase) {
  phases_.push_back(std::move(phase));
  return static_cast<int>(phases_.size()) - 1;
}

int HybridSystem::add_guard(std::unique_ptr<Guard> guard) {
  guards_.push_back(std::move(guard));
  return static_cast<int>(guards_.size()) - 1;
}

void HybridSystem::add_section(std::shared_ptr<const Section> section) {
  if (!section) throw InvalidArgument("section", "must not be null");
  for (const auto& s : sections_)
    if (s->name() == section->name())
      throw InvalidArgument("section", "a section named '" + section->name() + "' is already declared");
  sections_.push_back(std::move(section));
}

std::shared_ptr<const Section> HybridSystem::section(const std::string& name) const {
  for (const auto& s : sections_)
    if (s->name() == name) return s;
  std::string known;
  for (const auto& s : sections_) known += (known.empty() ? "" : ", ") + s->name();
  throw InvalidArgument("section", "unknown section '" + name + "' of " + this->name() + " (known: " +
                                       (known.empty() ? "none" : known) + ")");
}

std::vector<std::string> HybridSystem::section_names() const {
  std::vector<std::string> names;
  for (const auto& s : sections_) names.push_back(s->name());
  return names;
}

void HybridSystem::require_positive(const std::string& name, bool allow_zero) const {
  const double v = parameters_[parameter_index(name)];
  if (!(allow_zero ? v >= 0.0 : v > 0.0))
    throw InvalidArgument(name, std::string("must be ") + (allow_zero ? ">= 0" : "> 0") +
                                    ", got " + std::to_string(v));
}

}  // namespace stridemap
