// The safeguarded root search of the closed-form phases (hybrid/scalar_root.hpp):
// the first zero of a falling parabola (a ballistic flight's touchdown guard) against its
// closed form, for curvature bounds from the exact one to ten times it.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "stridemap/hybrid/scalar_root.hpp"

namespace {

using stridemap::first_zero;

/// F(t) = F0 + v t - g t^2 / 2 and its first zero t* = (v + sqrt(v^2 + 2 g F0)) / g (F0 > 0).
struct Parabola {
  double F0, v, g;
  void operator()(double t, double& F, double& dF) const {
    F = F0 + v * t - 0.5 * g * t * t;
    dF = v - g * t;
  }
  /// t* without cancellation: 2 F0 / (sqrt(v^2 + 2 g F0) - v) when v < 0.
  double root() const {
    const double d = std::sqrt(v * v + 2.0 * g * F0);
    return v >= 0.0 ? (v + d) / g : 2.0 * F0 / (d - v);
  }
};

TEST(FirstZero, FindsTheTouchdownOfABallisticFlightForEveryCurvatureBound) {
  // the fall of a SLIP from its apex (y = 1 m) to the touchdown height l0 cos(0.3), l0 = 1 - 1e-6 m,
  // with bounds from the exact curvature up (the generated models' is 1e-12 above it)
  const Parabola fall{1.0 - (1.0 - 1e-6) * std::cos(0.3), 0.0, 9.81};
  for (double factor : {1.0, 1.0 + 1e-12, 1.0 + 1e-9, 1.001, 2.0, 10.0}) {
    const double t = first_zero(fall, 0.0, 5.0, fall.g * factor + 1e-300);
    EXPECT_NEAR(t, fall.root(), 2e-14) << "bound " << factor << " g";
  }
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> height(1e-4, 0.5), speed(-3.0, 3.0), pad(0.0, 1.0);
  int n = 0;
  for (int i = 0; i < 2000; ++i) {
    const Parabola p{height(rng), speed(rng), 9.81};
    for (double factor : {1.0, 1.0 + 1e-12 * pad(rng), 1.0 + pad(rng)}) {
      const double t = first_zero(p, 0.0, 5.0, p.g * factor);
      // t_tol (1e-14) and the search's rounding band: |F| <= 1e-14 max(1, |F0|) counts as zero,
      // which is that over |F'(t*)| in time
      const double band = 1e-14 * std::max(1.0, p.F0) / std::abs(p.v - p.g * p.root());
      EXPECT_NEAR(t, p.root(), 2e-14 + band) << p.F0 << " " << p.v << " " << factor;
      ++n;
    }
  }
  EXPECT_EQ(n, 6000);
}

TEST(FirstZero, ConvergingOntoTheZeroFromAboveEndsAtTheZero) {
  // The touchdown of the generated SLIP's closed-form fall from its apex (y0 = 1 m, yd0 = 0)
  // with l0 = 1 - 1e-6 m, gamma = 0.3, evaluated as the flow and the guard compute it
  // (y(t) = y0 + t yd0 + (t^2 / 2) a, h = y - l0 cos(gamma)), with the generated bound
  // g (1 + 1e-12). In the stride this search once ended a probe 1e-10 s past the zero (its
  // Newton polish converged onto the zero from above); alone it takes another path, so the
  // stride itself is the regression test (test_symbolic_seeds.py, perturbed leg lengths).
  const double y0 = 1.0, yd0 = 0.0, a = -9.81, l0 = 1.0 - 1e-6, gamma = 0.3;
  auto F = [&](double t, double& h, double& dh) {
    const double y = y0 + t * yd0 + (0.5 * t * t) * a;
    h = y - l0 * std::cos(gamma);
    dh = yd0 + t * a;
  };
  const double root = std::sqrt(2.0 * (y0 - l0 * std::cos(gamma)) / 9.81);
  const double t = first_zero(F, 0.0, 5.0, 9.81 * (1.0 + 1e-12) + 1e-300);
  EXPECT_NEAR(t, root, 1e-14);
}

TEST(FirstZero, NoZeroBeforeTheEndIsInfinity) {
  const Parabola p{0.5, 2.0, 9.81};   // zero at 0.6 s
  EXPECT_TRUE(std::isinf(first_zero(p, 0.0, 0.5, 9.81)));
  EXPECT_NEAR(first_zero(p, 0.0, 0.7, 9.81), p.root(), 1e-14);
}

}  // namespace
