#include "stridemap/control/fixed_controls.hpp"

#include <cmath>

#include "stridemap/hybrid/hybrid_system.hpp"

namespace stridemap {

FixedControls::FixedControls(const HybridSystem& system, const std::vector<std::string>& slots,
                             const Vec& values)
    : StridePolicy(slots, values) {
  if (static_cast<Eigen::Index>(slots.size()) != values.size())
    throw InvalidArgument("values", "expected one value per slot");
  for (std::size_t i = 0; i < slots.size(); ++i) {
    if (!std::isfinite(values[static_cast<Eigen::Index>(i)]))
      throw InvalidArgument(slots[i], "must be finite");
    index_.push_back(system.internal_index(slots[i]));
  }
}

void FixedControls::apply(int, int, const CRef&, const CRef& p, const CRef& theta,
                          VRef p_plus) const {
  p_plus = p;
  for (std::size_t i = 0; i < index_.size(); ++i)
    p_plus[index_[i]] = theta[static_cast<Eigen::Index>(i)];
}

void FixedControls::apply_jacobian(int, int, const CRef&, const CRef&, const CRef&, MRef px, MRef pp,
                                   MRef ptheta) const {
  px.setZero();
  pp.setIdentity();
  ptheta.setZero();
  for (std::size_t i = 0; i < index_.size(); ++i) {
    pp(index_[i], index_[i]) = 0.0;
    ptheta(index_[i], static_cast<Eigen::Index>(i)) = 1.0;
  }
}

}  // namespace stridemap
