#include "stridemap/control/pronk_pitch_control.hpp"

#include <array>
#include <cmath>

#include "stridemap/models/pronking_terms.hpp"

namespace stridemap {

namespace {

using namespace pronking;
using ad::AD;
using C = PronkPitchControl;
static_assert(kNx + kNp + C::kNumTheta <= ad::kMaxDirections,
              "the controller's Jacobian seeds (x, p, theta) in the fixed AD storage");

template <class T>
T zero_like(const T& v) {
  return 0.0 * v;
}

/// sqrt(max(v, 0)), with a zero derivative where v <= 0.
template <class T>
T sqrt_pos(const T& v) {
  return value_of(v) > 0.0 ? T(sqrt(v)) : zero_like(v);
}

/// a0, a1 of (17) (see pitch_coefficients in the header).
template <class T>
void pitch_t(const T& th0, const T& thd0, const T& tau_sum, const T& xd, const T& gsum,
             const T& Tst, const T& I, const T& d, const T& k, const T& b, const T& L, T& a0,
             T& a1) {
  const T alpha = b * d * d / I, kap = 2.0 * d * d * k, c = 2.0 * d * d * b;
  const T w = sqrt(kap / I - alpha * alpha);  // (16)
  const T E = exp(-alpha * Tst), cw = cos(w * Tst), sw = sin(w * Tst);
  // thetad(T) of the free response with e(0) = e0, ed(0) = ed0.
  auto free_rate = [&](const T& e0, const T& ed0) {
    return E * (ed0 * cw - (alpha * ed0 + kap / I * e0) * sw / w);
  };
  a0 = free_rate(th0 + tau_sum / kap, thd0);
  const T Om = xd / L, phi0 = 0.5 * gsum, F = 2.0 * k * L * d;
  const T Dk = kap - I * Om * Om, N = Dk * Dk + c * c * Om * Om;
  const T Pc = F * c * Om / N, Qc = F * Dk / N;
  const T phiT = phi0 - Om * Tst;
  const T thp0 = Pc * cos(phi0) + Qc * sin(phi0);
  const T thpd0 = Om * (Pc * sin(phi0) - Qc * cos(phi0));
  const T thpdT = Om * (Pc * sin(phiT) - Qc * cos(phiT));
  a1 = thpdT + free_rate(-thp0, -thpd0);
}

/// The controller's view q of the parameter vector, made in place from a copy of
/// the plant's p: the physical entries are replaced by the controller's model
/// (theta[0..9]); the positioning time and the internal slots (leg trajectories,
/// toes) are measured, so they stay.
template <class T>
void use_controller_model(RefT<T> q, const CRefT<T>& th) {
  for (int i = 0; i <= C::kGravity; ++i) q[i] = th[i];
}

template <class T>
T stance_time(const CRefT<T>& th) {
  return M_PI * sqrt(th[C::kBodyMass] / (2.0 * th[C::kStiffness]));
}

/// Predicted double-stance duration: the vertical dynamics (13) on two vertical legs,
/// M ydd = -2 b yd - 2 k (y - L) - m g (M = m_b in the seed's form, else m), from the
/// touchdown height L cos(gamma_bar) at the speed -v_td, until the axial force
/// k (L - y) - b yd vanishes (the liftoff condition of the model). With u = y - y_eq,
/// y_eq = L - m g / (2k), u is a damped oscillation; the liftoff time is found by
/// Newton's method from the undamped estimate (pi + 2 asin(delta / A)) / omega, delta =
/// m g / (2k), A = sqrt(delta^2 + (v / omega)^2), which is longer than pi / omega: gravity
/// lengthens the stance (the seed's (27) ignores it, see its section V).
template <class T>
T stance_duration(const T& v_td, const T& gbar, const CRefT<T>& th, bool seed_mass_form) {
  const T k = th[C::kStiffness], b = th[C::kDamping], L = th[C::kLegLength];
  const T m = th[C::kBodyMass] + 2.0 * th[C::kLegMass], g = th[C::kGravity];
  const T M = seed_mass_form ? T(th[C::kBodyMass]) : m;
  const T w0 = sqrt(2.0 * k / M), zw = b / M, wd = sqrt(w0 * w0 - zw * zw);
  const T delta = m * g / (2.0 * k);
  const T u0 = L * cos(gbar) - L + delta, ud0 = -v_td;
  const T A = sqrt(delta * delta + (v_td / w0) * (v_td / w0));
  T t = (M_PI + 2.0 * asin(delta / A)) / w0;
  const T c1 = u0, c2 = (ud0 + zw * u0) / wd;
  for (int it = 0; it < 30; ++it) {
    // u = e^{-zw t}(c1 cos + c2 sin), F(t) = m g / 2 - k u - b ud, F' = -k ud - b udd.
    const T E = exp(-zw * t), cs = cos(wd * t), sn = sin(wd * t);
    const T u = E * (c1 * cs + c2 * sn);
    const T ud = E * ((-zw * c1 + wd * c2) * cs + (-zw * c2 - wd * c1) * sn);
    const T udd = -2.0 * zw * ud - w0 * w0 * u;
    const T F = 0.5 * m * g - k * u - b * ud, Fd = -k * ud - b * udd;
    const T step = F / Fd;
    t = t - step;
    // Keep the iterate within (0.5, 2) x pi / omega (the liftoff lies there for any
    // touchdown speed); a Newton step that leaves it, or a non-finite one, falls back
    // to the undamped estimate.
    if (!std::isfinite(value_of(t)) || value_of(t) < 0.5 * M_PI / value_of(w0) ||
        value_of(t) > 2.0 * M_PI / value_of(w0))
      return (M_PI + 2.0 * asin(delta / A)) / w0;
    if (std::abs(value_of(step)) < 1e-15) break;
  }
  return t;
}

/// The stance torque law (see the header) from the state (x) and the vertical
/// touchdown speed yd_td.
template <class T>
T torque_law(const CRefT<T>& x, const T& yd_td, const CRefT<T>& th) {
  const T m = th[C::kBodyMass] + 2.0 * th[C::kLegMass], g = th[C::kGravity];
  const T Tst = stance_time(th);
  const T E = 0.5 * m * (x[3] * x[3] + x[4] * x[4]) + 0.5 * th[C::kBodyInertia] * x[5] * x[5] +
              m * g * x[1];
  const T Ec = 0.5 * m * th[C::kForwardSpeed] * th[C::kForwardSpeed] + m * g * th[C::kApexHeight];
  const T loss = th[C::kDamping] * yd_td * yd_td * Tst;
  const T sweep = -sqrt(x[3] * x[3] + 0.01) * Tst / th[C::kLegLength];
  return (th[C::kEnergyGain] * (Ec - E) + loss) / (2.0 * sweep);
}

/// The touchdown command at a liftoff into flight (see the header), from the state
/// x and the controller's view q of the parameters (use_controller_model).
template <class T>
void command_t(const CRefT<T>& x, const CRefT<T>& q, const CRefT<T>& th, bool pitch,
               bool seed_mass_form, T& gb, T& gf) {
  const T xd = x[3], y = x[1], yd = x[4], theta = x[2];
  const T L = th[C::kLegLength], g = th[C::kGravity];
  const T m = th[C::kBodyMass] + 2.0 * th[C::kLegMass];
  // Flight and stance predicted with the neutral angle of (27).
  T s0 = xd * stance_time(th) / (2.0 * L);
  if (value_of(s0) > 0.9) s0 = zero_like(s0) + 0.9;
  const T g0 = asin(s0);
  const T y_td = L * cos(g0);
  const T v_td = sqrt_pos<T>(yd * yd + 2.0 * g * (y - y_td));  // |yd| at touchdown
  const T Tfl = (yd + v_td) / g;
  const T Tsd = stance_duration<T>(v_td, g0, th, seed_mass_form);
  const T tau = torque_law<T>(x, -v_td, th);
  // gamma_bar: neutral point over the predicted stance, the thrust of the torques
  // balanced (their horizontal impulse -2 tau T_s / L against a weight impulse m g
  // (T_s + T_fl) tilted by the offset), speed feedback.
  T s1 = xd * Tsd / (2.0 * L);
  if (value_of(s1) > 0.9) s1 = zero_like(s1) + 0.9;
  const T gbar = asin(s1) - 2.0 * tau * Tsd / (L * m * g * (Tsd + Tfl)) +
                 th[C::kSpeedGain] * (xd - th[C::kForwardSpeed]);
  T gdif = zero_like(xd);
  if (pitch) {
    const T H = angular_momentum<T>(x, q);
    T D1, D2, D3;
    pronk_D<T>(theta, gbar, gbar, th[C::kBodyInertia], th[C::kHalfHipSpacing], th[C::kLegMass],
               th[C::kLegInertia], th[C::kLegCom], m, D1, D2, D3);
    T gb_now, gf_now, tmp1, tmp2;
    air_leg<T>(0, x, q, gb_now, tmp1, tmp2);
    air_leg<T>(1, x, q, gf_now, tmp1, tmp2);
    const T theta_td = theta + (H * Tfl - D1 * (gbar - gb_now) - D2 * (gbar - gf_now)) / D3;
    const T thetad_td = H / D3;
    T a0, a1;
    pitch_t<T>(theta_td, thetad_td, 2.0 * tau, xd, 2.0 * gbar, Tsd, th[C::kBodyInertia],
               th[C::kHalfHipSpacing], th[C::kStiffness], th[C::kDamping], L, a0, a1);
    const T glo = gbar - xd * Tsd / L;  // (11) at the end of the stance
    T E1, E2, E3;
    pronk_D<T>(theta_td, glo, glo, th[C::kBodyInertia], th[C::kHalfHipSpacing], th[C::kLegMass],
               th[C::kLegInertia], th[C::kLegCom], m, E1, E2, E3);
    const T gd_lo = -xd / L;                               // (21)
    const T thetad_des = -(E1 * gd_lo + E2 * gd_lo) / E3;  // (20)
    T s = (thetad_des - a0) / a1;                          // (18)
    const T smax = sin(0.5 * th[C::kMaxGammaDif]);
    if (value_of(s) > value_of(smax)) s = smax;
    if (value_of(s) < -value_of(smax)) s = -smax;
    // The seed's law, weighted, plus the feedback of the predicted touchdown pitch state.
    gdif = th[C::kSeedLawGain] * (2.0 * asin(s)) + th[C::kPitchGain] * theta_td +
           th[C::kPitchRateGain] * thetad_td;
    const T gmax = th[C::kMaxGammaDif];
    if (value_of(gdif) > value_of(gmax)) gdif = gmax;
    if (value_of(gdif) < -value_of(gmax)) gdif = -gmax;
  }
  gb = gbar + 0.5 * gdif;
  gf = gbar - 0.5 * gdif;
}

/// The two slots of p that the policy writes at an event of @p kind (see action()):
/// the touchdown angles (1) or the stance torques (2).
std::array<int, 2> written_slots(int kind) {
  return kind == 1 ? std::array<int, 2>{kGammaB, kGammaF} : std::array<int, 2>{kTauB, kTauF};
}

/// The policy as one template: the new values of the two written slots at an event
/// of @p kind 1 or 2, from the state x, the controller's view q of the parameters
/// and theta; every other slot of p+ = pi(event, x, p, theta) keeps its value.
template <class T>
void apply_t(int kind, const CRefT<T>& x, const CRefT<T>& q, const CRefT<T>& th, bool pitch,
             bool seed_mass_form, T& a, T& b) {
  if (kind == 1) {
    command_t<T>(x, q, th, pitch, seed_mass_form, a, b);
  } else {
    a = torque_law<T>(x, x[4], th);
    b = a;
  }
}

Vec theta_values(const PronkingParameters& c, const PronkControlGains& g) {
  Vec v(C::kNumTheta);
  v << c.body_mass, c.body_inertia, c.half_hip_spacing, c.leg_length, c.stiffness, c.damping,
      c.leg_mass, c.leg_inertia, c.leg_com, c.gravity, g.speed_gain, g.energy_gain,
      g.forward_speed, g.apex_height, g.max_gamma_dif, g.seed_law_gain, g.pitch_gain,
      g.pitch_rate_gain;
  return v;
}

}  // namespace

PronkPitchControl::PronkPitchControl(const Pronking& plant, const PronkingParameters& cm,
                                     const PronkControlGains& g, bool pitch_control)
    : StridePolicy({"body_mass", "body_inertia", "half_hip_spacing", "leg_length", "stiffness",
                    "damping", "leg_mass", "leg_inertia", "leg_com", "gravity", "speed_gain",
                    "energy_gain", "forward_speed", "apex_height", "max_gamma_dif", "seed_law_gain",
                    "pitch_gain", "pitch_rate_gain"},
                   theta_values(cm, g)),
      td_b_(plant.guard_touchdown(Pronking::kBack)),
      td_f_(plant.guard_touchdown(Pronking::kFront)),
      lo_b_(plant.guard_liftoff(Pronking::kBack)),
      lo_f_(plant.guard_liftoff(Pronking::kFront)),
      pitch_control_(pitch_control),
      seed_mass_form_(plant.seed_mass_form()) {
  const Vec& v = parameters();
  for (int i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i]))
      throw InvalidArgument(parameter_names()[static_cast<std::size_t>(i)], "must be finite");
  // The controller's model is checked like a plant's.
  Vec phys(kNumPhysical);
  phys << v.head(kGravity + 1), plant.parameters()[kPositioningTime];
  plant.check_parameters(phys);
  if (!(g.energy_gain >= 0.0)) throw InvalidArgument("energy_gain", "must be >= 0");
  if (!(g.speed_gain >= 0.0)) throw InvalidArgument("speed_gain", "must be >= 0");
  if (!(g.forward_speed >= 0.0)) throw InvalidArgument("forward_speed", "must be >= 0");
  if (!(g.apex_height > 0.0)) throw InvalidArgument("apex_height", "must be > 0");
  if (!(g.max_gamma_dif > 0.0 && g.max_gamma_dif < M_PI / 2))
    throw InvalidArgument("max_gamma_dif", "must lie in (0, pi/2)");
  const double I = cm.body_inertia, d = cm.half_hip_spacing;
  if (!(2.0 * d * d * cm.stiffness * I > std::pow(cm.damping * d * d, 2)))
    throw InvalidArgument("damping", "the controller model's pitch oscillation (14) is not underdamped");
}

bool PronkPitchControl::acts_on(int e) const {
  return e == td_b_ || e == td_f_ || e == lo_b_ || e == lo_f_;
}

namespace {
/// 0: no action, 1: touchdown command (a liftoff into flight), 2: stance torque (a
/// touchdown from flight, i.e. into a single stance).
int action(int e, int phase, int td_b, int td_f, int lo_b, int lo_f) {
  if ((e == lo_b || e == lo_f) && phase == Pronking::kFlight) return 1;
  if ((e == td_b || e == td_f) && (phase == Pronking::kStanceB || phase == Pronking::kStanceF))
    return 2;
  return 0;
}
}  // namespace

void PronkPitchControl::apply(int e, int phase, const CRef& x, const CRef& p, const CRef& th,
                              VRef pn) const {
  pn = p;
  const int kind = action(e, phase, td_b_, td_f_, lo_b_, lo_f_);
  if (kind == 0) return;
  ad::VecT<double> q = ad::local(p);
  use_controller_model<double>(q, th);
  const std::array<int, 2> slots = written_slots(kind);
  apply_t<double>(kind, x, q, th, pitch_control_, seed_mass_form_, pn[slots[0]], pn[slots[1]]);
}

void PronkPitchControl::apply_jacobian(int e, int phase, const CRef& x, const CRef& p,
                                       const CRef& th, MRef px, MRef pp, MRef pt) const {
  // The slots that the event does not write are copied: identity rows of dp+/dp.
  set_zero(px);
  pp.setIdentity();
  set_zero(pt);
  const int kind = action(e, phase, td_b_, td_f_, lo_b_, lo_f_);
  if (kind == 0) return;
  // Directions: x (0 .. nx-1), p (nx .. nx+np-1), theta (nx+np .. n-1); q takes p's
  // directions and, for the entries replaced by the controller's model, theta's.
  const int nx = static_cast<int>(x.size()), np = static_cast<int>(p.size()),
            n = nx + np + static_cast<int>(th.size());
  const ad::VecT<AD> xa = ad::seed(x, n), ta = ad::seed(th, n, nx + np);
  ad::VecT<AD> qa = ad::seed(p, n, nx);
  use_controller_model<AD>(qa, ta);
  AD out[2];
  apply_t<AD>(kind, xa, qa, ta, pitch_control_, seed_mass_form_, out[0], out[1]);
  const std::array<int, 2> slots = written_slots(kind);
  for (int k = 0; k < 2; ++k) {
    ad::derivatives_into(out[k], 0, px.row(slots[k]));
    ad::derivatives_into(out[k], nx, pp.row(slots[k]));
    ad::derivatives_into(out[k], nx + np, pt.row(slots[k]));
  }
}

void PronkPitchControl::pitch_coefficients(double theta_td, double thetad_td, double tau_sum,
                                           double xd, double gamma_sum, double Tst, double I,
                                           double d, double k, double b, double L, double& a0,
                                           double& a1) {
  if (!(2.0 * d * d * k * I > std::pow(b * d * d, 2)))
    throw InvalidArgument("damping", "the pitch oscillation (14) is not underdamped");
  pitch_t<double>(theta_td, thetad_td, tau_sum, xd, gamma_sum, Tst, I, d, k, b, L, a0, a1);
}

void PronkPitchControl::touchdown_command(const CRef& x, const CRef& p, double& gb,
                                          double& gf) const {
  ad::VecT<double> q = ad::local(p);
  use_controller_model<double>(q, parameters());
  command_t<double>(x, q, parameters(), pitch_control_, seed_mass_form_, gb, gf);
}

}  // namespace stridemap
