#pragma once
/// @file
/// The equations of the pronking model (seed 000, Cherouvim & Papadopoulos),
/// written once as templates over the scalar type so that the model and the
/// pitch controller evaluate them in double and differentiate them exactly by
/// forward-mode automatic differentiation (core/autodiff.hpp). Vectors are passed
/// as views (CRefT, RefT: CRef and VRef for double), so that neither path copies
/// its arguments. The conventions (state and parameter layout, signs) are those of
/// models/pronking.hpp.
#include <cmath>

#include "stridemap/core/autodiff.hpp"
#include "stridemap/core/sincos.hpp"
#include "stridemap/core/types.hpp"
#include "stridemap/models/leg_length.hpp"

namespace stridemap::pronking {

using ad::CRefT;
using ad::RefT;
using ad::value_of;

// Index layout (see models/pronking.hpp).
constexpr int kNx = 8;
constexpr int kBodyMass = 0, kBodyInertia = 1, kHalfHipSpacing = 2, kLegLength = 3,
              kStiffness = 4, kDamping = 5, kLegMass = 6, kLegInertia = 7, kLegCom = 8,
              kGravity = 9, kPositioningTime = 10;
constexpr int kNumPhysical = 11;
constexpr int kGammaB = 11, kGammaF = 12, kTauB = 13, kTauF = 14, kToeB = 15, kToeF = 16,
              kHadB = 17, kHadF = 18, kSwingAngleB = 19, kSwingAngleF = 20, kSwingRateB = 21,
              kSwingRateF = 22;
constexpr int kNp = 23;
static_assert(kNp <= ad::kMaxEntries && kNx + kNp <= ad::kMaxDirections,
              "the pronking (x, p) must fit the fixed AD storage");

/// Slots of one leg: sign s (-1 back, +1 front: hip at C + s d (cos theta, sin theta)),
/// its clock state, and its internal slots.
struct LegIndex {
  int s, clock, gamma_td, tau, toe, had, swing_angle, swing_rate;
};
inline LegIndex leg_index(int leg) {
  return leg == 0 ? LegIndex{-1, 6, kGammaB, kTauB, kToeB, kHadB, kSwingAngleB, kSwingRateB}
                  : LegIndex{+1, 7, kGammaF, kTauF, kToeF, kHadF, kSwingAngleF, kSwingRateF};
}

/// s = sin(a), c = cos(a): the AD types' own sin and cos, and in double one
/// inline call of core/sincos.hpp (the hot path of a stride).
template <class T>
void sin_cos(const T& a, T& s, T& c) {
  using std::cos;
  using std::sin;
  s = sin(a);
  c = cos(a);
}
inline void sin_cos(const double& a, double& s, double& c) { stridemap::sincos(a, s, c); }
/// In AD: one sincos of the value for both (sin and cos of an AutoDiffScalar each
/// evaluate the sine and the cosine of its value).
template <class D>
void sin_cos(const Eigen::AutoDiffScalar<D>& a, Eigen::AutoDiffScalar<D>& s, Eigen::AutoDiffScalar<D>& c) {
  double sv, cv;
  stridemap::sincos(a.value(), sv, cv);
  s = Eigen::AutoDiffScalar<D>(sv, cv * a.derivatives());
  c = Eigen::AutoDiffScalar<D>(cv, -sv * a.derivatives());
}

/// The prescribed leg trajectory in the air, a polynomial of degree 9 in the
/// leg's clock s: with u = s / T (T the positioning time) and the leg starting at
/// angle g0 with rate w0,
///   gamma(s) = g1 + (g0 - g1) h0(u) + w0 T h1(u),   0 <= u <= 1,
///   h0 = 1 - (126u^5 - 420u^6 + 540u^7 - 315u^8 + 70u^9),
///   h1 = u (1 - u)^5 (1 + 5u + 15u^2 + 35u^3) = u - 70u^5 + 224u^6 - 280u^7 + 160u^8 - 35u^9,
/// and gamma = g1 (the commanded touchdown angle) for u >= 1. The derivatives 1-4
/// of h0 and h1 vanish at u = 1 and 2-4 at u = 0 (h1'(0) = 1): the leg continues
/// its liftoff angle and rate, arrives at rest, and the trajectory is C^4, so the
/// flight vector field (which contains gammadd) is C^2 across the end of the
/// positioning (a quintic would leave a kink in it that the integrators' steps and
/// their dense output straddle).
template <class T>
void swing(const T& s, const T& g0, const T& w0, const T& g1, const T& Tp, T& g, T& gd, T& gdd) {
  if (!(value_of(s) < value_of(Tp))) {
    g = g1;
    gd = T(0.0) * s;
    gdd = T(0.0) * s;
    return;
  }
  const T u = s / Tp;
  const T u2 = u * u, u3 = u2 * u, u4 = u3 * u, u5 = u4 * u, u6 = u5 * u, u7 = u6 * u,
          u8 = u7 * u, u9 = u8 * u;
  const T h0 = 1.0 - (126.0 * u5 - 420.0 * u6 + 540.0 * u7 - 315.0 * u8 + 70.0 * u9);
  const T h0d = -(630.0 * u4 - 2520.0 * u5 + 3780.0 * u6 - 2520.0 * u7 + 630.0 * u8);
  const T h0dd = -(2520.0 * u3 - 12600.0 * u4 + 22680.0 * u5 - 17640.0 * u6 + 5040.0 * u7);
  const T h1 = u - 70.0 * u5 + 224.0 * u6 - 280.0 * u7 + 160.0 * u8 - 35.0 * u9;
  const T h1d = 1.0 - 350.0 * u4 + 1344.0 * u5 - 1960.0 * u6 + 1280.0 * u7 - 315.0 * u8;
  const T h1dd = -1400.0 * u3 + 6720.0 * u4 - 11760.0 * u5 + 8960.0 * u6 - 2520.0 * u7;
  g = g1 + (g0 - g1) * h0 + w0 * Tp * h1;
  gd = (g0 - g1) * h0d / Tp + w0 * h1d;
  gdd = (g0 - g1) * h0dd / (Tp * Tp) + w0 * h1dd / Tp;
}

/// Angle of leg @p leg in the air (its prescribed trajectory) with its rates.
template <class T>
void air_leg(int leg, const CRefT<T>& x, const CRefT<T>& p, T& g, T& gd, T& gdd) {
  const LegIndex li = leg_index(leg);
  swing<T>(x[li.clock], p[li.swing_angle], p[li.swing_rate], p[li.gamma_td],
           p[kPositioningTime], g, gd, gdd);
}

template <class T>
T cross(const T& ax, const T& ay, const T& bx, const T& by) {
  return ax * by - ay * bx;
}

/// Kinematics of the body and the two legs in the air, relative to the body
/// CoM C: rho_i = s_i d e + l1 u_i (leg CoM), with e = (cos theta, sin theta),
/// u_i = (sin gamma_i, -cos gamma_i); rho_i' = A_i thetad + l1 u_i' gammad_i and
/// rho_i'' = A_i thetadd + B_i with A_i = s_i d e', e' = (-sin, cos),
/// B_i = -s_i d e thetad^2 + l1 (u_i' gammadd_i - u_i gammad_i^2).
/// The system CoM is C + c_rel with c_rel = (m_l / m)(rho_b + rho_f) (the hip
/// terms cancel), m = m_b + 2 m_l.
template <class T>
struct AirKinematics {
  T g[2], gd[2], gdd[2];
  T rx[2], ry[2], rdx[2], rdy[2], Ax[2], Ay[2], Bx[2], By[2];
  T cx, cy, cdx, cdy, cddx, cddy, m;
};

template <class T>
AirKinematics<T> air_kinematics(const CRefT<T>& x, const CRefT<T>& p) {
  AirKinematics<T> k;
  const T d = p[kHalfHipSpacing], l1 = p[kLegCom], ml = p[kLegMass];
  const T thd = x[5];
  T sn, c;
  sin_cos(T(x[2]), sn, c);
  k.m = p[kBodyMass] + 2.0 * ml;
  for (int i = 0; i < 2; ++i) {
    const double s = leg_index(i).s;
    air_leg<T>(i, x, p, k.g[i], k.gd[i], k.gdd[i]);
    T sg, cg;
    sin_cos(k.g[i], sg, cg);
    const T ux = sg, uy = -cg, upx = -uy, upy = ux;
    k.rx[i] = s * d * c + l1 * ux;
    k.ry[i] = s * d * sn + l1 * uy;
    k.Ax[i] = -s * d * sn;
    k.Ay[i] = s * d * c;
    k.rdx[i] = k.Ax[i] * thd + l1 * upx * k.gd[i];
    k.rdy[i] = k.Ay[i] * thd + l1 * upy * k.gd[i];
    k.Bx[i] = -s * d * c * thd * thd + l1 * (upx * k.gdd[i] - ux * k.gd[i] * k.gd[i]);
    k.By[i] = -s * d * sn * thd * thd + l1 * (upy * k.gdd[i] - uy * k.gd[i] * k.gd[i]);
  }
  const T w = ml / k.m;
  k.cx = w * (k.rx[0] + k.rx[1]);
  k.cy = w * (k.ry[0] + k.ry[1]);
  k.cdx = w * (k.rdx[0] + k.rdx[1]);
  k.cdy = w * (k.rdy[0] + k.rdy[1]);
  k.cddx = w * (k.Bx[0] + k.Bx[1]);
  k.cddy = w * (k.By[0] + k.By[1]);
  return k;
}

/// Angular momentum of body plus legs about the system CoM (seed eq. 4),
/// H = I_b thetad + I_l (gammad_b + gammad_f) + m_l sum_i rho_i x rho_i' - m c_rel x c_rel'.
/// Expanding it gives H = D1 gammad_b + D2 gammad_f + D3 thetad (see pronk_D).
template <class T>
T angular_momentum(const CRefT<T>& x, const CRefT<T>& p) {
  const AirKinematics<T> k = air_kinematics<T>(x, p);
  const T ml = p[kLegMass];
  T H = p[kBodyInertia] * x[5] + p[kLegInertia] * (k.gd[0] + k.gd[1]);
  for (int i = 0; i < 2; ++i) H += ml * cross(k.rx[i], k.ry[i], k.rdx[i], k.rdy[i]);
  return H - k.m * cross(k.cx, k.cy, k.cdx, k.cdy);
}

/// The coefficients of eq. (4), H = D1 gammad_b + D2 gammad_f + D3 thetad, as
/// derived from the definition of H (m = m_b + 2 m_l):
///   D1 = I_l + l1^2 m_l (m - m_l)/m - l1^2 m_l^2 cos(g_b - g_f)/m - d l1 m_l sin(g_b - theta),
///   D2 = I_l + l1^2 m_l (m - m_l)/m - l1^2 m_l^2 cos(g_b - g_f)/m + d l1 m_l sin(g_f - theta),
///   D3 = I_b + 2 d^2 m_l - d l1 m_l sin(g_b - theta) + d l1 m_l sin(g_f - theta).
/// D1 and D3 equal the seed's (5); the seed's D2 (= D1 + (l1^2 m_l^2 m cos + d l1 m^2 m_l
/// sin(g_f - theta))/m^2) is garbled: D2 is D1 with the legs exchanged (back -> front,
/// s = -1 -> +1), which is what the expansion gives.
template <class T>
void pronk_D(const T& theta, const T& gb, const T& gf, const T& Ib, const T& d, const T& ml,
             const T& Il, const T& l1, const T& m, T& D1, T& D2, T& D3) {
  const T common = Il + l1 * l1 * ml * (m - ml) / m - l1 * l1 * ml * ml * cos(gb - gf) / m;
  D1 = common - d * l1 * ml * sin(gb - theta);
  D2 = common + d * l1 * ml * sin(gf - theta);
  D3 = Ib + 2.0 * d * d * ml - d * l1 * ml * sin(gb - theta) + d * l1 * ml * sin(gf - theta);
}

/// Flight (seed eqs 4-5): the system CoM is ballistic, C'' + c_rel'' = (0, -g), and
/// the angular momentum about it is conserved, dH/dt = 0, with the legs on their
/// prescribed trajectories. Since A_b + A_f = 0, c_rel'' = (m_l/m)(B_b + B_f) does
/// not contain thetadd, and dH/dt = 0 gives
///   thetadd = -(I_l sum gammadd_i + m_l sum rho_i x B_i - m c_rel x c_rel'') / D3,
///   D3 = I_b + m_l sum rho_i x A_i.
/// Both leg clocks run: clockd = 1.
template <class T>
void flight_rhs(const CRefT<T>& x, const CRefT<T>& p, RefT<T> f) {
  const AirKinematics<T> k = air_kinematics<T>(x, p);
  const T ml = p[kLegMass];
  T num = p[kLegInertia] * (k.gdd[0] + k.gdd[1]) - k.m * cross(k.cx, k.cy, k.cddx, k.cddy);
  T den = p[kBodyInertia];
  for (int i = 0; i < 2; ++i) {
    num += ml * cross(k.rx[i], k.ry[i], k.Bx[i], k.By[i]);
    den += ml * cross(k.rx[i], k.ry[i], k.Ax[i], k.Ay[i]);
  }
  f << x[3], x[4], x[5], -k.cddx, -p[kGravity] - k.cddy, -num / den, T(1.0) + 0.0 * x[0],
      T(1.0) + 0.0 * x[0];
}

/// Length l, rate ld, unit vector u = (H - T)/l and hip velocity of a stance leg
/// (toe at (toe, 0)).
template <class T>
struct StanceLeg {
  T rx, ry, l, ld, ux, uy;
};
template <class T>
StanceLeg<T> stance_leg(int leg, const CRefT<T>& x, const CRefT<T>& p) {
  const LegIndex li = leg_index(leg);
  const T d = p[kHalfHipSpacing];
  T sn, c;
  sin_cos(T(x[2]), sn, c);
  StanceLeg<T> o;
  o.rx = li.s * d * c;
  o.ry = li.s * d * sn;
  const T dx = x[0] + o.rx - p[li.toe], dy = x[1] + o.ry;
  o.l = sqrt(dx * dx + dy * dy);
  o.ux = dx / o.l;
  o.uy = dy / o.l;
  const T hvx = x[3] - li.s * d * sn * x[5], hvy = x[4] + li.s * d * c * x[5];
  o.ld = o.ux * hvx + o.uy * hvy;
  return o;
}

/// Throws StrideError kFell ("leg length reached zero", with the state) unless the
/// stance leg's length exceeds 1e-9 of the rest length.
template <class T>
void require_stance_leg(const StanceLeg<T>& s, const CRefT<T>& x, const CRefT<T>& p) {
  const double floor = 1e-9 * value_of(p[kLegLength]);
  if (value_of(s.l) > floor) return;
  Vec xv(x.size());
  for (Eigen::Index i = 0; i < x.size(); ++i) xv[i] = value_of(x[i]);
  require_leg_length(value_of(s.l), floor, "leg length", xv.data(), static_cast<int>(xv.size()));
}

/// Axial force of a stance leg, k (L - l) - b ld (positive when pushing).
template <class T>
T axial_force(const StanceLeg<T>& s, const CRefT<T>& p) {
  return p[kStiffness] * (p[kLegLength] - s.l) - p[kDamping] * s.ld;
}

/// Stance with massless legs (seed eqs 1-3). Leg i on the ground pushes the body
/// at its hip with F_i = (k (L - l_i) - b ld_i) u_i + (tau_i / l_i) n_i,
/// n = (-u_y, u_x), and the body receives the reaction torque -tau_i:
///   M_x xdd = sum F_x,  M_y ydd = sum F_y - m g,  I_b thetadd = sum (r_i x F_i - tau_i),
/// which is (1)-(3) term by term. The seed writes (2) with the body mass m_b on
/// the left and the total mass m = m_b + 2 m_l in the weight: @p seed_mass_form
/// keeps that form (M_x = M_y = m_b); otherwise the legs' mass is lumped into the
/// body (M_x = M_y = m), which is consistent with massless stance legs. A stance
/// leg of zero length throws (require_stance_leg).
template <class T>
void stance_rhs(const CRefT<T>& x, const CRefT<T>& p, bool on_b, bool on_f, bool seed_mass_form,
                RefT<T> f) {
  const bool on[2] = {on_b, on_f};
  T Fx = 0.0 * x[0], Fy = 0.0 * x[0], M = 0.0 * x[0];
  for (int i = 0; i < 2; ++i) {
    if (!on[i]) continue;
    const StanceLeg<T> s = stance_leg<T>(i, x, p);
    require_stance_leg<T>(s, x, p);
    const T tau = p[leg_index(i).tau];
    const T fa = axial_force<T>(s, p);
    const T fx = fa * s.ux - tau / s.l * s.uy, fy = fa * s.uy + tau / s.l * s.ux;
    Fx += fx;
    Fy += fy;
    M += cross(s.rx, s.ry, fx, fy) - tau;
  }
  const T m = p[kBodyMass] + 2.0 * p[kLegMass];
  const T Mt = seed_mass_form ? T(p[kBodyMass]) : m;
  f << x[3], x[4], x[5], Fx / Mt, (Fy - m * p[kGravity]) / Mt, M / p[kBodyInertia],
      T(1.0) + 0.0 * x[0], T(1.0) + 0.0 * x[0];
}

/// Angle from the vertical (toe ahead positive) of a stance leg and its rate:
/// gamma = atan2(toe - H_x, H_y) (exact-T arguments: the fixed-storage AD atan2).
template <class T>
void stance_leg_angle(int leg, const CRefT<T>& x, const CRefT<T>& p, T& g, T& gd) {
  const LegIndex li = leg_index(leg);
  const T d = p[kHalfHipSpacing];
  T sn, c;
  sin_cos(T(x[2]), sn, c);
  const T a = p[li.toe] - x[0] - li.s * d * c, b = x[1] + li.s * d * sn;
  const T ad = -(x[3] - li.s * d * sn * x[5]), bd = x[4] + li.s * d * c * x[5];
  g = atan2(a, b);
  gd = (b * ad - a * bd) / (a * a + b * b);
}

}  // namespace stridemap::pronking
