/// @file
/// Return maps: energy conservation over a stride, the passive bounding fixed
/// point and the structure of its Jacobian, and every error path of
/// ReturnMap::evaluate.
#include <gtest/gtest.h>

#include "fixtures.hpp"

#include <cmath>
#include <limits>
#include <memory>
#include <string>

#include "deadline.hpp"
#include "stridemap/analysis/return_map.hpp"
#include "stridemap/analysis/stability.hpp"
#include "stridemap/hybrid/ballistic_flight.hpp"
#include "stridemap/control/fixed_controls.hpp"
#include "stridemap/models/bounding.hpp"
#include "stridemap/models/slip.hpp"

namespace stridemap_test {
namespace {

using namespace stridemap;

const IntegratorKind kIntegrators[] = {IntegratorKind::kCvodes, IntegratorKind::kArkode,
                                       IntegratorKind::kDop853};

struct BoundingMap {
  std::shared_ptr<Bounding> model = std::make_shared<Bounding>();
  std::shared_ptr<ReturnMap> map;
  explicit BoundingMap(SimulationOptions o = {}, bool apex = false) {
    auto policy = std::make_shared<FixedControls>(
        *model, std::vector<std::string>{"touchdown_anterior", "touchdown_posterior"},
        vec({0.2, 0.26}));
    map = std::make_shared<ReturnMap>(
        model, policy, apex ? model->apex_section() : model->anterior_touchdown_section(), o);
  }
};

struct SlipMap {
  std::shared_ptr<Slip> model = std::make_shared<Slip>();
  std::shared_ptr<ReturnMap> map;
  explicit SlipMap(SimulationOptions o = {}) {
    map = std::make_shared<ReturnMap>(
        model,
        std::make_shared<FixedControls>(*model, std::vector<std::string>{"touchdown_angle"},
                                        vec({0.3})),
        model->apex_section(), o);
  }
};

SimulationOptions with_integrator(IntegratorKind kind) {
  SimulationOptions o;
  o.integrator = kind;
  return o;
}

// --- Energy ------------------------------------------------------------------------

TEST(ReturnMapEnergy, SlipConservesEnergyOverAStride) {
  for (IntegratorKind kind : kIntegrators) {
    SCOPED_TRACE(integrator_name(kind));
    SlipMap s(with_integrator(kind));
    const Vec z = vec({1.0, 5.0});
    Workspace ws;
    const StrideEvaluation ev = s.map->evaluate(z, Derivatives::kNone, ws);
    ASSERT_TRUE(ev.simulation.reached_section);
    // Apex to apex: E = m xd^2 / 2 + m g y at both ends.
    const double m = 80.0, g = 9.81;
    const double E0 = 0.5 * m * z[1] * z[1] + m * g * z[0];
    const double E1 = 0.5 * m * ev.z[1] * ev.z[1] + m * g * ev.z[0];
    // Conservative model; the stance is integrated at rtol = 1e-10, so the
    // drift is ~1e-10 relative; 1e-9 leaves a margin of 10.
    EXPECT_NEAR(E1, E0, 1e-9 * E0);
    // The stride did something (it is not the identity).
    EXPECT_GT((ev.z - z).norm(), 1e-3);
    // Every event state has the same energy (in the phase it fired from).
    for (const auto& e : ev.simulation.events)
      EXPECT_NEAR(s.model->energy(e.from_phase, e.x, e.p), E0, 1e-9 * E0)
          << s.model->guard(e.guard).name() << " at t = " << e.t;
  }
}

TEST(ReturnMapEnergy, BoundingPassiveMapConservesEnergy) {
  for (IntegratorKind kind : kIntegrators) {
    SCOPED_TRACE(integrator_name(kind));
    BoundingMap b(with_integrator(kind));
    // A state off the fixed point, so that the check is not a tautology of P(z) = z.
    const Vec z = fixed_point() + vec({-0.002, 0.0, 0.03, -0.05, -0.1});
    Workspace ws;
    const StrideEvaluation ev = b.map->evaluate(z, Derivatives::kNone, ws);
    ASSERT_TRUE(ev.simulation.reached_section);
    // Energy at touchdown (leg at rest length: flight energy) at both ends.
    auto E = [&](const Vec& zz) {
      const Vec p = b.model->initial_p();
      return 0.5 * p[Bounding::kMass] * (zz[2] * zz[2] + zz[3] * zz[3]) +
             0.5 * p[Bounding::kInertia] * zz[4] * zz[4] +
             p[Bounding::kMass] * p[Bounding::kGravity] * zz[0];
    };
    // rtol = 1e-10 over ~5 phases: drift ~1e-10 relative; 1e-9 is the requirement.
    EXPECT_NEAR(E(ev.z), E(z), 1e-9 * E(z));
    for (const auto& e : ev.simulation.events)
      EXPECT_NEAR(b.model->energy(e.from_phase, e.x, e.p), E(z), 1e-9 * E(z))
          << b.model->guard(e.guard).name() << " at t = " << e.t;
  }
}

// --- The passive bounding fixed point -------------------------------------------------

TEST(BoundingFixedPoint, IsAFixedPointOfTheAnteriorTouchdownMap) {
  for (IntegratorKind kind : kIntegrators) {
    SCOPED_TRACE(integrator_name(kind));
    BoundingMap b(with_integrator(kind));
    Workspace ws;
    const StrideEvaluation ev = b.map->evaluate(fixed_point(), Derivatives::kNone, ws);
    // The fixed point is given to 15 digits and the map is integrated at
    // rtol = 1e-10: |P(z) - z| ~1e-10 expected, 1e-8 required.
    EXPECT_LT((ev.z - fixed_point()).cwiseAbs().maxCoeff(), 1e-8) << (ev.z - fixed_point()).transpose();
    // The stride: anterior stance, flight, posterior stance, flight, touchdown.
    const std::vector<int> expect{Bounding::kStanceA, Bounding::kFlight, Bounding::kStanceP,
                                  Bounding::kFlight};
    EXPECT_EQ(ev.simulation.phases, expect);
    EXPECT_GT(ev.period, 0.3);
    EXPECT_LT(ev.period, 0.45);
  }
}

TEST(BoundingFixedPoint, JacobianHasTheEnergyAndSectionEigenvalues) {
  for (IntegratorKind kind : kIntegrators) {
    SCOPED_TRACE(integrator_name(kind));
    BoundingMap b(with_integrator(kind));
    Workspace ws;
    const Vec z = fixed_point();
    const StrideEvaluation ev = b.map->evaluate(z, Derivatives::kState, ws);
    const Mat& DP = ev.jacobian;
    const Vec p = b.model->initial_p();
    const double m = p[Bounding::kMass], J = p[Bounding::kInertia], g = p[Bounding::kGravity];
    const double L = p[Bounding::kHipToCom];
    // Energy is conserved, E(P(z)) = E(z), so grad E is a left eigenvector of DP
    // with eigenvalue 1 (at any z); E(z) = m (xd^2 + yd^2)/2 + J thetad^2/2 + m g y.
    const Vec gradE = vec({m * g, 0.0, m * z[2], m * z[3], J * z[4]});
    // Sensitivities integrated at rtol 1e-10 with entries up to ~80: ~1e-8
    // relative to |grad E| |DP|; 1e-6 leaves a wide margin.
    EXPECT_LT((DP.transpose() * gradE - gradE).norm(), 1e-6 * gradE.norm() * DP.norm());
    // Every image lies on the touchdown surface y + L sin(theta) = l0 cos(gamma_a),
    // so n = (1, L cos(theta), 0, 0, 0) annihilates DP from the left (eigenvalue 0).
    const Vec n = vec({1.0, L * std::cos(ev.z[1]), 0.0, 0.0, 0.0});
    EXPECT_LT((DP.transpose() * n).norm(), 1e-6 * n.norm() * DP.norm());
    const StabilityReport rep = analyze_stability(DP);
    double dist1 = 1e300, dist0 = 1e300;
    for (Eigen::Index i = 0; i < rep.eigenvalues.size(); ++i) {
      dist1 = std::min(dist1, std::abs(rep.eigenvalues[i] - 1.0));
      dist0 = std::min(dist0, std::abs(rep.eigenvalues[i]));
    }
    // Eigenvalues of a non-normal 5x5 matrix with entries ~80 perturbed by
    // ~1e-8: a simple eigenvalue moves by ~kappa 1e-8; 1e-5 is generous.
    EXPECT_LT(dist1, 1e-5) << rep.eigenvalues.transpose();
    EXPECT_LT(dist0, 1e-5) << rep.eigenvalues.transpose();
  }
}

// --- Error paths --------------------------------------------------------------------

TEST(ReturnMapErrors, StateOutsideTheSectionRaisesInvalidStateError) {
  BoundingMap b;
  Workspace ws;
  // Anterior hip height y + L sin(theta) = 0.5 m > l0: no touchdown state.
  EXPECT_THROW(b.map->evaluate(vec({0.5, 0.0, 1.2, 0.0, 0.0}), Derivatives::kNone, ws),
               InvalidStateError);
  // ... or below the ground.
  EXPECT_THROW(b.map->evaluate(vec({-0.1, 0.0, 1.2, 0.0, 0.0}), Derivatives::kNone, ws),
               InvalidStateError);
  SlipMap s;
  EXPECT_THROW(s.map->evaluate(vec({-1.0, 5.0}), Derivatives::kState, ws), InvalidStateError);
  try {
    b.map->evaluate(vec({0.5, 0.0, 1.2, 0.0, 0.0}), Derivatives::kNone, ws);
  } catch (const StrideError& e) {
    EXPECT_EQ(e.status(), StrideStatus::kInvalidState);
  }
}

TEST(ReturnMapErrors, NonFiniteInputRaisesInvalidArgument) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  BoundingMap b;
  Workspace ws;
  Vec z = fixed_point();
  z[3] = nan;
  EXPECT_THROW(b.map->evaluate(z, Derivatives::kNone, ws), InvalidArgument);
  z[3] = inf;
  EXPECT_THROW(b.map->evaluate(z, Derivatives::kState, ws), InvalidArgument);
  Vec alpha = b.map->alpha();
  alpha[b.map->alpha_index("touchdown_posterior")] = nan;
  try {
    b.map->evaluate(fixed_point(), alpha, Derivatives::kNone, ws);
    ADD_FAILURE() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.name(), "touchdown_posterior");  // names the offending parameter
  }
}

TEST(ReturnMapErrors, WrongSizesRaiseInvalidArgument) {
  BoundingMap b;
  Workspace ws;
  EXPECT_THROW(b.map->evaluate(vec({0.32, 0.0, 1.2, 0.0}), Derivatives::kNone, ws), InvalidArgument);
  EXPECT_THROW(b.map->evaluate(Vec(), Derivatives::kNone, ws), InvalidArgument);
  EXPECT_THROW(b.map->evaluate(fixed_point(), vec({1.0, 2.0}), Derivatives::kNone, ws),
               InvalidArgument);
  SlipMap s;
  EXPECT_THROW(s.map->evaluate(vec({1.0, 5.0, 0.0}), Derivatives::kNone, ws), InvalidArgument);
}

TEST(ReturnMapErrors, InvalidPhysicalParameterRaisesInvalidArgumentNamingIt) {
  BoundingMap b;
  Workspace ws;
  Vec alpha = b.map->alpha();
  alpha[b.map->alpha_index("stiffness")] = -1.0;
  try {
    b.map->evaluate(fixed_point(), alpha, Derivatives::kNone, ws);
    ADD_FAILURE() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.name(), "stiffness");
  }
  EXPECT_THROW(b.map->alpha_index("no_such_parameter"), InvalidArgument);
}

TEST(ReturnMapErrors, FallingStateRaisesFallError) {
  {
    // SLIP apex below the touchdown height l0 cos(gamma): the leg never
    // touches down and the mass falls to the ground in flight.
    SlipMap s;
    Workspace ws;
    try {
      s.map->evaluate(vec({0.5, 5.0}), Derivatives::kState, ws);
      ADD_FAILURE() << "no exception";
    } catch (const FallError& e) {
      EXPECT_EQ(e.status(), StrideStatus::kFell);
      EXPECT_EQ(e.phase(), "flight");
      // Falls from 0.5 m: t = sqrt(2 0.5 / g) (closed-form root).
      EXPECT_NEAR(e.time(), std::sqrt(1.0 / 9.81), 1e-9);
    }
  }
  {
    // Bounding touching down at 3 m/s downwards: the posterior hip hits the ground.
    BoundingMap b;
    Workspace ws;
    try {
      b.map->evaluate(vec({0.30, 0.0, 0.5, -3.0, 0.0}), Derivatives::kNone, ws);
      ADD_FAILURE() << "no exception";
    } catch (const FallError& e) {
      EXPECT_EQ(e.status(), StrideStatus::kFell);
      EXPECT_FALSE(e.phase().empty());
      EXPECT_GT(e.time(), 0.0);
    }
  }
}

/// Evaluates under a deadline (an ODE phase that times out could otherwise
/// hang the suite) and returns the simulation.
SimulationResult evaluate_guarded(const ReturnMap& map, const Vec& z) {
  return with_deadline([&] {
    Workspace ws;
    return map.evaluate(z, Derivatives::kNone, ws).simulation;
  });
}

TEST(ReturnMapErrors, ShortMaxPhaseTimeRaisesNoTouchdownError) {
  // SLIP: from the apex y = 1 the flight to touchdown (y = cos 0.3) takes 0.095 s.
  SimulationOptions o;
  o.max_phase_time = 0.05;
  SlipMap s(o);
  try {
    evaluate_guarded(*s.map, vec({1.0, 5.0}));
    ADD_FAILURE() << "no exception";
  } catch (const NoTouchdownError& e) {
    EXPECT_EQ(e.status(), StrideStatus::kNoTouchdown);
    EXPECT_EQ(e.phase(), "flight");
  }
  // Bounding apex map: the first flight (apex to anterior touchdown) lasts ~5 ms.
  o.max_phase_time = 0.002;
  BoundingMap b(o, true);
  EXPECT_THROW(evaluate_guarded(*b.map, vec({0.323086251676543, 0.0, 1.2, -4.68564862065332})),
               NoTouchdownError);
}

TEST(ReturnMapErrors, ShortMaxPhaseTimeRaisesNoLiftoffError) {
  for (IntegratorKind kind : kIntegrators) {
    SCOPED_TRACE(integrator_name(kind));
    // SLIP: flight 0.095 s, stance ~0.15 s (an ODE phase).
    SimulationOptions o = with_integrator(kind);
    o.max_phase_time = 0.12;
    SlipMap s(o);
    try {
      evaluate_guarded(*s.map, vec({1.0, 5.0}));
      ADD_FAILURE() << "no exception";
    } catch (const NoLiftoffError& e) {
      EXPECT_EQ(e.status(), StrideStatus::kNoLiftoff);
      EXPECT_EQ(e.phase(), "stance");
      EXPECT_NEAR(e.time(), 0.0954238475317159 + 0.12, 1e-6);  // touchdown time + max_phase_time
    } catch (const std::exception& e) {
      ADD_FAILURE() << "unexpected exception: " << e.what();
    }
    // Bounding: the anterior stance at the fixed point lasts 0.128 s.
    o.max_phase_time = 0.1;
    BoundingMap b(o);
    try {
      evaluate_guarded(*b.map, fixed_point());
      ADD_FAILURE() << "no exception";
    } catch (const NoLiftoffError& e) {
      EXPECT_EQ(e.phase(), "stance_anterior");
    } catch (const std::exception& e) {
      ADD_FAILURE() << "unexpected exception: " << e.what();
    }
  }
}

TEST(ReturnMapErrors, ZeroLegLengthRaisesATypedFallError) {
  // A stance state whose anterior hip is exactly at its toe (leg length 0, the
  // hip on the ground): the stride has fallen; like every stride failure it
  // must be reported as the matching StrideError subclass (errors.hpp), here
  // FallError, with the phase in which it happened.
  auto model = std::make_shared<Bounding>();
  Vec p = model->initial_p();
  const double L = p[Bounding::kHipToCom];
  p[Bounding::kToeA] = L;
  p[Bounding::kHadA] = 1.0;
  const Vec x = vec({0.0, 0.0, 0.0, 0.5, -0.5, 0.0});
  SimulationOptions o;
  Workspace ws;
  try {
    // Fails on entering the phase (no integration), so no deadline is needed.
    simulate(*model, nullptr, nullptr, Bounding::kStanceA, x, p, nullptr, 1.0, o, ws);
    ADD_FAILURE() << "no exception";
  } catch (const FallError& e) {
    EXPECT_EQ(e.phase(), "stance_anterior");
  } catch (const StrideError& e) {
    ADD_FAILURE() << "status " << status_name(e.status()) << " but not a FallError (phase '"
                  << e.phase() << "'): " << e.what();
  }
}

TEST(ReturnMapErrors, TooManyEventsRaiseSectionNotReachedError) {
  // An elastic bouncing ball with no section and a far final time keeps
  // bouncing: after max_events events the run gives up. (The closed-form flight
  // is used; no ODE phase is involved.)
  struct Ball final : HybridSystem {
    struct Impact final : Guard {
      Impact() : Guard("impact", CrossingDirection::kDecreasing) {}
      double value(const CRef& x, const CRef&) const override { return x[1]; }
      void gradient(const CRef&, const CRef&, VRef hx, VRef hp) const override {
        hx.setZero();
        hp.setZero();
        hx[1] = 1.0;
      }
      int target_phase(int) const override { return 0; }
      void reset(const CRef& x, const CRef& p, VRef xp, VRef pp) const override {
        xp = x;
        xp[3] = -x[3];
        pp = p;
      }
    };
    Ball() {
      set_states({"x", "y", "xd", "yd"});
      set_parameters({"gravity"}, Vec::Constant(1, 9.81));
      set_internal({}, Vec());
      add_guard(std::make_unique<Impact>());
      add_phase(std::make_unique<BallisticFlight>(
          "flight", std::vector<int>{0}, 2, 0,
          [](const Guard&, const CRef&, const CRef& p, double) { return p[0]; }));
    }
    std::string name() const override { return "Ball"; }
  } ball;
  SimulationOptions o;
  o.max_events = 5;
  Workspace ws;
  EXPECT_THROW(simulate(ball, nullptr, nullptr, 0, vec({0.0, 1.0, 0.0, 0.0}), ball.initial_p(),
                        nullptr, 100.0, o, ws),
               SectionNotReachedError);
}

TEST(ReturnMapErrors, InvalidOptionsRaiseInvalidArgument) {
  auto model = std::make_shared<Slip>();
  SimulationOptions o;
  o.rtol = 0.0;
  EXPECT_THROW(ReturnMap(model, nullptr, model->apex_section(), o), InvalidArgument);
  o = SimulationOptions();
  o.max_phase_time = -1.0;
  EXPECT_THROW(ReturnMap(model, nullptr, model->apex_section(), o), InvalidArgument);
  EXPECT_THROW(ReturnMap(nullptr, nullptr, model->apex_section()), InvalidArgument);
  EXPECT_THROW(ReturnMap(model, nullptr, nullptr), InvalidArgument);
}

// --- Confirmation of failed strides -------------------------------------------------

TEST(FailureConfirmation, TheConfirmingRunHasTighterTolerancesOrTheOtherBackend) {
  auto model = std::make_shared<Slip>();
  SimulationOptions o;
  o.rtol = 1e-10;
  o.atol = 1e-9;
  const ReturnMap tighter(model, nullptr, model->apex_section(), o);
  EXPECT_EQ(tighter.confirmation_options().integrator, IntegratorKind::kDop853);
  EXPECT_DOUBLE_EQ(tighter.confirmation_options().rtol, 1e-12);
  EXPECT_DOUBLE_EQ(tighter.confirmation_options().atol, 1e-11);
  EXPECT_EQ(tighter.confirmation_options().confirm_failures, FailureCheck::kNone);
  o.rtol = o.atol = 1e-12;  // floored at 1e-13
  EXPECT_DOUBLE_EQ(ReturnMap(model, nullptr, model->apex_section(), o).confirmation_options().rtol, 1e-13);
  o.rtol = o.atol = 1e-14;  // already below the floor: unchanged
  EXPECT_DOUBLE_EQ(ReturnMap(model, nullptr, model->apex_section(), o).confirmation_options().rtol, 1e-14);
  o.confirm_failures = FailureCheck::kOtherBackend;
  for (IntegratorKind kind : kIntegrators) {
    o.integrator = kind;
    const ReturnMap m(model, nullptr, model->apex_section(), o);
    EXPECT_EQ(m.confirmation_options().integrator,
              kind == IntegratorKind::kDop853 ? IntegratorKind::kCvodes : IntegratorKind::kDop853);
    EXPECT_EQ(m.confirmation_options().rtol, o.rtol);
  }
}

TEST(FailureConfirmation, AFallThatBothRunsSeeIsReportedAsConfirmed) {
  // The bounding stride of FallingStateRaisesFallError: the posterior hip hits the
  // ground in every run; the confirmed error names both runs.
  for (FailureCheck check : {FailureCheck::kTighter, FailureCheck::kOtherBackend}) {
    SimulationOptions o;
    o.confirm_failures = check;
    BoundingMap b(o);
    Workspace ws;
    try {
      b.map->evaluate(vec({0.30, 0.0, 0.5, -3.0, 0.0}), Derivatives::kNone, ws);
      ADD_FAILURE() << "no exception";
    } catch (const FallError& e) {
      EXPECT_EQ(e.status(), StrideStatus::kFell);
      const std::string what = e.what();
      EXPECT_NE(what.find(check == FailureCheck::kTighter ? "confirmed by dop853 at rtol 1e-12"
                                                          : "confirmed by cvodes at rtol 1e-10"),
                std::string::npos)
          << what;
      EXPECT_NE(what.find("the first run, dop853 at rtol 1e-10: fell in phase"), std::string::npos) << what;
    }
  }
  // With max_steps = 10 the first run (1e-10) reaches the fall and the confirming run
  // (1e-12, more steps) runs out of steps: the fall is reported, not the integrator's
  // failure, and the note says what the confirming run saw.
  {
    SimulationOptions o;
    o.max_steps = 10;
    BoundingMap b(o);
    Workspace ws;
    try {
      b.map->evaluate(vec({0.30, 0.0, 0.5, -3.0, 0.0}), Derivatives::kNone, ws);
      ADD_FAILURE() << "no exception";
    } catch (const FallError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("seen by dop853 at rtol 1e-10; the confirming run, dop853 at rtol 1e-12: "
                          "integrator_failure"),
                std::string::npos)
          << what;
    }
  }
  // Without confirmation the first failure is reported as it is.
  SimulationOptions o;
  o.confirm_failures = FailureCheck::kNone;
  BoundingMap b(o);
  Workspace ws;
  try {
    b.map->evaluate(vec({0.30, 0.0, 0.5, -3.0, 0.0}), Derivatives::kNone, ws);
    ADD_FAILURE() << "no exception";
  } catch (const FallError& e) {
    EXPECT_EQ(std::string(e.what()).find("confirmed"), std::string::npos);
  }
}

TEST(FailureConfirmation, AFailureOfTheFirstRunAloneIsRefutedAndTheConfirmingStrideReturned) {
  // CVODES needs ~80 steps per bounding stance at 1e-10, the native backend ~11: with
  // max_steps = 40 the CVODES run fails ("more than max_steps") and the confirming
  // native run completes. The result is the native run's stride, bit for bit, with
  // its Jacobian.
  SimulationOptions o;
  o.integrator = IntegratorKind::kCvodes;
  o.max_steps = 40;
  o.confirm_failures = FailureCheck::kOtherBackend;
  BoundingMap b(o);
  SimulationOptions native = o;
  native.integrator = IntegratorKind::kDop853;
  native.confirm_failures = FailureCheck::kNone;
  BoundingMap ref(native);
  SimulationOptions alone = o;
  alone.confirm_failures = FailureCheck::kNone;
  BoundingMap first(alone);
  Workspace ws;
  const Vec z = fixed_point();
  EXPECT_THROW(first.map->evaluate(z, Derivatives::kState, ws), IntegratorError);
  const StrideEvaluation e = b.map->evaluate(z, Derivatives::kState, ws);
  const StrideEvaluation r = ref.map->evaluate(z, Derivatives::kState, ws);
  EXPECT_TRUE(e.failure_refuted);
  EXPECT_FALSE(r.failure_refuted);
  EXPECT_EQ(e.z, r.z);
  EXPECT_EQ(e.jacobian, r.jacobian);
  EXPECT_EQ(e.period, r.period);
}

}  // namespace
}  // namespace stridemap_test
