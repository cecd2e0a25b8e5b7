#pragma once
/// @file
/// Interval arithmetic for the curvature bounds of the generated closed-form flights
/// (stridemap.symbolic): the second time derivative of a guard along a flow of constant
/// accelerations, evaluated over the time interval [0, t_max], encloses every value it
/// takes there. Only the operations the generator lets through are defined: sums,
/// products, positive integer powers, sin and cos of intervals (every one finite on a
/// finite interval); the time-free parts of an expression are evaluated as points.
///
/// Rounding: the endpoints are computed in round-to-nearest, so an enclosure may miss the
/// true range by a few ulp of its magnitude; the bound the phase returns is padded by a
/// relative 1e-12 (interval_bound()).
#include <algorithm>
#include <cmath>
#include <limits>

namespace stridemap::symbolic {

/// The closed interval [lo, hi].
struct Iv {
  double lo, hi;
  Iv(double v) : lo(v), hi(v) {}  // NOLINT(google-explicit-constructor): points mix with intervals
  Iv(double a, double b) : lo(a), hi(b) {}
};

inline Iv operator+(const Iv& a, const Iv& b) { return {a.lo + b.lo, a.hi + b.hi}; }
inline Iv operator-(const Iv& a) { return {-a.hi, -a.lo}; }
inline Iv operator-(const Iv& a, const Iv& b) { return {a.lo - b.hi, a.hi - b.lo}; }

/// A product of endpoints, with 0 * inf taken as 0 (the endpoints are finite here, but a
/// NaN must never hide a bound).
inline double iv_mul(double a, double b) { return (a == 0.0 || b == 0.0) ? 0.0 : a * b; }

inline Iv operator*(const Iv& a, const Iv& b) {
  const double p1 = iv_mul(a.lo, b.lo), p2 = iv_mul(a.lo, b.hi), p3 = iv_mul(a.hi, b.lo),
               p4 = iv_mul(a.hi, b.hi);
  return {std::min(std::min(p1, p2), std::min(p3, p4)), std::max(std::max(p1, p2), std::max(p3, p4))};
}

/// a^n for an integer n >= 1.
inline Iv ipow(const Iv& a, int n) {
  const double l = std::pow(a.lo, n), h = std::pow(a.hi, n);
  if (n % 2 == 1) return {l, h};
  if (a.lo >= 0.0) return {l, h};
  if (a.hi <= 0.0) return {h, l};
  return {0.0, std::max(l, h)};
}

/// sin over [lo, hi]: the endpoint values, widened to +-1 where the interval holds a
/// maximum pi/2 + 2 k pi or a minimum -pi/2 + 2 k pi.
inline Iv isin(const Iv& a) {
  constexpr double kTwoPi = 6.283185307179586, kHalfPi = 1.5707963267948966;
  if (!(a.hi - a.lo < kTwoPi)) return {-1.0, 1.0};
  const double s1 = std::sin(a.lo), s2 = std::sin(a.hi);
  double lo = std::min(s1, s2), hi = std::max(s1, s2);
  if (kHalfPi + kTwoPi * std::ceil((a.lo - kHalfPi) / kTwoPi) <= a.hi) hi = 1.0;
  if (-kHalfPi + kTwoPi * std::ceil((a.lo + kHalfPi) / kTwoPi) <= a.hi) lo = -1.0;
  return {lo, hi};
}

/// cos over [lo, hi]: the endpoint values, widened to +-1 where the interval holds a
/// maximum 2 k pi or a minimum pi + 2 k pi (computed from cos itself: a shifted argument
/// would lose the argument's rounding, ulps of |x|).
inline Iv icos(const Iv& a) {
  constexpr double kTwoPi = 6.283185307179586, kPi = 3.141592653589793;
  if (!(a.hi - a.lo < kTwoPi)) return {-1.0, 1.0};
  const double c1 = std::cos(a.lo), c2 = std::cos(a.hi);
  double lo = std::min(c1, c2), hi = std::max(c1, c2);
  if (kTwoPi * std::ceil(a.lo / kTwoPi) <= a.hi) hi = 1.0;
  if (kPi + kTwoPi * std::ceil((a.lo - kPi) / kTwoPi) <= a.hi) lo = -1.0;
  return {lo, hi};
}

/// max |v| over the interval, padded by a relative 1e-12 for the endpoints' rounding;
/// +inf when the enclosure is not finite.
inline double interval_bound(const Iv& a) {
  const double m = std::max(std::abs(a.lo), std::abs(a.hi));
  if (!std::isfinite(m)) return std::numeric_limits<double>::infinity();
  return m * (1.0 + 1e-12) + 1e-300;
}

}  // namespace stridemap::symbolic
