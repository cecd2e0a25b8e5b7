/// @file
/// The Minitaur model of seed 002: five-bar kinematics against the thesis'
/// numbers and a scalar reading of Appendix A, and every derivative of the
/// model (vector fields, guards, resets, lift, projection, energy, the
/// VirtualPivot policy, DP and dP/dalpha) against central finite differences.
///
/// Finite-difference budget: as in test_derivatives.cpp. Closed-form model
/// functions: h = 1e-6 max(1, |u|), relative tolerance 1e-6. Whole return maps:
/// integration noise ~1e-10 (rtol = atol = 1e-12 here) over h = 1e-5 gives ~1e-5
/// relative to the row's size, so 2e-5 is used.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "finite_differences.hpp"
#include "fixtures.hpp"
#include "stridemap/analysis/return_map.hpp"
#include "stridemap/analysis/fixed_point.hpp"
#include "stridemap/control/virtual_pivot.hpp"
#include "stridemap/hybrid/simulator.hpp"
#include "stridemap/models/five_bar_leg.hpp"
#include "stridemap/models/minitaur.hpp"

namespace stridemap_test {
namespace {

using namespace stridemap;

/// The passive fixed point (4.1) and its alpha_3 inputs (Table 4.2/4.3, 1.15 m/s).
Vec z41() { return vec({3.1784, 0.1305, 0.0288, -16.6392, 12.4912, -6.7321}); }

/// A scalar reading of the garbled Appendix A formulas (independent of the vector form in
/// the code).
std::pair<double, double> appendix_a(double q1, double q2, double q3) {
  const double lu = 0.1, ll = 0.2, lf = 0.025;
  const double a = std::acos(lu / ll * std::cos((q2 - q1) / 2 + M_PI / 2));
  const double beta = (q2 - q1) / 2 + M_PI / 2 + a;
  const double lv = std::sqrt((ll + lf) * (ll + lf) + lu * lu - 2 * lu * (ll + lf) * std::cos(beta));
  const double th = q3 - (q1 + q2) / 2 + 1.5 * M_PI - std::acos(lu / ll * std::sin((q1 - q2) / 2)) -
                    std::asin(lu * std::sin(beta) / lv);
  return {lv, th};
}

TEST(FiveBarLeg, ThesisStateGivesRestLengthAndSymmetricAngle) {
  // (4.1): l_v = l_p = 0.2 at posterior liftoff and theta_v = pi - theta_td^a = pi - 1.5632
  // (the symmetry (4.7)); both to the tables' 4-decimal rounding (1e-4).
  FiveBarLeg leg;
  const Vec z = z41();
  const VirtualLeg v = leg.forward(z[0], z[1]);
  EXPECT_NEAR(v.length, 0.2, 1e-4);
  EXPECT_NEAR(v.angle + z[2], M_PI - 1.5632, 1e-4);
}

TEST(FiveBarLeg, VectorGeometryEqualsTheAppendixReading) {
  FiveBarLeg leg;
  for (double q1 : {2.6, 3.0, 3.18, 3.4})
    for (double q2 : {-0.3, 0.13, 0.5}) {
      const auto [lv, th] = appendix_a(q1, q2, 0.07);
      const VirtualLeg v = leg.forward(q1, q2);
      EXPECT_NEAR(v.length, lv, 1e-13);
      EXPECT_NEAR(v.angle + 0.07, th, 1e-12);
    }
}

TEST(FiveBarLeg, InverseOfForward) {
  FiveBarLeg leg;
  for (double q1 : {2.6, 3.18, 3.4})
    for (double q2 : {-0.3, 0.13, 0.5}) {
      const VirtualLeg v = leg.forward(q1, q2);
      const Eigen::Vector2d q = leg.inverse(v.length, v.angle);
      EXPECT_NEAR(q[0], q1, 1e-12);
      EXPECT_NEAR(q[1], q2, 1e-12);
    }
  EXPECT_THROW(leg.inverse(0.5, 1.0), InvalidArgument);
  EXPECT_THROW(leg.inverse(0.1, 1.0), InvalidArgument);
}

TEST(FiveBarLeg, JacobianAgainstFiniteDifferences) {
  FiveBarLeg leg;
  for (double q1 : {2.8, 3.18})
    for (double q2 : {0.13, 0.4}) {
      auto f = [&](const Vec& q) {
        const VirtualLeg v = leg.forward(q[0], q[1]);
        return vec({v.length, v.angle + q[2]});
      };
      const Mat fd = central_difference(f, vec({q1, q2, 0.05}), 1e-6);
      EXPECT_TRUE(jacobian_near(leg.jacobian(q1, q2), fd, 1e-6, 1e-9));
    }
}

TEST(FiveBarLeg, TorqueMapIsVirtualWork) {
  // (2.2): tau . dq = F . dv for every motor displacement dq (dv = J dq).
  FiveBarLeg leg;
  const double q1 = 3.18, q2 = 0.13, Fl = 45.0, Ft = -2.5;
  const Eigen::Vector2d tau = leg.motor_torques(q1, q2, Fl, Ft);
  const double h = 1e-6;
  for (int j = 0; j < 2; ++j) {
    const double dq1 = j == 0 ? h : 0.0, dq2 = j == 1 ? h : 0.0;
    const VirtualLeg a = leg.forward(q1 + dq1, q2 + dq2), b = leg.forward(q1 - dq1, q2 - dq2);
    const double work = Fl * (a.length - b.length) + Ft * (a.angle - b.angle);
    EXPECT_NEAR(tau[j] * 2 * h, work, 1e-9 * std::abs(work) + 1e-14);
  }
}

// --- the model ------------------------------------------------------------------

struct Fixture {
  std::shared_ptr<Minitaur> model;
  Vec p;   // passive slots with the toes placed
  Vec xs;  // a stance state
  Fixture(const Terrain& t = Terrain()) : model(std::make_shared<Minitaur>(MinitaurParameters(), FiveBarLeg(), t)) {
    p = model->initial_p();
    p[Minitaur::kDp] = 0.03;
    p[Minitaur::kDa] = -0.02;
    p[Minitaur::kKa] = 2100.0;
    p[Minitaur::kThrustP] = 1.2;
    p[Minitaur::kThrustA] = 0.9;
    xs = vec({0.1, 0.2, 0.04, 1.1, -0.2, 2.0});
    const double L = p[Minitaur::kHipSpacing];
    // toes a little ahead of / behind the hips, legs compressed below 0.2 m
    p[Minitaur::kToeAx] = xs[0] + 0.5 * L * std::cos(xs[2]) + 0.02;
    p[Minitaur::kToeAy] = 0.0;
    p[Minitaur::kToePx] = xs[0] - 0.5 * L * std::cos(xs[2]) - 0.03;
    p[Minitaur::kToePy] = 0.01;
  }
};

TEST(Minitaur, StanceJacobiansAgainstFiniteDifferences) {
  Fixture f;
  const auto& sys = *f.model;
  const int nx = 6, np = sys.num_p();
  for (int ph : {Minitaur::kStanceA, Minitaur::kStanceP, Minitaur::kStanceAThrust,
                 Minitaur::kStancePThrust}) {
    Mat fx(nx, nx), fp(nx, np);
    sys.phase(ph).jacobians(f.xs, f.p, fx, fp);
    auto fn = [&](const Vec& u) {
      Vec out(nx);
      sys.phase(ph).vector_field(u.head(nx), u.tail(np), out);
      return out;
    };
    const Mat fd = central_difference(fn, stack(f.xs, f.p), 1e-6);
    EXPECT_TRUE(jacobian_near(fx, fd.leftCols(nx), 1e-6, 1e-9)) << sys.phase(ph).name();
    EXPECT_TRUE(jacobian_near(fp, fd.rightCols(np), 1e-6, 1e-9)) << sys.phase(ph).name();
  }
}

TEST(Minitaur, PassiveStanceForceIsTheSpring) {
  // d = 0: F = k (l0 - l) u along the leg, and the moment is (H - C) x F.
  Fixture f;
  Vec p = f.p;
  p[Minitaur::kDp] = 0.0;
  Eigen::Vector2d F;
  double M;
  f.model->stance_force(Minitaur::kPosterior, f.xs, p, F, M);
  const double L = p[Minitaur::kHipSpacing];
  const Eigen::Vector2d r(-0.5 * L * std::cos(f.xs[2]), -0.5 * L * std::sin(f.xs[2]));
  const Eigen::Vector2d d = Eigen::Vector2d(f.xs[0], f.xs[1]) + r -
                            Eigen::Vector2d(p[Minitaur::kToePx], p[Minitaur::kToePy]);
  const Eigen::Vector2d Fs = p[Minitaur::kKp] * (0.2 - d.norm()) * d / d.norm();
  EXPECT_NEAR((F - Fs).norm(), 0.0, 1e-12 * Fs.norm());
  EXPECT_NEAR(M, r.x() * Fs.y() - r.y() * Fs.x(), 1e-12 * Fs.norm());
}

TEST(Minitaur, PivotForcePointsAtThePivot) {
  // (3.11)-(3.13): the force line passes through the toe and V = H - s d e(theta),
  // and its component along the leg is the spring force.
  Fixture f;
  Eigen::Vector2d F;
  double M;
  f.model->stance_force(Minitaur::kPosterior, f.xs, f.p, F, M);
  const double L = f.p[Minitaur::kHipSpacing], d = f.p[Minitaur::kDp];
  const Eigen::Vector2d e(std::cos(f.xs[2]), std::sin(f.xs[2]));
  const Eigen::Vector2d C(f.xs[0], f.xs[1]), H = C - 0.5 * L * e, V = H + d * e;
  const Eigen::Vector2d T(f.p[Minitaur::kToePx], f.p[Minitaur::kToePy]);
  const Eigen::Vector2d w = V - T, u = (H - T).normalized();
  EXPECT_NEAR(w.x() * F.y() - w.y() * F.x(), 0.0, 1e-12 * F.norm());
  EXPECT_NEAR(F.dot(u), f.p[Minitaur::kKp] * (0.2 - (H - T).norm()), 1e-10);
  const Eigen::Vector2d rv = V - C;
  EXPECT_NEAR(M, rv.x() * F.y() - rv.y() * F.x(), 1e-12 * F.norm());
}

TEST(Minitaur, GuardGradientsAndResetsAgainstFiniteDifferences) {
  Fixture f(Terrain::step(5.0, 0.04));  // an edge far away: the gradients are those of flat ground
  const auto& sys = *f.model;
  const int nx = 6, np = sys.num_p();
  for (int g = 0; g < sys.num_guards(); ++g) {
    const Guard& G = sys.guard(g);
    Vec hx(nx), hp(np);
    G.gradient(f.xs, f.p, hx, hp);
    auto fn = [&](const Vec& u) { return vec({G.value(u.head(nx), u.tail(np))}); };
    const Mat fd = central_difference(fn, stack(f.xs, f.p), 1e-6);
    Mat an(1, nx + np);
    an << hx.transpose(), hp.transpose();
    EXPECT_TRUE(jacobian_near(an, fd, 1e-6, 1e-9)) << G.name();
    Mat D(nx + np, nx + np);
    G.reset_jacobian(f.xs, f.p, D);
    auto rs = [&](const Vec& u) {
      Vec xp(nx), pp(np);
      G.reset(u.head(nx), u.tail(np), xp, pp);
      return stack(xp, pp);
    };
    EXPECT_TRUE(jacobian_near(D, central_difference(rs, stack(f.xs, f.p), 1e-6), 1e-6, 1e-9))
        << G.name();
  }
}

TEST(Minitaur, SectionLiftAndProjectionRoundTripAndJacobians) {
  Fixture f;
  const auto& sys = *f.model;
  const auto sec = sys.posterior_liftoff_section();
  const int nx = 6, np = sys.num_p();
  Vec p = sys.initial_p();
  p[Minitaur::kStartX] = 0.3;
  const Vec z = z41();
  Vec x0(nx), p0(np);
  sec->lift(z, p, x0, p0);
  // The lift puts the posterior toe at (start_x, 0); the projection inverts it.
  EXPECT_DOUBLE_EQ(p0[Minitaur::kToePx], 0.3);
  Vec zb(nx);
  sec->project(x0, p0, zb);
  EXPECT_LT((zb - z).norm(), 1e-11);
  Mat xz(nx, nx), xp(nx, np), pz(np, nx), pp(np, np);
  sec->lift_jacobian(z, p, xz, xp, pz, pp);
  auto lf = [&](const Vec& u) {
    Vec a(nx), b(np);
    sec->lift(u.head(nx), u.tail(np), a, b);
    return stack(a, b);
  };
  const Mat fd = central_difference(lf, stack(z, p), 1e-6);
  EXPECT_TRUE(jacobian_near(xz, fd.block(0, 0, nx, nx), 1e-6, 1e-9));
  EXPECT_TRUE(jacobian_near(xp, fd.block(0, nx, nx, np), 1e-6, 1e-9));
  EXPECT_TRUE(jacobian_near(pz, fd.block(nx, 0, np, nx), 1e-6, 1e-9));
  EXPECT_TRUE(jacobian_near(pp, fd.block(nx, nx, np, np), 1e-6, 1e-9));
  Mat zx(nx, nx), zp(nx, np);
  sec->project_jacobian(x0, p0, zx, zp);
  auto pf = [&](const Vec& u) {
    Vec out(nx);
    sec->project(u.head(nx), u.tail(np), out);
    return out;
  };
  const Mat fdp = central_difference(pf, stack(x0, p0), 1e-6);
  EXPECT_TRUE(jacobian_near(zx, fdp.leftCols(nx), 1e-6, 1e-9));
  EXPECT_TRUE(jacobian_near(zp, fdp.rightCols(np), 1e-6, 1e-9));
}

TEST(Minitaur, EnergyGradientAgainstFiniteDifferences) {
  Fixture f;
  const auto& sys = *f.model;
  const int nx = 6, np = sys.num_p();
  for (int ph = 0; ph < sys.num_phases(); ++ph) {
    Vec ex(nx), ep(np);
    sys.energy_gradient(ph, f.xs, f.p, ex, ep);
    auto fn = [&](const Vec& u) { return vec({sys.energy(ph, u.head(nx), u.tail(np))}); };
    Mat an(1, nx + np);
    an << ex.transpose(), ep.transpose();
    EXPECT_TRUE(jacobian_near(an, central_difference(fn, stack(f.xs, f.p), 1e-6), 1e-6, 1e-9));
  }
}

TEST(Minitaur, VirtualPivotPolicyJacobians) {
  Fixture f;
  const auto& sys = *f.model;
  const int nx = 6, np = sys.num_p();
  for (int variant = 0; variant < 3; ++variant) {
    const bool symmetric = variant == 0, thrust = variant == 2;
    const Vec th = symmetric ? vec({2300, 2200, 0.01, -0.02, 0.2, 1.83})
                   : thrust  ? vec({2300, 2200, 0.01, -0.02, 0.2, 1.83, 0.19, 1.56, 1.1, 0.95})
                             : vec({2300, 2200, 0.01, -0.02, 0.2, 1.83, 0.19, 1.56});
    VirtualPivot pol(sys, th, symmetric, thrust);
    const int nt = static_cast<int>(th.size());
    Mat px(np, nx), pp(np, np), pt(np, nt);
    pol.apply_jacobian(kStrideStart, Minitaur::kFlight1, f.xs, f.p, th, px, pp, pt);
    auto fn = [&](const Vec& u) {
      Vec out(np);
      pol.apply(kStrideStart, Minitaur::kFlight1, u.head(nx), u.segment(nx, np), u.tail(nt), out);
      return out;
    };
    Vec u(nx + np + nt);
    u << f.xs, f.p, th;
    const Mat fd = central_difference(fn, u, 1e-6);
    EXPECT_TRUE(jacobian_near(px, fd.leftCols(nx), 1e-6, 1e-9));
    EXPECT_TRUE(jacobian_near(pp, fd.middleCols(nx, np), 1e-6, 1e-9));
    EXPECT_TRUE(jacobian_near(pt, fd.rightCols(nt), 1e-6, 1e-9));
    if (symmetric) {
      // (4.7): theta_td^a = pi - theta_lo^p, l_a = l_p.
      Vec out(np), gx(nx), gp(np);
      pol.apply(kStrideStart, Minitaur::kFlight1, f.xs, f.p, th, out);
      EXPECT_NEAR(out[Minitaur::kTdA], M_PI - Minitaur::leg_angle(Minitaur::kPosterior, f.xs, f.p, gx, gp), 1e-15);
      EXPECT_EQ(out[Minitaur::kLa], 0.2);
    }
  }
  EXPECT_THROW(VirtualPivot(sys, vec({-1, 2200, 0, 0, 0.2, 1.8}), true), InvalidArgument);
  EXPECT_THROW(VirtualPivot(sys, vec({2300, 2200, 0, 0, 0.2}), true), InvalidArgument);
}

TEST(Minitaur, ReturnMapJacobiansAgainstFiniteDifferences) {
  // Under alpha_3 with the pivots off zero, at the 1.15 m/s state of Table 4.2.
  auto model = std::make_shared<Minitaur>();
  auto pol = std::make_shared<VirtualPivot>(*model, vec({2300, 2300, 0.01, 0.01, 0.2, 1.8294}), true);
  SimulationOptions o;
  o.rtol = o.atol = 1e-12;
  ReturnMap P(model, pol, model->posterior_liftoff_section(), o);
  Workspace ws;
  const Vec z = z41();
  const StrideEvaluation ev = P.evaluate(z, Derivatives::kStateAndParameters, ws);
  ASSERT_EQ(ev.simulation.phases.size(), 6u);  // each stance split at maximum compression
  auto fz = [&](const Vec& u) { return P.evaluate(u, Derivatives::kNone, ws).z; };
  EXPECT_TRUE(jacobian_near(ev.jacobian, central_difference(fz, z, 1e-5), 2e-5, 1e-7));
  auto fa = [&](const Vec& a) { return P.evaluate(z, a, Derivatives::kNone, ws).z; };
  // alpha = (mass, inertia, hip_spacing, gravity, start_x, k_p, k_a, d_p, d_a, l_p, theta_td_p).
  // Steps relative to each entry's scale (k ~ 2e3: h = 1e-5 max(1, |k|) = 0.02 N/m).
  EXPECT_TRUE(jacobian_near(ev.parameter_jacobian, central_difference(fa, P.alpha(), 1e-5), 2e-5, 1e-7));
}

TEST(Minitaur, ReturnMapJacobiansWithThrust) {
  // alpha_1 of (4.8): not symmetric, thrust ratios p_p, p_a off 1.
  auto model = std::make_shared<Minitaur>();
  auto pol = std::make_shared<VirtualPivot>(
      *model, vec({2300, 2300, 0.01, 0.01, 0.2, 1.8294, 0.2, 1.5632, 1.02, 0.98}), false, true);
  SimulationOptions o;
  o.rtol = o.atol = 1e-12;
  ReturnMap P(model, pol, model->posterior_liftoff_section(), o);
  Workspace ws;
  const Vec z = z41();
  const StrideEvaluation ev = P.evaluate(z, Derivatives::kStateAndParameters, ws);
  ASSERT_EQ(ev.simulation.phases.size(), 6u);
  auto fz = [&](const Vec& u) { return P.evaluate(u, Derivatives::kNone, ws).z; };
  EXPECT_TRUE(jacobian_near(ev.jacobian, central_difference(fz, z, 1e-5), 2e-5, 1e-7));
  auto fa = [&](const Vec& a) { return P.evaluate(z, a, Derivatives::kNone, ws).z; };
  EXPECT_TRUE(jacobian_near(ev.parameter_jacobian, central_difference(fa, P.alpha(), 1e-5), 2e-5, 1e-7));
}

TEST(Minitaur, DoubleStanceIsAConstraintViolation) {
  // A very soft anterior spring keeps the anterior leg on the ground until the
  // posterior leg (at its touchdown angle) reaches the ground: double stance.
  auto model = std::make_shared<Minitaur>();
  auto pol = std::make_shared<VirtualPivot>(*model, vec({2300, 300, 0, 0, 0.2, 1.8294}), true);
  ReturnMap P(model, pol, model->posterior_liftoff_section());
  Workspace ws;
  try {
    P.evaluate(z41(), Derivatives::kNone, ws);
    FAIL() << "expected a ConstraintViolationError";
  } catch (const ConstraintViolationError& e) {
    EXPECT_EQ(e.status(), StrideStatus::kConstraintViolated);
    EXPECT_EQ(e.phase(), "double_stance");
  }
}

}  // namespace
}  // namespace stridemap_test
