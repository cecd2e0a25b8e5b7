#include "stridemap/hybrid/ballistic_flight.hpp"

namespace stridemap {

void BallisticFlight::field(const Phase& phase, const double* x, const double* p, double* f) {
  const auto& b = static_cast<const BallisticFlight&>(phase);
  const int nq = b.nq_;
  for (int i = 0; i < nq; ++i) {
    f[i] = x[nq + i];
    f[nq + i] = 0.0;
  }
  f[nq + 1] = -p[b.ig_];
}

void BallisticFlight::vector_field(const CRef& x, const CRef& p, VRef f) const {
  field(*this, x.data(), p.data(), f.data());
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
