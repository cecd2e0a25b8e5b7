// minimize(): NLopt through the core, against closed forms, with every return-code path.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "stridemap/analysis/minimize.hpp"
#include "stridemap/core/errors.hpp"

namespace stridemap {
namespace {

// f(x) = sum_i (i + 1) (x_i - c_i)^2, minimum 0 at c (inside the bounds).
const Vec kCentre = (Vec(3) << 0.3, -0.2, 0.7).finished();

double quadratic(const Vec& x, Vec* g) {
  double f = 0.0;
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    const double d = x[i] - kCentre[i];
    f += double(i + 1) * d * d;
    if (g) (*g)[i] = 2.0 * double(i + 1) * d;
  }
  return f;
}

TEST(Minimize, DerivativeFreeAndGradientAlgorithmsFindTheClosedFormMinimum) {
  const Vec x0 = Vec::Constant(3, -0.5), lo = Vec::Constant(3, -1.0), hi = Vec::Constant(3, 1.0);
  for (const char* algorithm : {"LN_BOBYQA", "LN_SBPLX", "LD_SLSQP", "LD_MMA", "LD_LBFGS"}) {
    MinimizeOptions o;
    o.algorithm = algorithm;
    o.max_evaluations = 5000;
    o.xtol_rel = 1e-10;
    const MinimizeResult r = minimize(quadratic, x0, lo, hi, o);
    // xtol 1e-10 relative: the minimiser to 1e-6 absolute covers every algorithm's stopping
    // slack on this conditioning (1:3).
    EXPECT_LT((r.x - kCentre).cwiseAbs().maxCoeff(), 1e-6) << algorithm;
    EXPECT_GE(r.code, 1) << algorithm;
    EXPECT_LE(r.code, 6) << algorithm;
    EXPECT_EQ(static_cast<int>(r.history_f.size()), r.evaluations) << algorithm;
    EXPECT_DOUBLE_EQ(r.fun, quadratic(r.x, nullptr)) << algorithm;
  }
}

TEST(Minimize, TheMinimumOnABoundIsFound) {
  // The unconstrained minimum of x_0 lies above the upper bound 0.1: the answer is x_0 = 0.1.
  MinimizeOptions o;
  o.algorithm = "LD_SLSQP";
  o.xtol_rel = 1e-12;
  const Vec lo = Vec::Constant(3, -1.0), hi = (Vec(3) << 0.1, 1.0, 1.0).finished();
  const MinimizeResult r = minimize(quadratic, Vec::Zero(3), lo, hi, o);
  EXPECT_NEAR(r.x[0], 0.1, 1e-10);
  EXPECT_NEAR(r.fun, (0.3 - 0.1) * (0.3 - 0.1), 1e-10);
}

TEST(Minimize, MaxEvaluationsStopsWithItsCode) {
  MinimizeOptions o;
  o.max_evaluations = 7;
  const MinimizeResult r = minimize(quadratic, Vec::Constant(3, -0.9), Vec::Constant(3, -1.0),
                                    Vec::Constant(3, 1.0), o);
  EXPECT_EQ(r.code, 5);
  EXPECT_EQ(r.evaluations, 7);
}

TEST(Minimize, BadArgumentsAreNamed) {
  const Vec x0 = Vec::Zero(3), lo = Vec::Constant(3, -1.0), hi = Vec::Constant(3, 1.0);
  MinimizeOptions o;
  o.algorithm = "LN_NOSUCH";
  EXPECT_THROW(minimize(quadratic, x0, lo, hi, o), InvalidArgument);
  o = MinimizeOptions();
  o.max_evaluations = 0;
  EXPECT_THROW(minimize(quadratic, x0, lo, hi, o), InvalidArgument);
  o = MinimizeOptions();
  EXPECT_THROW(minimize(quadratic, x0, hi, lo, o), InvalidArgument);          // lower > upper
  EXPECT_THROW(minimize(quadratic, Vec::Zero(2), lo, hi, o), InvalidArgument);  // sizes
  EXPECT_THROW(minimize(quadratic, x0, lo, Vec::Constant(3, HUGE_VAL), o), InvalidArgument);
  EXPECT_FALSE(minimize_algorithm_known("LN_NOSUCH"));
  EXPECT_TRUE(minimize_algorithm_uses_gradient("LD_MMA"));
  EXPECT_FALSE(minimize_algorithm_uses_gradient("LN_BOBYQA"));
}

TEST(Minimize, AnObjectiveErrorIsRethrownAndANonFiniteValueIsRejected) {
  const Vec x0 = Vec::Zero(2), lo = Vec::Constant(2, -1.0), hi = Vec::Constant(2, 1.0);
  int calls = 0;
  auto throws = [&](const Vec&, Vec*) -> double {
    if (++calls == 3) throw std::domain_error("stride failed");
    return 1.0;
  };
  EXPECT_THROW(minimize(throws, x0, lo, hi, MinimizeOptions()), std::domain_error);
  EXPECT_EQ(calls, 3);  // NLopt stopped at the failing evaluation
  auto nan = [](const Vec&, Vec*) { return std::nan(""); };
  EXPECT_THROW(minimize(nan, x0, lo, hi, MinimizeOptions()), InvalidArgument);
}

TEST(Minimize, EveryCodeHasAMessage) {
  for (int c = -5; c <= 6; ++c) {
    if (c == 0) continue;
    EXPECT_EQ(nlopt_code_message(c).find("unknown"), std::string::npos) << c;
  }
  EXPECT_NE(nlopt_code_message(42).find("unknown"), std::string::npos);
}

// min x0 + x1 subject to x0^2 + x1^2 <= 1: the minimiser is -(1, 1)/sqrt(2), where the
// constraint is active, with value -sqrt(2) (Lagrange: the gradient (1, 1) is parallel to x).
double plane(const Vec& x, Vec* g) {
  if (g) *g = Vec::Ones(2);
  return x[0] + x[1];
}
double disc(const Vec& x, Vec* g) {
  if (g) *g = 2.0 * x;
  return x.squaredNorm() - 1.0;
}

TEST(Minimize, InequalityConstraintsGiveTheLagrangePoint) {
  for (const char* algorithm : {"LD_SLSQP", "LD_MMA", "LN_COBYLA"}) {
    MinimizeOptions o;
    o.algorithm = algorithm;
    o.max_evaluations = 4000;
    o.xtol_rel = 1e-10;
    const MinimizeResult r = minimize(plane, Vec::Zero(2), Vec::Constant(2, -2.0), Vec::Constant(2, 2.0), o,
                                      {disc}, 1e-10);
    // xtol 1e-10 and the constraint tolerance 1e-10: 1e-6 covers COBYLA's linear models.
    EXPECT_NEAR(r.x[0], -std::sqrt(0.5), 1e-6) << algorithm;
    EXPECT_NEAR(r.x[1], -std::sqrt(0.5), 1e-6) << algorithm;
    EXPECT_NEAR(r.fun, -std::sqrt(2.0), 1e-6) << algorithm;
    EXPECT_LE(r.max_constraint, 1e-8) << algorithm;
    EXPECT_NEAR(r.max_constraint, 0.0, 1e-6) << algorithm;   // active
    EXPECT_GT(r.constraint_evaluations, 0) << algorithm;
  }
}

TEST(Minimize, EpigraphFormSolvesAMinimax) {
  // min_x max((x - 1)^2, (x + 1)^2) over [-3, 3]: x = 0, value 1, where the max has a kink.
  // As min_{x,t} t with (x -+ 1)^2 - t <= 0 it is smooth, and SLSQP finds it to the tolerance.
  auto t_only = [](const Vec& y, Vec* g) {
    if (g) *g = (Vec(2) << 0.0, 1.0).finished();
    return y[1];
  };
  auto branch = [](double s) {
    return Objective([s](const Vec& y, Vec* g) {
      const double d = y[0] - s;
      if (g) *g = (Vec(2) << 2.0 * d, -1.0).finished();
      return d * d - y[1];
    });
  };
  MinimizeOptions o;
  o.algorithm = "LD_SLSQP";
  o.xtol_rel = 1e-12;
  o.max_evaluations = 500;
  const MinimizeResult r = minimize(t_only, (Vec(2) << 2.0, 10.0).finished(), (Vec(2) << -3.0, 0.0).finished(),
                                    (Vec(2) << 3.0, 20.0).finished(), o, {branch(1.0), branch(-1.0)}, 1e-12);
  EXPECT_NEAR(r.x[0], 0.0, 1e-8);
  EXPECT_NEAR(r.fun, 1.0, 1e-8);
}

TEST(Minimize, ConstraintsAreRefusedByAlgorithmsWithoutThem) {
  MinimizeOptions o;
  o.algorithm = "LN_BOBYQA";
  try {
    minimize(plane, Vec::Zero(2), Vec::Constant(2, -2.0), Vec::Constant(2, 2.0), o, {disc});
    FAIL() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("LN_BOBYQA"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("constraints"), std::string::npos) << e.what();
  }
  o.algorithm = "LD_SLSQP";
  EXPECT_THROW(minimize(plane, Vec::Zero(2), Vec::Constant(2, -2.0), Vec::Constant(2, 2.0), o, {disc}, 0.0),
               InvalidArgument);
  // A constraint that throws stops the optimiser and its exception comes out unchanged.
  auto bad = [](const Vec&, Vec*) -> double { throw std::runtime_error("constraint failed"); };
  EXPECT_THROW(minimize(plane, Vec::Zero(2), Vec::Constant(2, -2.0), Vec::Constant(2, 2.0), o, {bad}),
               std::runtime_error);
  auto nan = [](const Vec&, Vec* g) {
    if (g) g->setZero();
    return std::nan("");
  };
  EXPECT_THROW(minimize(plane, Vec::Zero(2), Vec::Constant(2, -2.0), Vec::Constant(2, 2.0), o, {nan}),
               InvalidArgument);
}

}  // namespace
}  // namespace stridemap
