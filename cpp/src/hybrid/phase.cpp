#include "stridemap/hybrid/phase.hpp"

#include <stdexcept>

namespace stridemap {

void Phase::flow(double, const CRef&, const CRef&, VRef) const {
  throw std::logic_error("phase " + name_ + " has no closed-form flow");
}

void Phase::flow_jacobians(double, const CRef&, const CRef&, MRef, MRef) const {
  throw std::logic_error("phase " + name_ + " has no closed-form flow");
}

double Phase::guard_curvature_bound(const Guard&, const CRef&, const CRef&, double) const {
  throw std::logic_error("phase " + name_ + " has no closed-form flow");
}

}  // namespace stridemap
