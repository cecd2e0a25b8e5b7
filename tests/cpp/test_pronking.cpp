/// @file
/// The pronking model and controller of seed 000: return-map Jacobians against
/// central finite differences (CVODES), conservation laws of the stance and the
/// flight, the deterministic double-stance branch, and a0, a1 of (17) against a
/// direct integration of (14). The model-level derivatives (vector fields, guards,
/// resets, saltation, section, policy) are in the factory of test_derivatives.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "finite_differences.hpp"
#include "stridemap/analysis/return_map.hpp"
#include "stridemap/control/pronk_pitch_control.hpp"
#include "stridemap/hybrid/simulator.hpp"
#include "stridemap/models/pronking.hpp"

namespace stridemap_test {
namespace {

using stridemap::Derivatives;
using stridemap::Mat;
using stridemap::Pronking;
using stridemap::PronkPitchControl;
using stridemap::ReturnMap;
using stridemap::SimulationOptions;
using stridemap::StrideEvaluation;
using stridemap::Vec;
using stridemap::Workspace;

Vec v(std::initializer_list<double> a) {
  Vec out(static_cast<Eigen::Index>(a.size()));
  Eigen::Index i = 0;
  for (double x : a) out[i++] = x;
  return out;
}

SimulationOptions tight(stridemap::IntegratorKind kind = stridemap::IntegratorKind::kCvodes) {
  SimulationOptions o;
  o.integrator = kind;
  o.rtol = 1e-12;
  o.atol = 1e-12;
  return o;
}

/// dP/dz, dP/dalpha and the period gradient against central differences of the
/// whole stride (the budget of test_derivatives.cpp: integration noise ~1e-12 / h
/// = 1e-5 plus truncation; 2e-5 relative to the row). The perturbed strides keep
/// the event sequence (checked).
void check_map(const ReturnMap& map, const Vec& z) {
  Workspace ws;
  if (map.options().integrator == stridemap::IntegratorKind::kArkode) {
    // ARKODE's strides of this model carry noise ~2e-9 (its event states come from
    // the dense output: d xd/d leg_inertia, exactly 0, comes out 2e-4 by central
    // differences with h = 1e-5), too much for finite differences with the budget
    // above. Its exact Jacobians are compared instead with those of CVODES (which
    // the finite differences check): two integrations of the same variational
    // equations at 1e-12. ARKODE's ~2e-9 state noise puts ~1e-6 relative noise on
    // its sensitivities (measured worst: 1.1e-6 relative to the row, in d thetad /
    // d positioning_time); 3e-6 is that bound with a factor 3.
    SimulationOptions o = map.options();
    o.integrator = stridemap::IntegratorKind::kCvodes;
    const ReturnMap ref(map.system_ptr(), map.policy_ptr(), map.section_ptr(), o);
    const StrideEvaluation a = map.evaluate(z, Derivatives::kStateAndParameters, ws);
    const StrideEvaluation c = ref.evaluate(z, Derivatives::kStateAndParameters, ws);
    EXPECT_LT((a.z - c.z).cwiseAbs().maxCoeff(), 1e-8);
    EXPECT_TRUE(jacobian_near(a.jacobian, c.jacobian, 3e-6, 1e-8)) << "dP/dz, ARKODE vs CVODES";
    EXPECT_TRUE(jacobian_near(a.parameter_jacobian, c.parameter_jacobian, 3e-6, 1e-8))
        << "dP/dalpha, ARKODE vs CVODES";
    return;
  }
  const Vec alpha = map.alpha();
  const int nz = map.dim(), na = map.num_alpha();
  const StrideEvaluation ev = map.evaluate(z, alpha, Derivatives::kStateAndParameters, ws);
  std::vector<int> seq;
  for (const auto& e : ev.simulation.events) seq.push_back(e.guard);
  auto out = [&](const Vec& zz, const Vec& aa) {
    const StrideEvaluation e = map.evaluate(zz, aa, Derivatives::kNone, ws);
    std::vector<int> s;
    for (const auto& r : e.simulation.events) s.push_back(r.guard);
    EXPECT_EQ(s, seq) << "the event sequence changed under a perturbation";
    Vec o(nz + 1);
    o << e.z, e.period;
    return o;
  };
  const Mat Fz = central_difference([&](const Vec& zz) { return out(zz, alpha); }, z, 1e-5);
  const Mat Fa = central_difference([&](const Vec& aa) { return out(z, aa); }, alpha, 1e-5);
  EXPECT_TRUE(jacobian_near(ev.jacobian, Fz.topRows(nz), 2e-5, 1e-7)) << "dP/dz";
  EXPECT_TRUE(jacobian_near(ev.parameter_jacobian, Fa.topRows(nz), 2e-5, 1e-7)) << "dP/dalpha";
  Mat dT(1, nz + na);
  dT << Fz.bottomRows(1), Fa.bottomRows(1);
  EXPECT_TRUE(jacobian_near(ev.period_gradient.transpose(), dT, 2e-5, 1e-7)) << "dT";
}

class PronkingMap : public ::testing::TestWithParam<stridemap::IntegratorKind> {};

TEST_P(PronkingMap, PassiveStrideJacobiansMatchFiniteDifferences) {
  auto s = std::make_shared<Pronking>();
  const ReturnMap map(s, nullptr, s->apex_section(), tight(GetParam()));
  // Pitched, so that the touchdowns and the liftoffs are ~10 ms apart (a bound).
  check_map(map, v({0.29, 0.02, 0.8, 0.05, 0.12, 0.12}));
}

TEST_P(PronkingMap, ControlledStrideJacobiansMatchFiniteDifferences) {
  auto s = std::make_shared<Pronking>();
  const ReturnMap map(s,
                      std::make_shared<PronkPitchControl>(*s, stridemap::PronkingParameters(),
                                                          stridemap::PronkControlGains(), true),
                      s->apex_section(), tight(GetParam()));
  // Near the controlled gait at 0.8 m/s commanded (touchdowns 3 ms apart).
  check_map(map, v({0.2864, -0.0012, 0.7003, 0.0325, 0.1492, 0.1956}));
}

TEST_P(PronkingMap, PitchFeedbackStrideJacobiansMatchFiniteDifferences) {
  // The seed's law weighted and the feedback of the predicted touchdown pitch state:
  // dP/dalpha includes d/d(seed_law_gain, pitch_gain, pitch_rate_gain).
  auto s = std::make_shared<Pronking>();
  stridemap::PronkControlGains g;
  g.seed_law_gain = 0.6;
  g.pitch_gain = 0.8;
  g.pitch_rate_gain = 0.03;
  const ReturnMap map(s,
                      std::make_shared<PronkPitchControl>(*s, stridemap::PronkingParameters(), g, true),
                      s->apex_section(), tight(GetParam()));
  check_map(map, v({0.2864, -0.0012, 0.7003, 0.0325, 0.1492, 0.1956}));
}

INSTANTIATE_TEST_SUITE_P(BothIntegrators, PronkingMap,
                         ::testing::Values(stridemap::IntegratorKind::kCvodes,
                                           stridemap::IntegratorKind::kArkode,
                                           stridemap::IntegratorKind::kDop853),
                         [](const ::testing::TestParamInfo<stridemap::IntegratorKind>& i) {
                           return std::string(stridemap::integrator_name(i.param));
                         });

TEST(PronkingReturnMap, SimultaneousTouchdownTakesTheDoubleStanceBranch) {
  // A level body with equal touchdown angles: both toes reach the ground at the
  // same instant. The back touchdown fires first (flight guard order); the front
  // guard is then at zero and fires at once, so double stance follows at the
  // same time, deterministically, for both integrators.
  auto s = std::make_shared<Pronking>();
  for (auto kind : {stridemap::IntegratorKind::kCvodes, stridemap::IntegratorKind::kArkode,
                    stridemap::IntegratorKind::kDop853}) {
    SCOPED_TRACE(stridemap::integrator_name(kind));
    SimulationOptions o;
    o.integrator = kind;
    const ReturnMap map(s, nullptr, s->apex_section(), o);
    Workspace ws;
    const StrideEvaluation ev = map.evaluate(v({0.29, 0.0, 0.8, 0.0, 0.12, 0.12}), Derivatives::kNone, ws);
    const auto& e = ev.simulation.events;
    ASSERT_GE(e.size(), 3u);
    EXPECT_EQ(e[1].guard, s->guard_touchdown(Pronking::kBack));
    EXPECT_EQ(e[1].to_phase, Pronking::kStanceB);
    EXPECT_EQ(e[2].guard, s->guard_touchdown(Pronking::kFront));
    EXPECT_EQ(e[2].to_phase, Pronking::kDouble);
    EXPECT_EQ(e[2].t, e[1].t);  // zero-length back stance: the same instant
  }
}

/// Stride 7 of the seed's staircase (0.35 -> 1.3 m/s) at k = 7 kN/m under the tuned
/// leg-positioning law (python/stridemap/studies/pronking/tuning.py TUNED_X), started from a
/// pitch of -0.7 deg with the outer speed loop gain 0.3: the apex state and the
/// command of that stride, bit for bit (hex).
Vec staircase_stride7_z() {
  return v({0x1.174b6abfcec59p-2, 0x1.ed825cc8bcf66p-7, 0x1.2bf07003ff185p-4, 0x1.5abccec500543p-2,
            0x1.27ac3401d206dp-1, 0x1.44e702f8744c7p-1});
}

std::shared_ptr<const PronkPitchControl> staircase_policy(const Pronking& plant) {
  stridemap::PronkControlGains g;
  g.forward_speed = 0x1.d578b881fe1a5p-3;
  g.apex_height = 0.29;
  g.speed_gain = 0.15;
  g.energy_gain = 0.5;
  g.seed_law_gain = 0x1.ff71e04c04d4fp-2;
  g.pitch_gain = 0x1.9d887e6220609p-3;
  g.pitch_rate_gain = 0x1.463896f941698p-6;
  stridemap::PronkingParameters q;
  q.stiffness = 7000.0;
  return std::make_shared<PronkPitchControl>(plant, q, g);
}

TEST(PronkingReturnMap, ABackLegJustOffTheGroundDoesNotTouchDownAtTheFrontLegsPositioning) {
  // The stride lifts the back leg 1.8 ms before the front leg's positioning ends
  // (a no-op event); the back toe, which leaves the ground compressed, is then still
  // 1 mm below it, its touchdown guard masked. The native backend at its default
  // tolerance used to lift that mask at the end of the long step that held both
  // instants, and the touchdown guard, below zero at the positioning, fired there:
  // an invented touchdown, then an apex before the legs were positioned, reported
  // as a fall. Every backend and tolerance must see the same stride: flight,
  // stance_back, double_stance, stance_back, flight, and the same apex (CVODES at
  // 1e-12 the reference; the default tolerance's error is ~1e-9).
  stridemap::PronkingParameters q;
  q.stiffness = 7000.0;
  auto s = std::make_shared<Pronking>(q);
  const auto policy = staircase_policy(*s);
  SimulationOptions ref_opt = tight();
  const ReturnMap ref(s, policy, s->apex_section(), ref_opt);
  Workspace ws;
  const StrideEvaluation r = ref.evaluate(staircase_stride7_z(), Derivatives::kNone, ws);
  const std::vector<int> phases{Pronking::kFlight, Pronking::kStanceB, Pronking::kDouble,
                                Pronking::kStanceB, Pronking::kFlight};
  ASSERT_EQ(r.simulation.phases, phases);
  for (auto kind : {stridemap::IntegratorKind::kDop853, stridemap::IntegratorKind::kCvodes,
                    stridemap::IntegratorKind::kArkode}) {
    for (double tol : {1e-9, 1e-10, 1e-11, 1e-12}) {
      SCOPED_TRACE(std::string(stridemap::integrator_name(kind)) + " at " + std::to_string(tol));
      SimulationOptions o;
      o.integrator = kind;
      o.rtol = o.atol = tol;
      const ReturnMap map(s, policy, s->apex_section(), o);
      const StrideEvaluation e = map.evaluate(staircase_stride7_z(), Derivatives::kNone, ws);
      EXPECT_EQ(e.simulation.phases, phases);
      // Against CVODES at 1e-13, the largest errors measured on this stride were
      // 9.5e-8 (CVODES at 1e-9) and 4e-8 (ARKODE, its dense-output noise); the
      // reference at 1e-12 is within 4e-11. A wrong event moves z by far more.
      EXPECT_LT((e.z - r.z).cwiseAbs().maxCoeff(), 3e-7);
    }
  }
}

TEST(PronkingPhysics, DoubleStanceConservesEnergyWithoutDampingAndTorque) {
  // b = 0 and tau = 0: the stance (1)-(3) is conservative with the energy of
  // Pronking::energy (seed mass form and lumped form alike); the drift over a
  // stance integrated at 1e-12 must stay below 1e-9 relative.
  for (bool seed_form : {true, false}) {
    stridemap::PronkingParameters q;
    q.damping = 0.0;
    Pronking s(q, seed_form);
    Vec p = s.initial_p();
    const Vec x0 = v({0.0, 0.235, 0.03, 0.8, -0.6, 0.4, 0.1, 0.1});
    p[Pronking::kToeB] = -0.25 * std::cos(0.03) + 0.03;
    p[Pronking::kToeF] = 0.25 * std::cos(0.03) + 0.02;
    Workspace ws;
    const auto r = stridemap::simulate(s, nullptr, nullptr, Pronking::kDouble, x0, p, nullptr, 0.02,
                                       tight(), ws);
    ASSERT_EQ(r.phase, Pronking::kDouble);
    const double e0 = s.energy(Pronking::kDouble, x0, p), e1 = s.energy(Pronking::kDouble, r.x, r.q);
    EXPECT_LT(std::abs(e1 - e0) / std::abs(e0), 1e-9) << "seed_mass_form = " << seed_form;
  }
}

TEST(PronkingPhysics, FlightConservesAngularMomentumWhileTheLegsMove) {
  // Seed eq. (4): no external torque about the system CoM in flight. Over 45 ms
  // (both legs moving, then both positioned) H stays constant to 1e-10 relative.
  // H is computed from the integrated state, so its drift is the integration error
  // of thetad (~1e-11 at rtol 1e-12 over ~100 steps, 1e-10 of |H0| = 0.11 with no
  // margin): integrated at 1e-13. After both legs are positioned the pitch rate is
  // H / D3 at the final configuration, which is (19).
  Pronking s;
  Vec p = s.initial_p();
  p[Pronking::kGammaB] = 0.15;
  p[Pronking::kGammaF] = 0.13;
  p[Pronking::kSwingAngleB] = -0.2;
  p[Pronking::kSwingAngleF] = -0.18;
  p[Pronking::kSwingRateB] = -3.0;
  p[Pronking::kSwingRateF] = -2.5;
  const Vec x0 = v({0.0, 0.5, 0.0, 0.8, 1.0, 0.2, 0.0, 0.01});
  const double H0 = Pronking::angular_momentum(x0, p);
  Workspace ws;
  stridemap::Trajectory traj;
  SimulationOptions o = tight();
  o.rtol = o.atol = 1e-13;
  o.dense_dt = 1e-3;
  const auto r = stridemap::simulate(s, nullptr, nullptr, Pronking::kFlight, x0, p, nullptr, 0.06,
                                     o, ws, &traj);
  ASSERT_EQ(r.phase, Pronking::kFlight);
  ASSERT_GT(traj.x.size(), 40u);
  for (const Vec& x : traj.x)
    EXPECT_LT(std::abs(Pronking::angular_momentum(x, p) - H0), 1e-10 * std::abs(H0));
  double D1, D2, D3;
  Pronking::angular_momentum_coefficients(r.x[2], p[Pronking::kGammaB], p[Pronking::kGammaF], p, D1,
                                          D2, D3);
  EXPECT_NEAR(r.x[5], H0 / D3, 1e-10);
  // H = D1 gammad_b + D2 gammad_f + D3 thetad at the start, with the derived D_i.
  double g, gdb, gdf;
  Pronking::air_leg_angle(Pronking::kBack, x0, p, g, gdb);
  const double gb0 = g;
  Pronking::air_leg_angle(Pronking::kFront, x0, p, g, gdf);
  Pronking::angular_momentum_coefficients(x0[2], gb0, g, p, D1, D2, D3);
  EXPECT_NEAR(D1 * gdb + D2 * gdf + D3 * x0[5], H0, 1e-14);
}

TEST(PronkingPhysics, PitchCoefficientsMatchDirectIntegrationOf14) {
  // a0 + a1 S is thetad(T) of the linear ODE (14). Classical RK4 with 20000 steps
  // over T ~ 0.08 s (h = 4e-6 s, error ~ h^4 omega^5 ~ 6e-14 relative) of the same
  // ODE from the same initial conditions, for S = 0 and S = 1 (superposition).
  const double I = 0.81, d = 0.25, k = 14000.0, b = 20.0, L = 0.25;
  const double th0 = 0.02, thd0 = -0.3, tau = -3.0, xd = 0.9, gsum = 0.3, T = 0.08;
  double a0, a1;
  PronkPitchControl::pitch_coefficients(th0, thd0, tau, xd, gsum, T, I, d, k, b, L, a0, a1);
  auto rate_at_T = [&](double S, double theta0, double thetad0, double torque) {
    auto f = [&](double t, const Eigen::Vector2d& y) {
      const double acc = (2 * k * L * d * std::sin(gsum / 2 - xd * t / L) * S - torque -
                          2 * d * d * b * y[1] - 2 * d * d * k * y[0]) / I;
      return Eigen::Vector2d(y[1], acc);
    };
    Eigen::Vector2d y(theta0, thetad0);
    const int n = 20000;
    const double h = T / n;
    for (int i = 0; i < n; ++i) {
      const double t = i * h;
      const Eigen::Vector2d k1 = f(t, y), k2 = f(t + h / 2, y + h / 2 * k1),
                            k3 = f(t + h / 2, y + h / 2 * k2), k4 = f(t + h, y + h * k3);
      y += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
    return y[1];
  };
  // S = 0 with the initial conditions and the torque gives a0; S = 1 from rest
  // without torque gives a1; the full response is their superposition.
  EXPECT_NEAR(a0, rate_at_T(0.0, th0, thd0, tau), 1e-10 * (1.0 + std::abs(a0)));
  EXPECT_NEAR(a1, rate_at_T(1.0, 0.0, 0.0, 0.0), 1e-10 * (1.0 + std::abs(a1)));
  const double S = std::sin(0.05);
  EXPECT_NEAR(a0 + a1 * S, rate_at_T(S, th0, thd0, tau), 1e-10 * (1.0 + std::abs(a0)));
  // a1 does not depend on the initial conditions or the torque (section IV-B).
  double a0z, a1z;
  PronkPitchControl::pitch_coefficients(0.0, 0.0, 0.0, xd, gsum, T, I, d, k, b, L, a0z, a1z);
  EXPECT_EQ(a0z, 0.0);
  EXPECT_NEAR(a1z, a1, 1e-14 * std::abs(a1));
}

}  // namespace
}  // namespace stridemap_test
