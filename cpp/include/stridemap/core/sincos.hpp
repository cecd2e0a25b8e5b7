#pragma once
/// @file
/// sin and cos of one angle in one call, inline, for the models' hot loops (a
/// stride evaluates the pitch's sine and cosine a few thousand times).
///
/// Method: x = n pi/2 + r with |r| <= pi/4 by a two-constant Cody-Waite
/// reduction, then the minimax polynomials of fdlibm's kernels __kernel_sin and
/// __kernel_cos (Sun Microsystems' freely distributable libm, also the kernels
/// of FreeBSD's and musl's libm) on r, and the quadrant's signs and swap. The
/// error is at most 2 ulp for |x| <= kSinCosReduceMax (checked against std::sin
/// and std::cos by the tests); beyond it the function calls std::sin/std::cos.
#include <cmath>

namespace stridemap {

/// Largest |x| handled by the inline reduction.
constexpr double kSinCosReduceMax = 1.0e5;

namespace detail {
// pi/2 = kPio2Hi + kPio2Lo: kPio2Hi holds the first 33 bits, so n * kPio2Hi is
// exact for |n| < 2^20 (fdlibm's pio2_1 and pio2_1t).
constexpr double kTwoOverPi = 6.36619772367581382433e-01;
constexpr double kPio2Hi = 1.57079632673412561417e+00;
constexpr double kPio2Lo = 6.07710050650619224932e-11;
// fdlibm __kernel_sin: sin(r) = r + r^3 (S1 + r^2 (S2 + ... + r^2 S6)) on |r| <= pi/4.
constexpr double kS1 = -1.66666666666666324348e-01, kS2 = 8.33333333332248946124e-03,
                 kS3 = -1.98412698298579493134e-04, kS4 = 2.75573137070700676789e-06,
                 kS5 = -2.50507602534068634195e-08, kS6 = 1.58969099521155010221e-10;
// fdlibm __kernel_cos: cos(r) = 1 - r^2/2 + r^4 (C1 + r^2 (C2 + ... + r^2 C6)).
constexpr double kC1 = 4.16666666666666019037e-02, kC2 = -1.38888888888741095749e-03,
                 kC3 = 2.48015872894767294178e-05, kC4 = -2.75573143513906633035e-07,
                 kC5 = 2.08757232129817482790e-09, kC6 = -1.13596475577881948265e-11;
}  // namespace detail

/// s = sin(x), c = cos(x).
inline void sincos(double x, double& s, double& c) {
  using namespace detail;
  if (!(std::abs(x) <= kSinCosReduceMax)) {  // also NaN and infinities
    s = std::sin(x);
    c = std::cos(x);
    return;
  }
  // n = round(x 2/pi) by the 1.5 * 2^52 shift (exact for |x 2/pi| < 2^51).
  const double shift = 6755399441055744.0;
  const double fn = (x * kTwoOverPi + shift) - shift;
  const double r = (x - fn * kPio2Hi) - fn * kPio2Lo;
  const double z = r * r;
  const double sr = r + r * z * (kS1 + z * (kS2 + z * (kS3 + z * (kS4 + z * (kS5 + z * kS6)))));
  // cos(r) = w + ((1 - w) - z/2 + z^2 P(z)) with w = 1 - z/2, as fdlibm keeps it accurate.
  const double hz = 0.5 * z, w = 1.0 - hz;
  const double cr = w + (((1.0 - w) - hz) +
                         z * z * (kC1 + z * (kC2 + z * (kC3 + z * (kC4 + z * (kC5 + z * kC6))))));
  switch (static_cast<long>(fn) & 3) {
    case 0: s = sr; c = cr; break;
    case 1: s = cr; c = -sr; break;
    case 2: s = -sr; c = -cr; break;
    default: s = -cr; c = sr; break;
  }
}

}  // namespace stridemap
