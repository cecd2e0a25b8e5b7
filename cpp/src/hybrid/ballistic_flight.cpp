#include "stridemap/hybrid/ballistic_flight.hpp"

namespace stridemap {

void BallisticFlight::vector_field(const CRef& x, const CRef& p, VRef f) const {
  for (int i = 0; i < nq_; ++i) {
    f[i] = x[nq_ + i];
    f[nq_ + i] = 0.0;
  }
  f[nq_ + 1] = -p[ig_];
}

void BallisticFlight::jacobians(const CRef&, const CRef&, MRef fx, MRef fp) const {
  set_zero(fx);
  fx.topRightCorner(nq_, nq_).setIdentity();
  set_zero(fp);
  fp(nq_ + 1, ig_) = -1.0;
}

void BallisticFlight::flow(double t, const CRef& x0, const CRef& p, VRef x) const {
  const double g = p[ig_];
  for (int i = 0; i < nq_; ++i) {
    x[i] = x0[i] + t * x0[nq_ + i];
    x[nq_ + i] = x0[nq_ + i];
  }
  x[1] -= 0.5 * g * t * t;
  x[nq_ + 1] -= g * t;
}

void BallisticFlight::flow_jacobians(double t, const CRef&, const CRef&, MRef dx0, MRef dp) const {
  dx0.setIdentity();
  dx0.topRightCorner(nq_, nq_).diagonal().setConstant(t);
  dp.setZero();
  dp(1, ig_) = -0.5 * t * t;
  dp(nq_ + 1, ig_) = -t;
}

}  // namespace stridemap
