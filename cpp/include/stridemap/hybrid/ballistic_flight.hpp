#pragma once
/// @file
/// A ballistic flight phase with closed-form flow, for models whose state is
/// x = (q, qdot) with the vertical coordinate at index 1 of q.
#include <functional>

#include "stridemap/hybrid/phase.hpp"

namespace stridemap {

/// Flight under gravity: qddot = (0, -g, 0, ...), integrated in closed form,
///   q(t) = q0 + qdot0 t - (g t^2 / 2) e_y,  qdot(t) = qdot0 - g t e_y,
/// where g = p[gravity_index]. The guard curvature bounds are supplied by the
/// model (a functor of guard, x0, p, t_max).
class BallisticFlight final : public Phase {
 public:
  using CurvatureBound = std::function<double(const Guard&, const CRef&, const CRef&, double)>;
  BallisticFlight(std::string name, std::vector<int> guards, int num_positions, int gravity_index,
                  CurvatureBound bound)
      : Phase(std::move(name), std::move(guards), StrideStatus::kNoTouchdown),
        nq_(num_positions),
        ig_(gravity_index),
        bound_(std::move(bound)) {
    set_field_kernel(&field);
  }

  void vector_field(const CRef& x, const CRef& p, VRef f) const override;
  void jacobians(const CRef& x, const CRef& p, MRef fx, MRef fp) const override;
  bool has_closed_form() const override { return true; }
  void flow(double t, const CRef& x0, const CRef& p, VRef x) const override;
  void flow_jacobians(double t, const CRef& x0, const CRef& p, MRef dx0, MRef dp) const override;
  double guard_curvature_bound(const Guard& g, const CRef& x0, const CRef& p,
                               double t_max) const override {
    return bound_(g, x0, p, t_max);
  }

 private:
  /// f = (qdot, 0, -g, 0, ...) on arrays (the field kernel and vector_field()).
  static void field(const Phase& phase, const double* x, const double* p, double* f);
  int nq_;
  int ig_;
  CurvatureBound bound_;
};

}  // namespace stridemap
