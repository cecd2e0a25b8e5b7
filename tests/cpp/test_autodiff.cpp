/// @file
/// The shared automatic differentiation (core/autodiff.hpp): atan2 in the fixed
/// storage against std::atan2 and central finite differences, the size checks of
/// the fixed storage, and the AD guards' value_and_rate (one directional
/// derivative) against value() and gradient() on every guard of the pronking and
/// Minitaur models at the events of a stride.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>

#include "fixtures.hpp"
#include "stridemap/analysis/return_map.hpp"
#include "stridemap/control/pronk_pitch_control.hpp"
#include "stridemap/control/virtual_pivot.hpp"
#include "stridemap/core/autodiff.hpp"
#include "stridemap/models/minitaur.hpp"
#include "stridemap/models/pronking.hpp"

namespace stridemap_test {
namespace {

using namespace stridemap;
using ad::AD;
using ad::Dual;

static_assert(std::is_same_v<decltype(atan2(std::declval<AD>(), std::declval<AD>())), AD>,
              "atan2 of two AD keeps the fixed derivative storage");
static_assert(std::is_same_v<decltype(atan2(std::declval<Dual>(), std::declval<Dual>())), Dual>,
              "atan2 of two Dual keeps the fixed derivative storage");

/// The arguments at the sample point; the test varies them linearly in two
/// variables around it, a = a0 + du0 + 2 du1, b = b0 + 3 du0 - du1.
struct Atan2Case {
  double a0, b0;
};

TEST(AutodiffAtan2, ValueAndDerivativesMatchLibmAndFiniteDifferences) {
  // Every quadrant, three half-axes and both sides of the branch cut (b < 0, a = 0,
  // where atan2 jumps by 2 pi and has no derivative). The central difference with
  // h = 1e-6 on |(a, b)| ~ 1 has truncation ~h^2 = 1e-12 and roundoff ~eps / h =
  // 2e-10, so 1e-8 leaves a wide margin.
  const Atan2Case cases[] = {{0.3, 0.7},  {0.3, -0.7}, {-0.3, -0.7}, {-0.3, 0.7}, {1.0, 0.0},
                             {0.0, 1.0},  {-1.0, 0.0},  {1e-3, -2.0}, {-1e-3, -2.0}};
  const double u0 = 0.1, u1 = -0.2, h = 1e-6;
  for (const Atan2Case& c : cases) {
    SCOPED_TRACE(testing::Message() << "(a, b) = (" << c.a0 << ", " << c.b0 << ")");
    auto fa = [&](double v0, double v1) { return c.a0 + (v0 - u0) + 2.0 * (v1 - u1); };
    auto fb = [&](double v0, double v1) { return c.b0 + 3.0 * (v0 - u0) - (v1 - u1); };
    const ad::VecT<AD> u = ad::seed(vec({u0, u1}), 2);
    const AD a = c.a0 + (u[0] - u0) + 2.0 * (u[1] - u1);
    const AD b = c.b0 + 3.0 * (u[0] - u0) - (u[1] - u1);
    const AD r = atan2(a, b);
    EXPECT_EQ(r.value(), std::atan2(c.a0, c.b0));
    ASSERT_EQ(r.derivatives().size(), 2);
    const double d0 = (std::atan2(fa(u0 + h, u1), fb(u0 + h, u1)) -
                       std::atan2(fa(u0 - h, u1), fb(u0 - h, u1))) / (2.0 * h);
    const double d1 = (std::atan2(fa(u0, u1 + h), fb(u0, u1 + h)) -
                       std::atan2(fa(u0, u1 - h), fb(u0, u1 - h))) / (2.0 * h);
    EXPECT_NEAR(r.derivatives()[0], d0, 1e-8);
    EXPECT_NEAR(r.derivatives()[1], d1, 1e-8);

    // The same along the direction (1, 0) in Dual: the same operations, so the same
    // value and the first derivative to rounding.
    const Dual ad0(u0, Eigen::Matrix<double, 1, 1>(1.0)), ad1(u1);
    const Dual rd = atan2(Dual(c.a0 + (ad0 - u0) + 2.0 * (ad1 - u1)),
                          Dual(c.b0 + 3.0 * (ad0 - u0) - (ad1 - u1)));
    EXPECT_EQ(rd.value(), r.value());
    EXPECT_NEAR(rd.derivatives()[0], r.derivatives()[0], 1e-15);
  }
}

TEST(AutodiffAtan2, ConstantArgumentsHaveNoDerivative) {
  // d atan2(a, b) = (b da - a db) / (a^2 + b^2) with da or db absent (a constant).
  const ad::VecT<AD> u = ad::seed(vec({0.4, -0.9}), 2);
  const AD ka(0.4), kb(-0.9);
  const AD ra = atan2(ka, u[1]), rb = atan2(u[0], kb), rk = atan2(ka, kb);
  const double r2 = 0.4 * 0.4 + 0.9 * 0.9;
  ASSERT_EQ(ra.derivatives().size(), 2);
  EXPECT_DOUBLE_EQ(ra.derivatives()[0], 0.0);
  EXPECT_DOUBLE_EQ(ra.derivatives()[1], -0.4 / r2);
  ASSERT_EQ(rb.derivatives().size(), 2);
  EXPECT_DOUBLE_EQ(rb.derivatives()[0], -0.9 / r2);
  EXPECT_DOUBLE_EQ(rb.derivatives()[1], 0.0);
  EXPECT_EQ(rk.derivatives().size(), 0);
  EXPECT_EQ(rk.value(), std::atan2(0.4, -0.9));
  Vec g(2);
  ad::derivatives_into(rk, 0, g);
  EXPECT_EQ(g, Vec::Zero(2));
}

TEST(AutodiffSizes, TheFixedStorageLimitsAreChecked) {
  const Vec small = Vec::Ones(3), big = Vec::Ones(ad::kMaxEntries + 1);
  EXPECT_NO_THROW(ad::seed(small, ad::kMaxDirections, ad::kMaxDirections - 3));
  EXPECT_THROW(ad::seed(small, ad::kMaxDirections + 1), std::length_error);
  EXPECT_THROW(ad::seed(big, ad::kMaxDirections), std::length_error);
  EXPECT_THROW(ad::seed(small, 4, 2), std::logic_error);  // directions 2 .. 4 of 4
  EXPECT_THROW(ad::local(big), std::length_error);
  EXPECT_NO_THROW(ad::local(Vec::Ones(ad::kMaxEntries)));
  EXPECT_THROW(ad::Seeded(Vec::Ones(20), Vec::Ones(ad::kMaxEntries + 1)), std::length_error);
  // Reading directions beyond those seeded is an error, not a read past the end.
  const ad::VecT<AD> u = ad::seed(small, 3);
  Vec out(3);
  EXPECT_THROW(ad::derivatives_into(u[0], 1, out), std::logic_error);
  // The message names the size and the limit.
  try {
    ad::seed(small, ad::kMaxDirections + 1);
    ADD_FAILURE() << "no exception";
  } catch (const std::length_error& e) {
    EXPECT_NE(std::string(e.what()).find("65 exceeds the maximum 64"), std::string::npos)
        << e.what();
  }
}

/// For every guard of @p P's model watched in the phase of each event of a stride:
/// value_and_rate() gives value() exactly and the rate dh/dx . f along the phase's
/// vector field f to rounding.
void expect_rates_match_gradients(const ReturnMap& P, const Vec& z) {
  const HybridSystem& sys = P.system();
  Workspace ws;
  const StrideEvaluation ev = P.evaluate(z, Derivatives::kNone, ws);
  ASSERT_FALSE(ev.simulation.events.empty());
  Vec f(sys.num_states()), hx(sys.num_states()), hp(sys.num_p());
  Vec sx(sys.num_states()), sp(sys.num_p());
  int checked = 0;
  for (const EventRecord& e : ev.simulation.events) {
    const Phase& ph = sys.phase(e.from_phase);
    ph.vector_field(e.x, e.p, f);
    for (int gi : ph.guards()) {
      const Guard& g = sys.guard(gi);
      SCOPED_TRACE(g.name() + " in " + ph.name());
      double h, hdot;
      g.value_and_rate(e.x, e.p, f, h, hdot, sx, sp);
      g.gradient(e.x, e.p, hx, hp);
      EXPECT_EQ(h, g.value(e.x, e.p));
      // The same chain-rule products summed in another order: rounding of a few eps
      // times sum |dh/dx_i f_i|.
      const double scale = (hx.cwiseAbs().array() * f.cwiseAbs().array()).sum();
      EXPECT_NEAR(hdot, hx.dot(f), 1e-13 * scale);
      ++checked;
    }
  }
  EXPECT_GT(checked, 0);
}

TEST(AutodiffGuards, PronkingRatesAreTheGradientsAlongTheFlow) {
  auto s = std::make_shared<Pronking>();
  auto policy =
      std::make_shared<PronkPitchControl>(*s, PronkingParameters(), PronkControlGains(), true);
  const ReturnMap P(s, policy, s->apex_section());
  expect_rates_match_gradients(P, vec({0.2864, -0.0012, 0.7003, 0.0325, 0.1492, 0.1956}));
}

TEST(AutodiffGuards, MinitaurRatesAreTheGradientsAlongTheFlow) {
  auto m = std::make_shared<Minitaur>();
  auto policy =
      std::make_shared<VirtualPivot>(*m, vec({2300, 2300, 0.0, 0.0, 0.2, 1.8294}), true, false);
  const ReturnMap P(m, policy, m->posterior_liftoff_section());
  expect_rates_match_gradients(P, vec({3.1784, 0.1305, 0.0288, -16.6392, 12.4912, -6.7321}));
}

}  // namespace
}  // namespace stridemap_test
