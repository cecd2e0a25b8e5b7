#pragma once
// Small shared fixtures of the gtest suite.
#include <initializer_list>

#include "stridemap/core/types.hpp"

namespace stridemap_test {

inline stridemap::Vec vec(std::initializer_list<double> v) {
  stridemap::Vec out(static_cast<Eigen::Index>(v.size()));
  Eigen::Index i = 0;
  for (double a : v) out[i++] = a;
  return out;
}

/// The passive bounding fixed point (gamma_a = 0.2, gamma_p = 0.26, Table I),
/// located on the independent scipy implementation (tests/reference).
inline stridemap::Vec fixed_point() {
  return vec({0.322965936451375, -0.023206545975564, 1.2, -0.048585848929677, -4.685648620654215});
}

}  // namespace stridemap_test
