// The interval enclosures of the generated closed-form flights' curvature bounds
// (python/stridemap/symbolic/interval.hpp): every value an expression takes on an
// interval lies in its enclosure, checked on dense samples of random intervals, and
// the enclosures of the monotone pieces are exact at their endpoints.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>

#include "interval.hpp"

namespace {

using stridemap::symbolic::icos;
using stridemap::symbolic::interval_bound;
using stridemap::symbolic::ipow;
using stridemap::symbolic::isin;
using stridemap::symbolic::Iv;

/// Samples f on 2001 points of [lo, hi] (ends included) and checks each value against
/// the enclosure F([lo, hi]), with a rounding allowance of 4 ulp of the magnitude.
void expect_encloses(const std::function<double(double)>& f, const std::function<Iv(const Iv&)>& F, double lo,
                     double hi) {
  const Iv e = F(Iv(lo, hi));
  ASSERT_LE(e.lo, e.hi) << "[" << lo << ", " << hi << "]";
  for (int k = 0; k <= 2000; ++k) {
    const double t = std::min(hi, lo + (hi - lo) * k / 2000.0);   // in [lo, hi] despite rounding
    const double v = f(t), slack = 4 * 2.2e-16 * std::max(1.0, std::abs(v));
    EXPECT_GE(v, e.lo - slack) << "t = " << t << " in [" << lo << ", " << hi << "]";
    EXPECT_LE(v, e.hi + slack) << "t = " << t << " in [" << lo << ", " << hi << "]";
  }
}

TEST(Interval, SinAndCosEncloseTheirRangeAndReachTheExtremaTheyContain) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> centre(-20.0, 20.0), width(0.0, 8.0);
  for (int i = 0; i < 300; ++i) {
    const double a = centre(rng), b = a + width(rng);
    expect_encloses([](double t) { return std::sin(t); }, isin, a, b);
    expect_encloses([](double t) { return std::cos(t); }, icos, a, b);
  }
  // exact: no extremum inside [0.1, 1.2] (sin increasing), a maximum inside [1, 2]
  const Iv s = isin(Iv(0.1, 1.2));
  EXPECT_DOUBLE_EQ(s.lo, std::sin(0.1));
  EXPECT_DOUBLE_EQ(s.hi, std::sin(1.2));
  EXPECT_EQ(isin(Iv(1.0, 2.0)).hi, 1.0);
  EXPECT_EQ(isin(Iv(-2.0, -1.0)).lo, -1.0);
  EXPECT_EQ(icos(Iv(-0.5, 0.5)).hi, 1.0);
  EXPECT_EQ(icos(Iv(3.0, 3.3)).lo, -1.0);
  // wider than a period: [-1, 1]
  const Iv w = isin(Iv(0.0, 7.0));
  EXPECT_EQ(w.lo, -1.0);
  EXPECT_EQ(w.hi, 1.0);
}

TEST(Interval, PowersAndProductsEncloseTheirRange) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> centre(-3.0, 3.0), width(0.0, 4.0);
  for (int i = 0; i < 300; ++i) {
    const double a = centre(rng), b = a + width(rng);
    for (int n = 1; n <= 5; ++n)
      expect_encloses([n](double t) { return std::pow(t, n); }, [n](const Iv& x) { return ipow(x, n); }, a, b);
    // a product of two functions of the same variable: x sin(x) - 2 x^2 + 3
    expect_encloses([](double t) { return t * std::sin(t) - 2.0 * t * t + 3.0; },
                    [](const Iv& x) { return x * isin(x) + Iv(-2.0) * ipow(x, 2) + Iv(3.0); }, a, b);
    expect_encloses([](double t) { return -(1.0 - t); }, [](const Iv& x) { return -(Iv(1.0) - x); }, a, b);
  }
  // even powers of an interval holding 0 start at 0; odd powers are monotone
  EXPECT_EQ(ipow(Iv(-2.0, 1.0), 2).lo, 0.0);
  EXPECT_EQ(ipow(Iv(-2.0, 1.0), 2).hi, 4.0);
  EXPECT_EQ(ipow(Iv(-2.0, 1.0), 3).lo, -8.0);
  EXPECT_EQ(ipow(Iv(-3.0, -2.0), 2).lo, 4.0);
}

TEST(Interval, TheBoundIsTheLargestMagnitudePaddedAndInfiniteWhenNotFinite) {
  EXPECT_DOUBLE_EQ(interval_bound(Iv(-9.81, 2.0)), 9.81 * (1.0 + 1e-12) + 1e-300);
  EXPECT_GT(interval_bound(Iv(0.0)), 0.0);
  EXPECT_TRUE(std::isinf(interval_bound(Iv(0.0, std::numeric_limits<double>::infinity()))));
  EXPECT_TRUE(std::isinf(interval_bound(Iv(std::nan(""), 1.0))));
}

}  // namespace
