#include "stridemap/control/bounding_controller.hpp"

#include <cmath>

namespace stridemap {

namespace {
Vec theta_values(const BoundingGaitReference& g, double c, double K, double K_vel) {
  Vec v(10);
  v << g.gamma_a_td, g.gamma_p_td, g.gamma_p_lo, c, K, g.energy, g.dphi_a, g.dphi_p, K_vel,
      g.forward_speed;
  for (int i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i])) throw InvalidArgument("gait", "controller values must be finite");
  return v;
}
}  // namespace

BoundingController::BoundingController(const Bounding& model, const BoundingGaitReference& gait,
                                       double c, double K, double K_vel)
    : StridePolicy({"gamma_a_td_bar", "gamma_p_td_bar", "gamma_p_lo_bar", "c", "K", "energy_bar",
                    "dphi_a_bar", "dphi_p_bar", "K_vel", "xd_bar"},
                   theta_values(gait, c, K, K_vel)),
      model_(model),
      td_a_(model.guard_touchdown(Bounding::kAnterior)),
      td_p_(model.guard_touchdown(Bounding::kPosterior)),
      lo_a_(model.guard_liftoff(Bounding::kAnterior)),
      lo_p_(model.guard_liftoff(Bounding::kPosterior)) {
  if (K != 0.0 && (std::abs(gait.dphi_a) < 1e-9 || std::abs(gait.dphi_p) < 1e-9))
    throw InvalidArgument("gait", "dphi_a and dphi_p must be nonzero for the energy controller");
  if (!(K >= 0.0)) throw InvalidArgument("K", "must be >= 0 (seed 003 uses K in [0, 1])");
}

bool BoundingController::acts_on(int e) const {
  return e == kStrideStart || e == td_a_ || e == td_p_ || e == lo_a_ || e == lo_p_;
}

void BoundingController::apply(int e, int phase, const CRef& x, const CRef& p, const CRef& th,
                               VRef pn) const {
  pn = p;
  Vec gx(6), gp(p.size());
  if (e == kStrideStart) {
    pn[Bounding::kGammaA] = th[kGammaATd];
    pn[Bounding::kGammaP] = th[kGammaPTd];
  }
  if (e == lo_a_) {
    pn[Bounding::kGammaP] = -Bounding::leg_angle(Bounding::kAnterior, x, p, gx, gp) +
                            th[kKvel] * (th[kXd] - x[3]);
  } else if (e == lo_p_) {
    pn[Bounding::kGammaA] =
        th[kGammaATd] + th[kC] * (th[kGammaPLo] - Bounding::leg_angle(Bounding::kPosterior, x, p, gx, gp));
  }
  const double dE = model_.energy(phase, x, p) - th[kEnergy];
  if (e == kStrideStart || e == td_a_) pn[Bounding::kTauA] = th[kK] != 0.0 ? -th[kK] * dE / th[kDphiA] : 0.0;
  if (e == td_p_) pn[Bounding::kTauP] = th[kK] != 0.0 ? -th[kK] * dE / th[kDphiP] : 0.0;
}

void BoundingController::apply_jacobian(int e, int phase, const CRef& x, const CRef& p,
                                        const CRef& th, MRef px, MRef pp, MRef pt) const {
  px.setZero();
  pp.setIdentity();
  pt.setZero();
  Vec gx(6), gp(p.size());
  if (e == kStrideStart) {
    pp(Bounding::kGammaA, Bounding::kGammaA) = pp(Bounding::kGammaP, Bounding::kGammaP) = 0.0;
    pt(Bounding::kGammaA, kGammaATd) = 1.0;
    pt(Bounding::kGammaP, kGammaPTd) = 1.0;
  }
  if (e == lo_a_) {
    const int r = Bounding::kGammaP;
    Bounding::leg_angle(Bounding::kAnterior, x, p, gx, gp);  // fills the gradients
    px.row(r) = -gx.transpose();
    px(r, 3) -= th[kKvel];
    pp.row(r) = -gp.transpose();
    pt(r, kKvel) = th[kXd] - x[3];
    pt(r, kXd) = th[kKvel];
  } else if (e == lo_p_) {
    const int r = Bounding::kGammaA;
    const double g = Bounding::leg_angle(Bounding::kPosterior, x, p, gx, gp);
    px.row(r) = -th[kC] * gx.transpose();
    pp.row(r) = -th[kC] * gp.transpose();
    pt(r, kGammaATd) = 1.0;
    pt(r, kC) = th[kGammaPLo] - g;
    pt(r, kGammaPLo) = th[kC];
  }
  auto torque = [&](int slot, int dphi) {
    pp.row(slot).setZero();
    if (th[kK] == 0.0) {
      // tau = -K dE / dphi vanishes identically in (x, p); only dtau/dK survives.
      if (th[dphi] != 0.0) pt(slot, kK) = -(model_.energy(phase, x, p) - th[kEnergy]) / th[dphi];
      return;
    }
    Vec ex(6), ep(p.size());
    model_.energy_gradient(phase, x, p, ex, ep);
    const double dE = model_.energy(phase, x, p) - th[kEnergy];
    const double s = -th[kK] / th[dphi];
    px.row(slot) = s * ex.transpose();
    pp.row(slot) = s * ep.transpose();
    pt(slot, kK) = -dE / th[dphi];
    pt(slot, kEnergy) = th[kK] / th[dphi];
    pt(slot, dphi) = th[kK] * dE / (th[dphi] * th[dphi]);
  };
  if (e == kStrideStart || e == td_a_) torque(Bounding::kTauA, kDphiA);
  if (e == td_p_) torque(Bounding::kTauP, kDphiP);
}

}  // namespace stridemap
