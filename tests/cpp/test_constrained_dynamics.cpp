/// @file
/// Constrained equations of motion (seed 001, (2), (A10)-(A13)) and the
/// minimum-norm torque (26)-(27): a planar pendulum pinned at one end against
/// its Lagrange closed form, random well-posed systems against an independent
/// solve of the saddle-point system, and every error path.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "fixtures.hpp"
#include "stridemap/core/errors.hpp"
#include "stridemap/dynamics/constrained_dynamics.hpp"

namespace stridemap_test {
namespace {

using namespace stridemap;

// --- Pendulum pinned at one end ---------------------------------------------------
//
// A rigid link of mass M, inertia J about its centre of mass, whose CoM lies at
// distance p from a pin at the origin. Coordinates x = (xc, yc, theta): CoM
// position and the angle from the downward vertical, CoM = p (sin th, -cos th).
// Constraints e(x) = (xc - p sin th, yc + p cos th) = 0, torque u about the pin.
// Lagrange in the single coordinate theta: (J + M p^2) thdd = u - M g0 p sin th,
// and the pin force is f = M (xcdd, ycdd + g0).
struct Pendulum {
  double M = 1.3, J = 0.02, p = 0.35, g0 = 9.81;

  Mat A() const { return Vec(vec({M, M, J})).asDiagonal(); }
  Mat C() const { return vec({0.0, 0.0, 1.0}); }
  Vec g() const { return vec({0.0, -M * g0, 0.0}); }
  Mat E(double th) const {
    Mat e(2, 3);
    e << 1.0, 0.0, -p * std::cos(th), 0.0, 1.0, -p * std::sin(th);
    return e;
  }
  /// h = Edot xdot (A4) for xdot consistent with the constraint (only thd matters).
  Vec h(double th, double thd) const { return vec({p * std::sin(th) * thd * thd, -p * std::cos(th) * thd * thd}); }
  Vec xdot(double th, double thd) const { return vec({p * std::cos(th) * thd, p * std::sin(th) * thd, thd}); }
  double thdd(double th, double u) const { return (u - M * g0 * p * std::sin(th)) / (J + M * p * p); }
  /// CoM accelerations and the full xdd for a given angular acceleration.
  Vec xdd(double th, double thd, double a) const {
    return vec({p * (std::cos(th) * a - std::sin(th) * thd * thd), p * (std::sin(th) * a + std::cos(th) * thd * thd), a});
  }
};

TEST(ConstrainedPendulum, HIsTheTimeDerivativeOfEAlongTheMotion) {
  // h = Edot xdot is written by hand above; check it by a central difference of
  // E along theta(t) (step 1e-6: truncation ~1e-12, rounding ~1e-10).
  const Pendulum P;
  for (double th : {-1.2, 0.0, 0.4, 2.5}) {
    const double thd = 1.7, eps = 1e-6;
    const Mat Edot = (P.E(th + eps * thd) - P.E(th - eps * thd)) / (2.0 * eps);
    EXPECT_LT((Edot * P.xdot(th, thd) - P.h(th, thd)).norm(), 1e-8);
    EXPECT_LT((P.E(th) * P.xdot(th, thd)).norm(), 1e-14);  // xdot is consistent: E xdot = 0
  }
}

TEST(ConstrainedPendulum, AccelerationsAndPinForceMatchLagrange) {
  const Pendulum P;
  for (double th : {-1.2, 0.0, 0.4, 2.5}) {
    for (double thd : {0.0, 1.7, -3.0}) {
      for (double u : {0.0, 0.8, -2.0}) {
        const auto r = constrained_accelerations(P.A(), P.C(), vec({u}), P.g(), P.E(th), P.h(th, thd));
        const Vec expected = P.xdd(th, thd, P.thdd(th, u));
        // Rounding of an O(10) result through two Cholesky solves: 1e-12 absolute.
        EXPECT_LT((r.xdd - expected).norm(), 1e-12) << th << " " << thd << " " << u;
        const Vec f_expected = vec({P.M * expected[0], P.M * expected[1] + P.M * P.g0});
        EXPECT_LT((r.f - f_expected).norm(), 1e-12);
        // The constraint (A5) holds to rounding.
        EXPECT_LT((P.E(th) * r.xdd + P.h(th, thd)).norm(), 1e-10);
      }
    }
  }
}

TEST(ConstrainedPendulum, MinimumNormTorqueIsTheInverseDynamics) {
  // n - m = k = 1: the torque realising thdd is unique, u = (J + M p^2) thdd + M g0 p sin th.
  const Pendulum P;
  for (double th : {-1.2, 0.4, 2.5}) {
    const double thd = 1.1, a = -4.0;
    const Vec u = minimum_norm_torque(P.A(), P.C(), P.g(), P.E(th), P.h(th, thd), P.xdd(th, thd, a));
    ASSERT_EQ(u.size(), 1);
    EXPECT_NEAR(u[0], (P.J + P.M * P.p * P.p) * a + P.M * P.g0 * P.p * std::sin(th), 1e-12);
  }
}

// --- Random well-posed systems ---------------------------------------------------

struct RandomSystem {
  Mat A, C, E;
  Vec u, g, h;
};

RandomSystem random_system(std::mt19937& rng, int n, int m, int k) {
  std::normal_distribution<double> N(0.0, 1.0);
  auto rnd = [&](int r, int c) {
    Mat M(r, c);
    for (int i = 0; i < r; ++i)
      for (int j = 0; j < c; ++j) M(i, j) = N(rng);
    return M;
  };
  RandomSystem s;
  const Mat B = rnd(n, n);
  s.A = B * B.transpose() + 0.5 * Mat::Identity(n, n);  // SPD, condition number ~1e2
  s.C = rnd(n, k);
  s.E = rnd(m, n);
  s.u = rnd(k, 1);
  s.g = rnd(n, 1);
  s.h = rnd(m, 1);
  return s;
}

/// Independent solution of (A2) with (A5): the saddle-point system
/// [A -E^T; E 0] [xdd; f] = [C u + g; -h] by full-pivoting LU.
void saddle_point(const RandomSystem& s, Vec& xdd, Vec& f) {
  const auto n = s.A.rows(), m = s.E.rows();
  Mat K = Mat::Zero(n + m, n + m);
  K.topLeftCorner(n, n) = s.A;
  K.topRightCorner(n, m) = -s.E.transpose();
  K.bottomLeftCorner(m, n) = s.E;
  Vec b(n + m);
  b << s.C * s.u + s.g, -s.h;
  const Vec sol = Eigen::FullPivLU<Mat>(K).solve(b);
  xdd = sol.head(n);
  f = sol.tail(m);
}

struct Dims {
  int n, m, k;
};
const std::vector<Dims> kDims = {{3, 1, 2}, {5, 2, 3}, {8, 3, 6}, {12, 5, 10}, {25, 10, 20}, {6, 0, 6}};

TEST(ConstrainedRandom, AccelerationsSatisfyTheConstraintAndMatchTheSaddlePointSolve) {
  std::mt19937 rng(7);
  for (const Dims& d : kDims) {
    for (int trial = 0; trial < 20; ++trial) {
      const RandomSystem s = random_system(rng, d.n, d.m, d.k);
      const auto r = constrained_accelerations(s.A, s.C, s.u, s.g, s.E, s.h);
      Vec xdd, f;
      saddle_point(s, xdd, f);
      // Entries are O(1)-O(10) with conditioning ~1e2-1e3: agreement to 1e-10 relative.
      const double scale = 1.0 + xdd.norm() + f.norm();
      EXPECT_LT((s.E * r.xdd + s.h).norm(), 1e-10 * scale) << d.n << " " << d.m;
      EXPECT_LT((r.xdd - xdd).norm(), 1e-10 * scale);
      EXPECT_LT((r.f - f).norm(), 1e-10 * scale);
      // and (A2) itself.
      EXPECT_LT((s.A * r.xdd - s.C * s.u - s.g - s.E.transpose() * r.f).norm(), 1e-10 * scale * s.A.norm());
    }
  }
}

TEST(ConstrainedRandom, ProjectorAndCompletionProperties) {
  std::mt19937 rng(11);
  for (const Dims& d : kDims) {
    const RandomSystem s = random_system(rng, d.n, d.m, d.k);
    const Mat P = constrained_projector(s.A, s.E);
    const double scale = P.norm();
    EXPECT_LT((s.E * P).norm(), 1e-12 * scale * (1.0 + s.E.norm()));  // E P = 0
    EXPECT_LT((P - P.transpose()).norm(), 1e-14 * scale);
    EXPECT_LT((P * s.A * P - P).norm(), 1e-10 * scale);  // P A P = P (A-orthogonal projection)
    const Mat Ep = complement_basis(s.E);
    ASSERT_EQ(Ep.rows(), d.n - d.m);
    ASSERT_EQ(Ep.cols(), d.n);
    EXPECT_LT((Ep * Ep.transpose() - Mat::Identity(d.n - d.m, d.n - d.m)).norm(), 1e-12);
    if (d.m > 0) EXPECT_LT((Ep * s.E.transpose()).norm(), 1e-12 * s.E.norm());
    Mat Estar(d.n, d.n);
    Estar << Ep, s.E;
    EXPECT_GT(std::abs(Estar.determinant()), 1e-8);  // (A6): E* invertible
  }
}

TEST(ConstrainedRandom, TheReducedRelationHoldsForTheTrueTorqueWithAnyCompletion) {
  // (A11) => (A12): the torques that produced xdd satisfy Q C u = Q (A xdd - g),
  // whatever the completion E_p (here the default and a random one).
  std::mt19937 rng(13);
  std::normal_distribution<double> N(0.0, 1.0);
  for (const Dims& d : kDims) {
    const RandomSystem s = random_system(rng, d.n, d.m, d.k);
    const Vec xdd = constrained_accelerations(s.A, s.C, s.u, s.g, s.E, s.h).xdd;
    Mat Ep_random(d.n - d.m, d.n);
    for (int i = 0; i < Ep_random.rows(); ++i)
      for (int j = 0; j < d.n; ++j) Ep_random(i, j) = N(rng);
    for (const Mat& Ep : {Mat(), Ep_random}) {
      const ReducedEquation R = reduced_equation(s.A, s.C, s.g, s.E, xdd, Ep);
      ASSERT_EQ(R.QC.rows(), d.n - d.m);
      ASSERT_EQ(R.QC.cols(), d.k);
      EXPECT_LT((R.QC * s.u - R.rhs).norm(), 1e-10 * (1.0 + R.rhs.norm() + R.QC.norm() * s.u.norm()));
      EXPECT_LT((R.Q - R.Ep * R.P).norm(), 1e-14 * (1.0 + R.Q.norm()));
    }
  }
}

TEST(ConstrainedRandom, MinimumNormTorqueIsTheSmallestRealisingTorque) {
  std::mt19937 rng(17);
  std::normal_distribution<double> N(0.0, 1.0);
  for (const Dims& d : kDims) {
    for (int trial = 0; trial < 10; ++trial) {
      const RandomSystem s = random_system(rng, d.n, d.m, d.k);
      const Vec xdd = constrained_accelerations(s.A, s.C, s.u, s.g, s.E, s.h).xdd;
      const Vec u = minimum_norm_torque(s.A, s.C, s.g, s.E, s.h, xdd);
      const ReducedEquation R = reduced_equation(s.A, s.C, s.g, s.E, xdd);
      const double scale = 1.0 + R.rhs.norm() + R.QC.norm() * u.norm();
      EXPECT_LT((R.QC * u - R.rhs).norm(), 1e-10 * scale);  // (3)
      // u realises xdd through (A11) (a round trip through an independent path).
      const Vec xdd_back = constrained_accelerations(s.A, s.C, u, s.g, s.E, s.h).xdd;
      EXPECT_LT((xdd_back - xdd).norm(), 1e-9 * (1.0 + xdd.norm()));
      // The minimum-norm solution of the underdetermined (3) by SVD (pseudo-inverse).
      const Eigen::JacobiSVD<Mat> svd(R.QC, Eigen::ComputeFullU | Eigen::ComputeFullV);
      const Vec u_svd = svd.solve(R.rhs);
      EXPECT_LT((u - u_svd).norm(), 1e-9 * (1.0 + u.norm()));
      // Every other solution u + N z (N spanning the null space of QC) is longer by |N z|^2.
      const int r = d.n - d.m, nullity = d.k - r;
      // The generating torque s.u is one solution of (3): with a null space it is
      // longer than u, without one (k = n - m) it is u (to rounding).
      if (nullity == 0) EXPECT_LT((u - s.u).norm(), 1e-9 * (1.0 + s.u.norm()));
      else EXPECT_LT(u.norm(), s.u.norm());
      if (nullity > 0) {
        const Mat Nz = svd.matrixV().rightCols(nullity);
        EXPECT_LT((R.QC * Nz).norm(), 1e-10 * (1.0 + R.QC.norm()));
        EXPECT_LT((Nz.transpose() * u).norm(), 1e-10 * (1.0 + u.norm()));  // u is orthogonal to the family
        for (int j = 0; j < 5; ++j) {
          Vec z(nullity);
          for (int i = 0; i < nullity; ++i) z[i] = N(rng);
          const Vec other = u + Nz * z;
          EXPECT_LT((R.QC * other - R.rhs).norm(), 1e-9 * scale);
          EXPECT_NEAR(other.squaredNorm(), u.squaredNorm() + z.squaredNorm(), 1e-9 * (1.0 + other.squaredNorm()));
          EXPECT_GT(other.norm(), u.norm());
        }
      }
    }
  }
}

TEST(ConstrainedEdgeCases, NoConstraintAndFullConstraint) {
  std::mt19937 rng(19);
  const RandomSystem s = random_system(rng, 4, 0, 4);
  const auto r = constrained_accelerations(s.A, s.C, s.u, s.g, Mat(0, 4), Vec(0));
  EXPECT_EQ(r.f.size(), 0);
  EXPECT_LT((s.A * r.xdd - s.C * s.u - s.g).norm(), 1e-12 * (1.0 + r.xdd.norm()) * s.A.norm());
  // m = 0, k = n, C invertible: the minimum-norm torque is C^-1 (A xdd - g).
  const Vec u = minimum_norm_torque(s.A, s.C, s.g, Mat(0, 4), Vec(0), r.xdd);
  EXPECT_LT((u - s.u).norm(), 1e-9 * (1.0 + s.u.norm()));
  // m = n: xdd is fixed by the constraint, every torque goes into f, the minimum is 0.
  const RandomSystem t = random_system(rng, 3, 3, 2);
  const auto rt = constrained_accelerations(t.A, t.C, t.u, t.g, t.E, t.h);
  const Vec ut = minimum_norm_torque(t.A, t.C, t.g, t.E, t.h, rt.xdd);
  EXPECT_EQ(ut.size(), 2);
  EXPECT_EQ(ut.norm(), 0.0);
  // k = 0 (a passive constrained system, e.g. the pendulum without a motor): (A11) still
  // holds; no torque can realise an acceleration unless n = m.
  const RandomSystem p = random_system(rng, 4, 2, 0);
  const auto rp = constrained_accelerations(p.A, p.C, p.u, p.g, p.E, p.h);
  Vec xp, fp;
  saddle_point(p, xp, fp);
  EXPECT_LT((rp.xdd - xp).norm(), 1e-10 * (1.0 + xp.norm() + fp.norm()));
  EXPECT_THROW(minimum_norm_torque(p.A, p.C, p.g, p.E, p.h, rp.xdd), InvalidArgument);
  const RandomSystem q = random_system(rng, 2, 2, 0);
  const auto rq = constrained_accelerations(q.A, q.C, q.u, q.g, q.E, q.h);
  EXPECT_EQ(minimum_norm_torque(q.A, q.C, q.g, q.E, q.h, rq.xdd).size(), 0);
}

// --- Errors ----------------------------------------------------------------------

template <class F>
void expect_invalid(const char* name, F&& f) {
  try {
    f();
    ADD_FAILURE() << "expected InvalidArgument on " << name;
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.name(), name) << e.what();
  }
}

TEST(ConstrainedErrors, RankDeficientAndInconsistentInputs) {
  std::mt19937 rng(23);
  const RandomSystem s = random_system(rng, 5, 2, 3);
  const Vec xdd = constrained_accelerations(s.A, s.C, s.u, s.g, s.E, s.h).xdd;
  Mat E_dup(2, 5);
  E_dup << s.E.row(0), 2.0 * s.E.row(0);  // dependent constraints
  expect_invalid("E", [&] { constrained_accelerations(s.A, s.C, s.u, s.g, E_dup, s.h); });
  expect_invalid("E", [&] { minimum_norm_torque(s.A, s.C, s.g, E_dup, s.h, xdd); });
  expect_invalid("E", [&] { complement_basis(E_dup); });
  expect_invalid("E", [&] { constrained_accelerations(s.A, s.C, s.u, s.g, Mat::Zero(1, 5), vec({0.0})); });
  expect_invalid("E", [&] { constrained_projector(s.A, Mat::Ones(6, 5)); });
  Mat A_indef = s.A;
  A_indef(0, 0) = -A_indef(0, 0) - 100.0;
  expect_invalid("A", [&] { constrained_accelerations(A_indef, s.C, s.u, s.g, s.E, s.h); });
  Mat A_sing = Mat::Zero(5, 5);
  A_sing.diagonal() << 1, 1, 1, 1, 0;
  expect_invalid("A", [&] { constrained_accelerations(A_sing, s.C, s.u, s.g, s.E, s.h); });
  Mat A_asym = s.A;
  A_asym(0, 1) += 1.0;
  expect_invalid("A", [&] { constrained_accelerations(A_asym, s.C, s.u, s.g, s.E, s.h); });
  // The acceleration violates h + E xdd = 0: no (u, f) produces it.
  Vec bad = xdd;
  bad += 1e-3 * s.E.row(0).transpose();
  expect_invalid("xdd", [&] { minimum_norm_torque(s.A, s.C, s.g, s.E, s.h, bad); });
  // Underactuated: k = 2 < n - m = 3, (27) is singular.
  expect_invalid("C", [&] { minimum_norm_torque(s.A, s.C.leftCols(2), s.g, s.E, s.h, xdd); });
  // k = n - m but two torques act through the same column: QC rank-deficient.
  Mat C_dep = s.C;
  C_dep.col(2) = C_dep.col(1);
  expect_invalid("C", [&] { minimum_norm_torque(s.A, C_dep, s.g, s.E, s.h, xdd); });
  // A completion that is not one: a row of E_p inside the row space of E.
  Mat Ep_bad = complement_basis(s.E);
  Ep_bad.row(0) = s.E.row(1);
  expect_invalid("E_p", [&] { reduced_equation(s.A, s.C, s.g, s.E, xdd, Ep_bad); });
  expect_invalid("E_p", [&] { reduced_equation(s.A, s.C, s.g, s.E, xdd, Mat::Ones(2, 5)); });
  // Sizes and finiteness.
  expect_invalid("u", [&] { constrained_accelerations(s.A, s.C, vec({1.0}), s.g, s.E, s.h); });
  expect_invalid("g", [&] { constrained_accelerations(s.A, s.C, s.u, vec({1.0}), s.E, s.h); });
  expect_invalid("h", [&] { constrained_accelerations(s.A, s.C, s.u, s.g, s.E, vec({1.0})); });
  expect_invalid("C", [&] { constrained_accelerations(s.A, Mat::Ones(4, 3), s.u, s.g, s.E, s.h); });
  expect_invalid("A", [&] { constrained_accelerations(Mat::Ones(5, 4), s.C, s.u, s.g, s.E, s.h); });
  expect_invalid("E", [&] { constrained_accelerations(s.A, s.C, s.u, s.g, Mat::Ones(2, 4), s.h); });
  Vec nan_g = s.g;
  nan_g[0] = std::nan("");
  expect_invalid("g", [&] { constrained_accelerations(s.A, s.C, s.u, nan_g, s.E, s.h); });
  expect_invalid("xdd", [&] { minimum_norm_torque(s.A, s.C, s.g, s.E, s.h, vec({1.0})); });
}

// --- Floor conditions (b.1)-(b.2) -------------------------------------------------

TEST(ConstrainedErrors, ExtremeScalesAreRejectedOrHandled) {
  // Found by the Python fuzz tests. A constraint row of 1e-270 is of full rank, but
  // E A^-1 E^T underflows to 0: every function that factors it must reject E, not return
  // inf or NaN.
  const Mat A = (Mat(2, 2) << 10.2, -1.16, -1.16, 6.2).finished();
  const Mat tiny = (Mat(1, 2) << 0.0, 8.8e-270).finished();
  expect_invalid("E", [&] { constrained_projector(A, tiny); });
  expect_invalid("E", [&] {
    constrained_accelerations(A, Mat::Zero(2, 0), Vec(0), vec({0.0, -1.0}), tiny, vec({0.0}));
  });
  // A row with entries from 1e-300 to 1e300: the completing basis is orthonormal and
  // orthogonal to E (its squared norm would overflow without the row scaling).
  const Mat wide = (Mat(1, 3) << 1e-300, 4.3e-26, 1e300).finished();
  const Mat Ep = complement_basis(wide);
  ASSERT_EQ(Ep.rows(), 2);
  EXPECT_LT((Ep * Ep.transpose() - Mat::Identity(2, 2)).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_LT((Ep * (wide / 1e300).transpose()).cwiseAbs().maxCoeff(), 1e-14);
  // A ~ 1e-150 and C ~ 1e300: Q C overflows; (3) is not returned with infinities.
  const Mat A1 = (Mat(1, 1) << 1e-150).finished(), C1 = (Mat(1, 2) << 1e300, -1e300).finished();
  expect_invalid("C", [&] { reduced_equation(A1, C1, vec({1e150}), Mat::Zero(0, 1), vec({0.5}), Mat()); });
}

TEST(FloorConditions, UnilateralForceAndFrictionCone) {
  // Two contacts: (fx, fy, fz) = (3, 4, 10) -> |ft| = 5; (1, 0, -2).
  const Vec f = vec({3.0, 4.0, 10.0, 1.0, 0.0, -2.0});
  const std::vector<FloorContact> c = {{2, {0, 1}}, {5, {3, 4}}};
  FloorCheck r = check_floor_conditions(f, c, 0.6);
  EXPECT_DOUBLE_EQ(r.tangential_force[0], 5.0);
  EXPECT_DOUBLE_EQ(r.friction_margin[0], 1.0);  // 0.6 * 10 - 5
  EXPECT_DOUBLE_EQ(r.normal_force[1], -2.0);
  EXPECT_FALSE(r.unilateral);                    // (b.1) fails on the second contact
  EXPECT_FALSE(r.friction);                      // 1 > 0.6 * (-2)
  r = check_floor_conditions(f, {c[0]}, 0.6);
  EXPECT_TRUE(r.ok());
  r = check_floor_conditions(f, {c[0]}, 0.4);     // 5 > 0.4 * 10
  EXPECT_TRUE(r.unilateral);
  EXPECT_FALSE(r.friction);
  EXPECT_DOUBLE_EQ(r.friction_margin[0], -1.0);
  expect_invalid("contacts", [&] { check_floor_conditions(f, {{6, {}}}, 0.5); });
  expect_invalid("contacts", [&] { check_floor_conditions(f, {{2, {2}}}, 0.5); });
  expect_invalid("contacts", [&] { check_floor_conditions(f, {{2, {0, 1, 3}}}, 0.5); });
  expect_invalid("mu", [&] { check_floor_conditions(f, c, -0.1); });
}

TEST(FloorConditions, PendulumPinForceIsTheReactionOfTheFloor) {
  // A pendulum hanging still (th = 0, u = 0): the pin carries the weight, f = (0, M g0).
  const Pendulum P;
  const auto r = constrained_accelerations(P.A(), P.C(), vec({0.0}), P.g(), P.E(0.0), P.h(0.0, 0.0));
  EXPECT_NEAR(r.f[1], P.M * P.g0, 1e-12);
  EXPECT_TRUE(check_floor_conditions(r.f, {{1, {0}}}, 0.0).ok());
}

}  // namespace
}  // namespace stridemap_test
