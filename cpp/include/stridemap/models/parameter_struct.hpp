#pragma once
/// @file
/// A model's physical parameters as a struct of named doubles, converted to and from
/// the parameter vector of the model (HybridSystem::parameters()) through one table per
/// struct: `static constexpr std::array<Field<P>, N> kFields`, the names and members in
/// the order of the vector. The conversions live here once; each struct's to_vector(),
/// from_vector() and names() call them.
#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "stridemap/core/errors.hpp"
#include "stridemap/core/types.hpp"

namespace stridemap {

/// One field of a parameter struct: its name, its member and its SI unit (as the
/// model reports it, HybridSystem::parameter_units()).
template <class P>
struct Field {
  const char* name;
  double P::*member;
  const char* unit;
};

/// The fields' values in table order.
template <class P>
Vec parameters_to_vector(const P& q) {
  Vec v(static_cast<Eigen::Index>(P::kFields.size()));
  for (std::size_t i = 0; i < P::kFields.size(); ++i) v[static_cast<Eigen::Index>(i)] = q.*(P::kFields[i].member);
  return v;
}

/// The struct from values in table order; throws InvalidArgument naming @p what for a
/// vector of another size.
template <class P>
P parameters_from_vector(const CRef& v, const char* what) {
  if (v.size() != static_cast<Eigen::Index>(P::kFields.size()))
    throw InvalidArgument(what, "expected " + std::to_string(P::kFields.size()) + " parameters, got " +
                                    std::to_string(v.size()));
  P q;
  for (std::size_t i = 0; i < P::kFields.size(); ++i) q.*(P::kFields[i].member) = v[static_cast<Eigen::Index>(i)];
  return q;
}

/// The fields' names in table order.
template <class P>
std::vector<std::string> parameter_field_names() {
  std::vector<std::string> names;
  for (const auto& f : P::kFields) names.emplace_back(f.name);
  return names;
}

/// The fields' units in table order.
template <class P>
std::vector<std::string> parameter_field_units() {
  std::vector<std::string> units;
  for (const auto& f : P::kFields) units.emplace_back(f.unit);
  return units;
}

}  // namespace stridemap
