#include "stridemap/control/virtual_pivot.hpp"

#include <cmath>

namespace stridemap {

namespace {
std::vector<std::string> names(bool symmetric, bool thrust) {
  std::vector<std::string> n{"k_p", "k_a", "d_p", "d_a", "l_p", "theta_td_p"};
  if (!symmetric) {
    n.push_back("l_a");
    n.push_back("theta_td_a");
  }
  if (thrust) {
    n.push_back("p_p");
    n.push_back("p_a");
  }
  return n;
}
Vec checked(const Vec& v, bool symmetric, bool thrust) {
  const auto n = names(symmetric, thrust);
  if (v.size() != static_cast<Eigen::Index>(n.size()))
    throw InvalidArgument("values", "expected " + std::to_string(n.size()) + " values, got " +
                                        std::to_string(v.size()));
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    const std::string& name = n[static_cast<std::size_t>(i)];
    if (!std::isfinite(v[i])) throw InvalidArgument(name, "must be finite");
    const bool positive = name[0] == 'k' || name[0] == 'l' || name[0] == 'p';
    if (positive && !(v[i] > 0.0))
      throw InvalidArgument(name, "must be > 0, got " + std::to_string(v[i]));
  }
  return v;
}
}  // namespace

VirtualPivot::VirtualPivot(const Minitaur& model, const Vec& values, bool symmetric, bool thrust)
    : StridePolicy(names(symmetric, thrust), checked(values, symmetric, thrust)),
      symmetric_(symmetric),
      thrust_(thrust) {
  (void)model;
}

void VirtualPivot::apply(int, int, const CRef& x, const CRef& p, const CRef& th, VRef pn) const {
  using M = Minitaur;
  pn = p;
  pn[M::kKp] = th[kKp];
  pn[M::kKa] = th[kKa];
  pn[M::kDp] = th[kDp];
  pn[M::kDa] = th[kDa];
  pn[M::kLp] = th[kLp];
  pn[M::kTdP] = th[kTdP];
  if (symmetric_) {
    pn[M::kLa] = th[kLp];
    pn[M::kTdA] = M_PI - M::leg_angle(M::kPosterior, x, p);  // (4.7)
  } else {
    pn[M::kLa] = th[kLa];
    pn[M::kTdA] = th[kTdA];
  }
  if (thrust_) {
    const int i = symmetric_ ? 6 : 8;
    pn[M::kThrustP] = th[i];
    pn[M::kThrustA] = th[i + 1];
  }
}

void VirtualPivot::apply_jacobian(int, int, const CRef& x, const CRef& p, const CRef&, MRef px,
                                  MRef pp, MRef pt) const {
  using M = Minitaur;
  px.setZero();
  pp.setIdentity();
  pt.setZero();
  const int rows[] = {M::kKp, M::kKa, M::kDp, M::kDa, M::kLp, M::kTdP, M::kLa, M::kTdA};
  for (int r : rows) pp(r, r) = 0.0;
  for (int i = 0; i < 6; ++i) pt(rows[i], i) = 1.0;
  if (symmetric_) {
    Eigen::Matrix<double, M::kNumX, 1> gx;
    Eigen::Matrix<double, M::kNumP, 1> gp;
    M::leg_angle(M::kPosterior, x, p, gx, gp);
    pt(M::kLa, kLp) = 1.0;
    px.row(M::kTdA) = -gx.transpose();
    pp.row(M::kTdA) = -gp.transpose();
  } else {
    pt(M::kLa, kLa) = 1.0;
    pt(M::kTdA, kTdA) = 1.0;
  }
  if (thrust_) {
    const int i = symmetric_ ? 6 : 8;
    pp(M::kThrustP, M::kThrustP) = pp(M::kThrustA, M::kThrustA) = 0.0;
    pt(M::kThrustP, i) = 1.0;
    pt(M::kThrustA, i + 1) = 1.0;
  }
}

}  // namespace stridemap
