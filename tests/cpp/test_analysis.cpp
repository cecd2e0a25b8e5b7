/// @file
/// Analysis on top of the return maps: fixed-point solvers, linear stability,
/// discrete LQR and batch evaluation.
#include <gtest/gtest.h>

#include "fixtures.hpp"

#include <atomic>
#include <cmath>
#include <complex>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "stridemap/analysis/batch.hpp"
#include "stridemap/analysis/dlqr.hpp"
#include "stridemap/analysis/fixed_point.hpp"
#include "stridemap/analysis/return_map.hpp"
#include "stridemap/analysis/stability.hpp"
#include "stridemap/control/fixed_controls.hpp"
#include "stridemap/models/bounding.hpp"

namespace stridemap_test {
namespace {

using namespace stridemap;

std::shared_ptr<ReturnMap> bounding_map() {
  auto model = std::make_shared<Bounding>();
  auto policy = std::make_shared<FixedControls>(
      *model, std::vector<std::string>{"touchdown_anterior", "touchdown_posterior"},
      vec({0.2, 0.26}));
  return std::make_shared<ReturnMap>(model, policy, model->anterior_touchdown_section());
}

// --- Fixed points ---------------------------------------------------------------

/// A guess off the fixed point in every coordinate except the fixed speed.
Vec perturbed_guess() { return fixed_point() + vec({-0.001, 0.002, 0.0, -0.01, -0.05}); }

TEST(FixedPoint, GaussNewtonRecoversTheBoundingFixedPoint) {
  const auto map = bounding_map();
  Workspace ws;
  const FixedPointResult r = solve_fixed_point(*map, perturbed_guess(), map->alpha(), {},
                                               {fix_coordinate(2, 1.2)}, FixedPointOptions(), ws);
  // Converged to the requested tolerance (1e-8 on max |residual|).
  EXPECT_LE(r.residual, 1e-8);
  // The fixed points form a one-parameter (energy) family; fixing the speed
  // xd = 1.2 selects the given one. Residual 1e-8 with a Jacobian (DP - I,
  // fix row) of condition ~1e2 puts z within ~1e-6 of it.
  EXPECT_LT((r.z - fixed_point()).cwiseAbs().maxCoeff(), 1e-6) << (r.z - fixed_point()).transpose();
  EXPECT_NEAR(r.z[2], 1.2, 1e-8);  // the extra equation holds to the tolerance
  // The returned stride is the one from the solution, with its Jacobians.
  EXPECT_LT((r.stride.z - r.z).cwiseAbs().maxCoeff(), 1e-8);
  EXPECT_EQ(r.stride.jacobian.rows(), 5);
  EXPECT_EQ(r.stride.parameter_jacobian.cols(), map->num_alpha());
  EXPECT_EQ(r.alpha, map->alpha());  // no free parameters: alpha untouched
}

TEST(FixedPoint, BoundedSolverRecoversTheBoundingFixedPoint) {
  const auto map = bounding_map();
  Workspace ws;
  const Vec width = vec({0.01, 0.02, 0.05, 0.05, 0.3});
  const Vec lower = fixed_point() - width, upper = fixed_point() + width;
  const FixedPointResult r =
      solve_fixed_point_bounded(*map, perturbed_guess(), map->alpha(), {}, {fix_coordinate(2, 1.2)},
                                lower, upper, FixedPointOptions(), ws);
  // Same tolerances as for the Gauss-Newton solver.
  EXPECT_LE(r.residual, 1e-8);
  EXPECT_LT((r.z - fixed_point()).cwiseAbs().maxCoeff(), 1e-6) << (r.z - fixed_point()).transpose();
  EXPECT_TRUE(((r.z - lower).array() >= 0.0).all() && ((upper - r.z).array() >= 0.0).all());
}

TEST(FixedPoint, FreeParameterWithAFixedParameterEquationIsSolved) {
  // Free the posterior touchdown angle and pin it by an equation to its
  // current value: the solution must be the same fixed point.
  const auto map = bounding_map();
  Workspace ws;
  const int k = map->alpha_index("touchdown_posterior");
  Vec alpha0 = map->alpha();
  alpha0[k] = 0.262;  // the guess for the free parameter is off too
  const FixedPointResult r =
      solve_fixed_point(*map, perturbed_guess(), alpha0, {k},
                        {fix_coordinate(2, 1.2), fix_parameter(k, 0.26)}, FixedPointOptions(), ws);
  EXPECT_LE(r.residual, 1e-8);
  EXPECT_NEAR(r.alpha[k], 0.26, 1e-8);
  EXPECT_LT((r.z - fixed_point()).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(FixedPoint, InvalidArgumentsAreRejected) {
  const auto map = bounding_map();
  Workspace ws;
  EXPECT_THROW(solve_fixed_point(*map, vec({0.3, 0.0}), map->alpha(), {}, {}, FixedPointOptions(), ws),
               InvalidArgument);
  EXPECT_THROW(solve_fixed_point(*map, fixed_point(), map->alpha(), {99}, {}, FixedPointOptions(), ws),
               InvalidArgument);
  FixedPointOptions bad;
  bad.tolerance = 0.0;
  EXPECT_THROW(solve_fixed_point(*map, fixed_point(), map->alpha(), {}, {}, bad, ws), InvalidArgument);
  EXPECT_THROW(solve_fixed_point_bounded(*map, fixed_point(), map->alpha(), {}, {}, fixed_point(),
                                         fixed_point() - vec({1, 1, 1, 1, 1}), FixedPointOptions(), ws),
               InvalidArgument);  // lower > upper
}

/// Says stop once, at its first poll, like a single Ctrl-C (Python's signal flag is
/// consumed by the check that reports it); later polls let the computation go on.
struct StopOnce final : Interrupter {
  bool fired = false;
  bool interrupted() override { return !std::exchange(fired, true); }
};

TEST(FixedPoint, AnInterruptionStopsBothSolversAndLeavesTheWorkspaceUsable) {
  // Interrupted is not a failed stride: neither the Levenberg-Marquardt trials nor
  // NLopt's objective may take it for one and carry on (the interruption would be
  // lost, since it is reported once).
  const auto map = bounding_map();
  Workspace ws;
  StopOnce once;
  ws.set_interrupter(&once, 0.0);
  EXPECT_THROW(solve_fixed_point(*map, perturbed_guess(), map->alpha(), {}, {fix_coordinate(2, 1.2)},
                                 FixedPointOptions(), ws),
               Interrupted);
  once.fired = false;
  const Vec width = vec({0.01, 0.02, 0.05, 0.05, 0.3});
  EXPECT_THROW(solve_fixed_point_bounded(*map, perturbed_guess(), map->alpha(), {},
                                         {fix_coordinate(2, 1.2)}, fixed_point() - width,
                                         fixed_point() + width, FixedPointOptions(), ws),
               Interrupted);
  // Uninstalled, the same workspace gives the result of a fresh one, bitwise.
  ws.set_interrupter(nullptr);
  Workspace fresh;
  EXPECT_EQ(map->evaluate(fixed_point(), Derivatives::kState, ws).jacobian,
            map->evaluate(fixed_point(), Derivatives::kState, fresh).jacobian);
}

// --- Stability --------------------------------------------------------------------

TEST(Stability, KnownSpectrum) {
  // Upper triangular: the eigenvalues are the diagonal.
  Mat A(3, 3);
  A << 0.1, 5.0, -2.0,  //
      0.0, -0.5, 3.0,   //
      0.0, 0.0, 2.0;
  const StabilityReport r = analyze_stability(A);
  ASSERT_EQ(r.eigenvalues.size(), 3);
  // Sorted by decreasing modulus; a triangular matrix's eigenvalues are computed
  // to roundoff times its norm (~1e-15), 1e-12 is generous.
  EXPECT_NEAR(r.eigenvalues[0].real(), 2.0, 1e-12);
  EXPECT_NEAR(r.eigenvalues[1].real(), -0.5, 1e-12);
  EXPECT_NEAR(r.eigenvalues[2].real(), 0.1, 1e-12);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(r.eigenvalues[i].imag(), 0.0, 1e-12);
  EXPECT_NEAR(r.spectral_radius, 2.0, 1e-12);
  EXPECT_NEAR(r.abs_determinant, 0.1, 1e-12);  // |0.1 * -0.5 * 2|

  // A scaled rotation: eigenvalues 0.9 exp(+-0.3 i), |det| = 0.81.
  const double rho = 0.9, th = 0.3;
  Mat R(2, 2);
  R << rho * std::cos(th), -rho * std::sin(th), rho * std::sin(th), rho * std::cos(th);
  const StabilityReport c = analyze_stability(R);
  EXPECT_NEAR(c.spectral_radius, rho, 1e-14);
  EXPECT_NEAR(std::abs(c.eigenvalues[0].imag()), rho * std::sin(th), 1e-14);
  EXPECT_NEAR(c.eigenvalues[0].imag(), -c.eigenvalues[1].imag(), 1e-14);  // a conjugate pair
  EXPECT_NEAR(c.abs_determinant, rho * rho, 1e-14);
}

TEST(Stability, InvalidMatricesAreRejected) {
  EXPECT_THROW(analyze_stability(Mat(2, 3)), InvalidArgument);
  EXPECT_THROW(analyze_stability(Mat()), InvalidArgument);
  Mat A = Mat::Identity(2, 2);
  A(0, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(analyze_stability(A), InvalidArgument);
}

// --- Discrete LQR -------------------------------------------------------------------

TEST(Dlqr, ScalarRiccatiClosedForm) {
  // Scalar DARE p = a^2 p - a^2 b^2 p^2 / (r + b^2 p) + q, i.e.
  // b^2 p^2 + (r (1 - a^2) - q b^2) p - q r = 0, positive root; k = a b p / (r + b^2 p).
  const double a = 1.2, b = 0.5, q = 2.0, r = 0.3;
  const double c1 = r * (1.0 - a * a) - q * b * b;
  const double p = (-c1 + std::sqrt(c1 * c1 + 4.0 * b * b * q * r)) / (2.0 * b * b);
  const double k = a * b * p / (r + b * b * p);
  const DlqrResult res = dlqr(Mat::Constant(1, 1, a), Mat::Constant(1, 1, b), Mat::Constant(1, 1, q),
                              Mat::Constant(1, 1, r));
  // The doubling iteration converges quadratically to roundoff (its stopping
  // test is 1e-13 relative): 1e-10 relative is safe.
  EXPECT_NEAR(res.P(0, 0), p, 1e-10 * p);
  EXPECT_NEAR(res.K(0, 0), k, 1e-10 * k);
  EXPECT_NEAR(res.closed_loop_eigenvalues[0].real(), a - b * k, 1e-10);
  EXPECT_LT(std::abs(res.closed_loop_eigenvalues[0]), 1.0);
}

TEST(Dlqr, TwoByTwoSatisfiesTheRiccatiEquation) {
  Mat A(2, 2), B(2, 1), Q(2, 2), R(1, 1);
  A << 1.1, 0.3, 0.0, 0.9;  // one unstable mode, controllable through B
  B << 0.0, 1.0;
  Q << 1.0, 0.2, 0.2, 2.0;
  R << 0.5;
  const DlqrResult res = dlqr(A, B, Q, R);
  const Mat& P = res.P;
  const Mat S = R + B.transpose() * P * B;
  const Mat residual =
      A.transpose() * P * A - A.transpose() * P * B * S.inverse() * B.transpose() * P * A + Q - P;
  // Roundoff of a converged iteration on O(10) numbers: ~1e-14 |P|.
  EXPECT_LT(residual.norm(), 1e-10 * P.norm());
  EXPECT_LT((P - P.transpose()).norm(), 1e-12 * P.norm());  // symmetric
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Mat>(P).eigenvalues().minCoeff(), 0.0);  // Q > 0: P > 0
  // K = (R + B'PB)^-1 B'PA and the reported closed-loop eigenvalues are those of A - BK.
  EXPECT_LT((res.K - S.ldlt().solve(B.transpose() * P * A)).norm(), 1e-12 * res.K.norm());
  const Eigen::VectorXcd ev = Eigen::EigenSolver<Mat>(A - B * res.K).eigenvalues();
  ASSERT_EQ(res.closed_loop_eigenvalues.size(), 2);
  for (int i = 0; i < 2; ++i) {
    EXPECT_LT(std::abs(res.closed_loop_eigenvalues[i]), 1.0);
    double d = 1e300;
    for (int j = 0; j < 2; ++j) d = std::min(d, std::abs(res.closed_loop_eigenvalues[i] - ev[j]));
    EXPECT_LT(d, 1e-12);
  }
}

TEST(Dlqr, NonStabilisablePairThrowsConvergenceError) {
  // The unstable mode (eigenvalue 2) is not reachable from B.
  Mat A(2, 2), B(2, 1);
  A << 2.0, 0.0, 0.0, 0.5;
  B << 0.0, 1.0;
  EXPECT_THROW(dlqr(A, B, Mat::Identity(2, 2), Mat::Identity(1, 1)), ConvergenceError);
  // ... also when Q does not see the unstable mode.
  Mat Q = Mat::Zero(2, 2);
  Q(1, 1) = 1.0;
  EXPECT_THROW(dlqr(A, B, Q, Mat::Identity(1, 1)), ConvergenceError);
  // Scalar, no control at all.
  EXPECT_THROW(dlqr(Mat::Constant(1, 1, 2.0), Mat::Zero(1, 1), Mat::Identity(1, 1),
                    Mat::Identity(1, 1)),
               ConvergenceError);
}

TEST(Dlqr, InvalidArgumentsAreRejected) {
  const Mat A = Mat::Identity(2, 2), B = Mat::Ones(2, 1), Q = Mat::Identity(2, 2), R = Mat::Identity(1, 1);
  EXPECT_THROW(dlqr(Mat::Identity(2, 3), B, Q, R), InvalidArgument);
  EXPECT_THROW(dlqr(A, Mat::Ones(3, 1), Q, R), InvalidArgument);
  EXPECT_THROW(dlqr(A, B, Mat::Identity(3, 3), R), InvalidArgument);
  EXPECT_THROW(dlqr(A, B, Q, Mat::Identity(2, 2)), InvalidArgument);
  Mat Qn = Q;
  Qn(0, 1) = 1.0;  // not symmetric
  EXPECT_THROW(dlqr(A, B, Qn, R), InvalidArgument);
  EXPECT_THROW(dlqr(A, B, -Q, R), InvalidArgument);                       // Q < 0
  EXPECT_THROW(dlqr(A, B, Q, Mat::Zero(1, 1)), InvalidArgument);          // R not > 0
}

// --- Batch evaluation ------------------------------------------------------------------

/// Rows: the fixed point, two valid perturbations, a state outside the section,
/// a NaN row and a falling state.
Mat batch_rows() {
  Mat Z(6, 5);
  Z.row(0) = fixed_point().transpose();
  Z.row(1) = (fixed_point() + vec({-0.002, 0.0, 0.03, -0.05, -0.1})).transpose();
  Z.row(2) = (fixed_point() + vec({0.0, 0.0, -0.05, 0.0, 0.0})).transpose();
  Z.row(3) << 0.5, 0.0, 1.2, 0.0, 0.0;  // anterior hip above l0: invalid state
  Z.row(4) = fixed_point().transpose();
  Z(4, 3) = std::numeric_limits<double>::quiet_NaN();  // non-finite: InvalidArgument
  Z.row(5) << 0.30, 0.0, 0.5, -3.0, 0.0;  // falls
  return Z;
}

TEST(Batch, MatchesSerialEvaluationWithPerSampleStatus) {
  const auto map = bounding_map();
  const Mat Z = batch_rows();
  const std::vector<int> expect_status = {
      static_cast<int>(StrideStatus::kOk),           static_cast<int>(StrideStatus::kOk),
      static_cast<int>(StrideStatus::kOk),           static_cast<int>(StrideStatus::kInvalidState),
      static_cast<int>(StrideStatus::kInvalidState), static_cast<int>(StrideStatus::kFell)};
  Workspace ws;
  for (int threads : {1, 2}) {
    SCOPED_TRACE(std::to_string(threads) + " thread(s)");
    const BatchResult b = batch_evaluate(*map, Z, nullptr, true, threads);
    ASSERT_EQ(b.z.rows(), Z.rows());
    ASSERT_EQ(b.jacobians.cols(), 25);
    EXPECT_EQ(b.status, expect_status);
    for (Eigen::Index i = 0; i < Z.rows(); ++i) {
      SCOPED_TRACE("row " + std::to_string(i));
      const auto si = static_cast<std::size_t>(i);
      if (b.status[si] != static_cast<int>(StrideStatus::kOk)) {
        EXPECT_FALSE(b.message[si].empty());
        EXPECT_TRUE(b.z.row(i).array().isNaN().all());
        EXPECT_TRUE(std::isnan(b.period[i]));
        continue;
      }
      EXPECT_TRUE(b.message[si].empty());
      // Same computation, same inputs, its own workspace: bit-identical.
      const StrideEvaluation ev = map->evaluate(Z.row(i).transpose(), Derivatives::kState, ws);
      EXPECT_EQ(Vec(b.z.row(i).transpose()), ev.z);
      EXPECT_EQ(b.period[i], ev.period);
      Mat J(5, 5);
      for (int r = 0; r < 5; ++r) J.row(r) = b.jacobians.block(i, 5 * r, 1, 5);  // row-major
      EXPECT_EQ(J, ev.jacobian);
    }
  }
}

TEST(Batch, PerRowParameters) {
  const auto map = bounding_map();
  Mat Z(3, 5);
  for (int i = 0; i < 3; ++i) Z.row(i) = fixed_point().transpose();
  Mat alphas(3, map->num_alpha());
  for (int i = 0; i < 3; ++i) alphas.row(i) = map->alpha().transpose();
  const int k = map->alpha_index("touchdown_posterior");
  alphas(1, k) = 0.25;
  alphas(2, map->alpha_index("mass")) = -1.0;  // invalid parameter: a status, not an exception
  const BatchResult b = batch_evaluate(*map, Z, &alphas, false, 2);
  Workspace ws;
  EXPECT_EQ(b.status[0], static_cast<int>(StrideStatus::kOk));
  EXPECT_EQ(b.status[1], static_cast<int>(StrideStatus::kOk));
  EXPECT_EQ(b.status[2], static_cast<int>(StrideStatus::kInvalidParameter));
  EXPECT_NE(b.message[2].find("mass"), std::string::npos) << b.message[2];
  for (int i = 0; i < 2; ++i) {
    const StrideEvaluation ev =
        map->evaluate(fixed_point(), alphas.row(i).transpose(), Derivatives::kNone, ws);
    EXPECT_EQ(Vec(b.z.row(i).transpose()), ev.z);
  }
  EXPECT_EQ(b.jacobians.size(), 0);
}

TEST(Batch, CancelledBeforeStartMarksEverySample) {
  const auto map = bounding_map();
  const Mat Z = batch_rows().topRows(3);
  std::atomic<bool> cancel{true};
  const BatchResult b = batch_evaluate(*map, Z, nullptr, false, 2, &cancel);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(b.status[i], static_cast<int>(StrideStatus::kCancelled));
    EXPECT_EQ(b.message[i], "cancelled");
  }
}

TEST(Batch, InvalidShapesAreRejected) {
  const auto map = bounding_map();
  EXPECT_THROW(batch_evaluate(*map, Mat::Zero(2, 4), nullptr, false, 1), InvalidArgument);
  const Mat alphas = Mat::Zero(3, map->num_alpha());
  EXPECT_THROW(batch_evaluate(*map, Mat::Zero(2, 5), &alphas, false, 1), InvalidArgument);
  EXPECT_THROW(batch_evaluate(*map, Mat::Zero(2, 5), nullptr, false, -1), InvalidArgument);
}

}  // namespace
}  // namespace stridemap_test
