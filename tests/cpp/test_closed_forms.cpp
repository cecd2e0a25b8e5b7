/// @file
/// The hybrid simulator against closed-form solutions: ballistic flight, a
/// linear spring-mass, a bouncing ball over many bounces, guards at a phase's
/// stop time, at the start of a phase and touching zero tangentially, guards of
/// every crossing direction, and two guards firing at the same instant.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "deadline.hpp"
#include "stridemap/hybrid/simulator.hpp"
#include "test_systems.hpp"

namespace stridemap_test {
namespace {

using stridemap::IntegratorKind;
using stridemap::SimulationOptions;
using stridemap::SimulationResult;
using stridemap::Workspace;

constexpr double kInf = std::numeric_limits<double>::infinity();

/// The three ways a free-fall phase is advanced.
enum class Flow { kClosedForm, kCvodes, kArkode, kDop853 };
const Flow kAllFlows[] = {Flow::kClosedForm, Flow::kCvodes, Flow::kArkode, Flow::kDop853};
const IntegratorKind kIntegrators[] = {IntegratorKind::kCvodes, IntegratorKind::kArkode,
                                       IntegratorKind::kDop853};
using stridemap::integrator_name;

const char* flow_name(Flow f) {
  return f == Flow::kClosedForm ? "closed form"
         : f == Flow::kCvodes   ? "cvodes"
         : f == Flow::kArkode   ? "arkode"
                                : "dop853";
}

SimulationOptions tight(Flow f) {
  SimulationOptions o;
  o.integrator = f == Flow::kArkode   ? IntegratorKind::kArkode
                 : f == Flow::kDop853 ? IntegratorKind::kDop853
                                      : IntegratorKind::kCvodes;
  o.rtol = 1e-12;
  o.atol = 1e-12;
  o.max_phase_time = 20.0;
  return o;
}

SimulationResult run(const HybridSystem& sys, const Vec& x0, double t_final,
                     const SimulationOptions& opt, const Mat* S0 = nullptr, int phase0 = 0) {
  // Under a deadline: a simulation that never returns fails the test instead
  // of hanging the suite.
  return with_deadline([&] {
    Workspace ws;
    return stridemap::simulate(sys, nullptr, nullptr, phase0, x0, sys.initial_p(), S0, t_final,
                               opt, ws);
  });
}

Vec vec4(double a, double b, double c, double d) {
  Vec v(4);
  v << a, b, c, d;
  return v;
}

// --- Reaching the final time ---------------------------------------------------

TEST(FinalTime, OdePhaseReturnsAtTheFinalTime) {
  // The simplest use of simulate(): integrate an ODE phase up to t_final. It
  // must return with t = t_final, whether or not a trajectory is recorded (the
  // backends are then driven in normal or in one-step mode).
  const double T = 1.0;
  for (IntegratorKind kind : kIntegrators) {
    for (bool record : {false, true}) {
      SCOPED_TRACE(std::string(integrator_name(kind)) + (record ? ", recording" : ", not recording"));
      SpringMass sys(1.0, 4.0, 10.0);  // the touch guard h = x + 10 never fires
      Vec x0(2);
      x0 << 0.5, 0.0;
      SimulationOptions o;
      o.integrator = kind;
      try {
        const SimulationResult r = with_deadline([&] {
          Workspace ws;
          stridemap::Trajectory traj;
          return stridemap::simulate(sys, nullptr, nullptr, 0, x0, sys.initial_p(), nullptr, T, o,
                                     ws, record ? &traj : nullptr);
        });
        EXPECT_FALSE(r.reached_section);
        EXPECT_EQ(r.t, T);
        // x = 0.5 cos(2 t) at rtol = 1e-10: global error ~1e-10.
        EXPECT_NEAR(r.x[0], 0.5 * std::cos(2.0 * T), 1e-8);
      } catch (const DeadlineExceeded& e) {
        ADD_FAILURE() << e.what();
      }
    }
  }
}

// --- Ballistic flight -------------------------------------------------------

TEST(BallisticFlight, FlowMatchesClosedForm) {
  const double g = 9.81;
  BouncingBall ball(true, g);
  const Phase& ph = ball.phase(BouncingBall::kFlight);
  ASSERT_TRUE(ph.has_closed_form());
  const Vec x0 = vec4(-0.4, 7.0, 1.3, 2.5);
  const Vec p = ball.initial_p();
  for (double t : {0.0, 0.1, 0.37, 1.0}) {
    Vec x(4);
    ph.flow(t, x0, p, x);
    const Vec expect = vec4(x0[0] + x0[2] * t, x0[1] + x0[3] * t - 0.5 * g * t * t, x0[2],
                            x0[3] - g * t);
    // A handful of floating-point operations on O(10) numbers: a few ulps.
    EXPECT_LT((x - expect).cwiseAbs().maxCoeff(), 1e-14) << "t = " << t;
    // Closed-form flow Jacobians: dx/dx0 = [[I, t I], [0, I]], dx/dg = (0, -t^2/2, 0, -t).
    Mat dx0(4, 4), dp(4, 2);
    ph.flow_jacobians(t, x0, p, dx0, dp);
    Mat ex = Mat::Identity(4, 4);
    ex(0, 2) = ex(1, 3) = t;
    Mat ep = Mat::Zero(4, 2);
    ep(1, BouncingBall::kGravity) = -0.5 * t * t;
    ep(3, BouncingBall::kGravity) = -t;
    // Exact formulas: equality up to one rounding.
    EXPECT_LT((dx0 - ex).cwiseAbs().maxCoeff(), 1e-15) << "t = " << t;
    EXPECT_LT((dp - ep).cwiseAbs().maxCoeff(), 1e-15) << "t = " << t;
  }
}

TEST(BallisticFlight, SimulationMatchesClosedFormInEveryBackend) {
  const double g = 9.81, T = 0.8;
  const Vec x0 = vec4(0.2, 10.0, 1.5, 3.0);  // far above the ground: no impact before T
  const Vec expect = vec4(x0[0] + x0[2] * T, x0[1] + x0[3] * T - 0.5 * g * T * T, x0[2],
                          x0[3] - g * T);
  for (Flow f : kAllFlows) {
    SCOPED_TRACE(flow_name(f));
    BouncingBall ball(f == Flow::kClosedForm, g);
    Mat S0 = Mat::Identity(6, 6);
    const SimulationResult r = run(ball, x0, T, tight(f), &S0);
    EXPECT_FALSE(r.reached_section);
    EXPECT_TRUE(r.events.empty());
    EXPECT_DOUBLE_EQ(r.t, T);
    // The flow is quadratic in t: the closed form is exact to rounding, and both
    // integrators (order >= 2) integrate it to roundoff, far below rtol 1e-12.
    EXPECT_LT((r.x - expect).cwiseAbs().maxCoeff(), 1e-11);
    // Sensitivities: [[I, T I], [0, I]] in x, (0, -T^2/2, 0, -T) in g, 0 in e.
    Mat ex = Mat::Identity(4, 6);
    ex(0, 2) = ex(1, 3) = T;
    ex(1, 4) = -0.5 * T * T;
    ex(3, 4) = -T;
    // Linear variational equation with constant coefficients: exact up to the
    // integrators' roundoff (tolerance as for the state).
    EXPECT_LT((r.S.topRows(4) - ex).cwiseAbs().maxCoeff(), 1e-11);
  }
}

// --- Linear spring-mass -------------------------------------------------------

TEST(SpringMass, OdePhaseMatchesHarmonicSolution) {
  const double m = 2.0, k = 50.0, w = std::sqrt(k / m);  // w = 5 rad/s, period 1.26 s
  const double x0 = 0.3, v0 = -0.7, T = 3.0;              // ~2.4 periods
  SpringMass sys(m, k, 10.0);                            // the touch guard h = x + 10 never fires
  Vec s0(2);
  s0 << x0, v0;
  const double c = std::cos(w * T), s = std::sin(w * T);
  Vec expect(2);
  expect << x0 * c + v0 / w * s, -x0 * w * s + v0 * c;
  for (IntegratorKind kind : kIntegrators) {
    SCOPED_TRACE(integrator_name(kind));
    SimulationOptions o;
    o.integrator = kind;
    o.rtol = 1e-12;
    o.atol = 1e-12;
    Mat S0 = Mat::Identity(5, 5);
    const SimulationResult r = run(sys, s0, T, o, &S0);
    EXPECT_TRUE(r.events.empty());
    // Global error of a tolerance-1e-12 integration over ~15 radians of an
    // oscillator with amplitude 0.3: ~1e-11 expected, 1e-8 is the requirement.
    EXPECT_NEAR(r.x[0], expect[0], 1e-8);
    EXPECT_NEAR(r.x[1], expect[1], 1e-8 * w);
    // The state-transition matrix [[cos, sin/w], [-w sin, cos]] (same error budget).
    Mat phi(2, 2);
    phi << c, s / w, -w * s, c;
    EXPECT_LT((r.S.topLeftCorner(2, 2) - phi).cwiseAbs().maxCoeff(), 1e-8 * w);
    // Energy conservation of the exact flow, to the integration tolerance.
    EXPECT_NEAR(sys.energy(0, r.x, sys.initial_p()), sys.energy(0, s0, sys.initial_p()),
                1e-8 * sys.energy(0, s0, sys.initial_p()));
  }
}

// --- Bouncing ball ------------------------------------------------------------

/// Impact times of a ball dropped from rest at height y0: t_1 = sqrt(2 y0 / g),
/// t_{k+1} = t_k + 2 e^k v_1 / g with v_1 = g t_1 (a geometric series).
std::vector<double> impact_times(double y0, double g, double e, int n) {
  std::vector<double> t(static_cast<std::size_t>(n));
  const double t1 = std::sqrt(2.0 * y0 / g), v1 = g * t1;
  t[0] = t1;
  for (int k = 1; k < n; ++k)
    t[static_cast<std::size_t>(k)] = t[static_cast<std::size_t>(k - 1)] + 2.0 * std::pow(e, k) * v1 / g;
  return t;
}

TEST(BouncingBall, ImpactTimesFollowTheGeometricSeries) {
  const double g = 9.81, e = 0.9, y0 = 1.0;
  const int n = 10;
  const std::vector<double> t = impact_times(y0, g, e, n);
  const double T = t[n - 1] + 0.5 * (t[n - 1] - t[n - 2]) * e;  // between bounces 10 and 11
  for (Flow f : kAllFlows) {
    SCOPED_TRACE(flow_name(f));
    BouncingBall ball(f == Flow::kClosedForm, g, e);
    const SimulationResult r = run(ball, vec4(0.0, y0, 0.4, 0.0), T, tight(f));
    ASSERT_EQ(r.events.size(), static_cast<std::size_t>(n));
    const double v1 = g * t[0];
    for (int k = 0; k < n; ++k) {
      const auto& ev = r.events[static_cast<std::size_t>(k)];
      EXPECT_EQ(ev.guard, BouncingBall::kImpact);
      EXPECT_EQ(ev.from_phase, BouncingBall::kFlight);
      EXPECT_EQ(ev.to_phase, BouncingBall::kFlight);
      // Event location: the closed form solves a quadratic to ~1e-15; the ODE
      // backends locate roots to ~1e-14 s at rtol 1e-12, and the error of each
      // flight (O(rtol)) accumulates over 10 bounces: 1e-9 s leaves a wide margin.
      EXPECT_NEAR(ev.t, t[static_cast<std::size_t>(k)], 1e-9) << "impact " << k + 1;
      // Impact speed e^k v_1 (same error budget, scaled by g).
      EXPECT_NEAR(ev.x[3], -std::pow(e, k) * v1, 1e-9 * g) << "impact " << k + 1;
      // The ball is on the ground at the event (root located to roundoff).
      EXPECT_NEAR(ev.x[1], 0.0, 1e-10) << "impact " << k + 1;
    }
    // Horizontal motion is unaffected by impacts: x = xd0 T exactly in the
    // closed form, to the integration tolerance in the ODE backends.
    EXPECT_NEAR(r.x[0], 0.4 * T, 1e-9);
  }
}

TEST(BouncingBall, ElasticBouncesConserveEnergy) {
  const double g = 9.81, y0 = 1.5;
  const int n = 10;
  const std::vector<double> t = impact_times(y0, g, 1.0, n);
  const double T = t[n - 1] + 0.3;
  for (Flow f : kAllFlows) {
    SCOPED_TRACE(flow_name(f));
    BouncingBall ball(f == Flow::kClosedForm, g, 1.0);
    const Vec x0 = vec4(0.0, y0, 0.25, 0.0);
    const Vec p = ball.initial_p();
    const double E0 = ball.energy(0, x0, p);
    const SimulationResult r = run(ball, x0, T, tight(f));
    ASSERT_EQ(r.events.size(), static_cast<std::size_t>(n));
    for (std::size_t k = 0; k < r.events.size(); ++k) {
      // e = 1: the reset preserves |yd| and the flight conserves energy; the
      // ODE backends drift by ~rtol per flight, so 1e-9 relative after 10 flights.
      EXPECT_NEAR(ball.energy(0, r.events[k].x, p), E0, 1e-9 * E0) << "impact " << k + 1;
      // With e = 1 the impacts are periodic: t_k = (2k - 1) sqrt(2 y0 / g).
      EXPECT_NEAR(r.events[k].t, t[k], 1e-9) << "impact " << k + 1;
    }
    EXPECT_NEAR(ball.energy(0, r.x, p), E0, 1e-9 * E0);
  }
}

// --- Guards at a stop time, at a phase start, grazing ---------------------------

/// y = 1 - 4 t^2 with g = 8 reaches the ground exactly at t* = 0.5 (every number
/// here is exactly representable, so the closed form hits the zero exactly).
LevelCrossing dropping_to_ground(bool closed_form) {
  return LevelCrossing(closed_form, 1.0, CrossingDirection::kDecreasing, 8.0, 0.0);
}

TEST(GuardAtStopTime, ClosedFormZeroExactlyAtFinalTimeFires) {
  LevelCrossing sys = dropping_to_ground(true);
  const Vec x0 = vec4(0.0, 1.0, 0.0, 0.0);
  const SimulationResult r = run(sys, x0, 0.5, tight(Flow::kClosedForm));
  // The zero is at t_final itself: (t0, t_final] is closed on the right, so the
  // event must be reported, at t* exactly (closed-form root, exact arithmetic).
  ASSERT_EQ(r.events.size(), 1u);
  EXPECT_EQ(r.events[0].t, 0.5);
  EXPECT_EQ(r.events[0].to_phase, LevelCrossing::kAfter);
  // Just before the zero: no event, the state is the flow at t_final.
  const SimulationResult before = run(sys, x0, 0.5 - 1e-9, tight(Flow::kClosedForm));
  EXPECT_TRUE(before.events.empty());
  EXPECT_GT(before.x[1], 0.0);
}

TEST(GuardAtStopTime, EventExactlyAtFinalTimeIntoAnOdePhaseEndsTheRun) {
  // The closed-form zero is at t_final exactly and leads into an ODE phase: nothing
  // is left to integrate, and the run ends at t_final (it used to start the ODE
  // backend with stop time == start time, which CVODES rejects as CV_ILL_INPUT).
  for (IntegratorKind kind : kIntegrators) {
    SCOPED_TRACE(integrator_name(kind));
    LevelCrossing sys(true, 1.0, CrossingDirection::kDecreasing, 8.0, 0.0, /*after_ode=*/true);
    SimulationOptions o = tight(Flow::kClosedForm);
    o.integrator = kind;
    const SimulationResult r = run(sys, vec4(0.0, 1.0, 0.0, 0.0), 0.5, o);
    ASSERT_EQ(r.events.size(), 1u);
    EXPECT_EQ(r.events[0].t, 0.5);
    EXPECT_EQ(r.t, 0.5);
    EXPECT_EQ(r.phase, LevelCrossing::kAfter);
    EXPECT_EQ(r.x[1], 0.0);  // y = 1 - 8 t^2 / 2 = 0 exactly at t = 0.5
  }
}

TEST(GuardAtStopTime, ClosedFormZeroExactlyAtMaxPhaseTimeIsAnEventNotATimeout) {
  LevelCrossing sys = dropping_to_ground(true);
  const Vec x0 = vec4(0.0, 1.0, 0.0, 0.0);
  SimulationOptions o = tight(Flow::kClosedForm);
  o.max_phase_time = 0.5;
  // The phase ends exactly when the guard reaches zero: that is an event (the
  // run then ends at t_final = 0.75 s in the guard-free phase "after").
  const SimulationResult r = run(sys, x0, 0.75, o);
  ASSERT_EQ(r.events.size(), 1u);
  EXPECT_EQ(r.events[0].t, 0.5);
  EXPECT_EQ(r.phase, LevelCrossing::kAfter);
  // A hair shorter and the flight times out.
  o.max_phase_time = 0.5 - 1e-9;
  EXPECT_THROW(run(sys, x0, 0.75, o), stridemap::NoTouchdownError);
}

TEST(GuardAtStopTime, OdeZeroAtFinalTimeIsNeitherLostNorDuplicated) {
  const Vec x0 = vec4(0.0, 1.0, 0.0, 0.0);
  for (IntegratorKind kind : kIntegrators) {
    SCOPED_TRACE(integrator_name(kind));
    LevelCrossing sys = dropping_to_ground(false);
    SimulationOptions o = tight(Flow::kCvodes);
    o.integrator = kind;
    // 1e-7 s away from the zero, far beyond the root-location error (~1e-14 s),
    // the outcome is decided: no event before, one event at t* after.
    const SimulationResult before = run(sys, x0, 0.5 - 1e-7, o);
    EXPECT_TRUE(before.events.empty());
    const SimulationResult after = run(sys, x0, 0.5 + 1e-7, o);
    ASSERT_EQ(after.events.size(), 1u);
    EXPECT_NEAR(after.events[0].t, 0.5, 1e-12);  // root location to ~roundoff (quadratic flow)
    // Exactly at t*: the integrated y(t*) is zero only to roundoff, so either the
    // event fires at t* or the run stops at t_final on the guard; never anything else.
    const SimulationResult at = run(sys, x0, 0.5, o);
    ASSERT_LE(at.events.size(), 1u);
    if (at.events.empty()) {
      EXPECT_EQ(at.t, 0.5);
      EXPECT_NEAR(at.x[1], 0.0, 1e-12);
    } else {
      EXPECT_NEAR(at.events[0].t, 0.5, 1e-12);
    }
  }
}

TEST(GuardAtPhaseStart, ZeroGuardMovingAwayDoesNotRefire) {
  const double g = 9.81, v = 3.0;
  for (Flow f : kAllFlows) {
    SCOPED_TRACE(flow_name(f));
    BouncingBall ball(f == Flow::kClosedForm, g, 0.5);
    // On the ground moving up: h = y = 0 at t = 0 but moving away from its
    // firing direction; it must wait for the next impact at 2 v / g.
    const SimulationResult r = run(ball, vec4(0.0, 0.0, 0.0, v), 2.0 * v / g + 0.1, tight(f));
    ASSERT_EQ(r.events.size(), 1u);
    // Root of a quadratic flow: ~1e-14 s (closed form) and ~rtol (ODE).
    EXPECT_NEAR(r.events[0].t, 2.0 * v / g, 1e-10);
  }
}

TEST(GuardAtPhaseStart, ZeroGuardMovingInItsDirectionFiresAtOnce) {
  const double g = 9.81, v = 3.0, e = 0.5;
  for (Flow f : kAllFlows) {
    SCOPED_TRACE(flow_name(f));
    BouncingBall ball(f == Flow::kClosedForm, g, e);
    // On the ground moving down: fires at t = 0, then bounces up with e v and
    // lands after 2 e v / g; the impact guard is then at zero moving away and
    // must not fire a second time at t = 0.
    const SimulationResult r = run(ball, vec4(0.0, 0.0, 0.0, -v), 2.0 * e * v / g + 0.05, tight(f));
    ASSERT_EQ(r.events.size(), 2u);
    EXPECT_EQ(r.events[0].t, 0.0);  // exact: no integration happened
    EXPECT_NEAR(r.events[1].t, 2.0 * e * v / g, 1e-10);  // as above
  }
}

TEST(GuardGrazing, ClosedFormExactTangentialTouchDoesNotFire) {
  // g = 8, y = 4 t - 4 t^2 peaks at exactly y = 1 at t = 0.5; the guard
  // h = 1 - y = (1 - 2 t)^2 (+ to -) touches zero there without crossing.
  LevelCrossing sys(true, -1.0, CrossingDirection::kDecreasing, 8.0, 1.0);
  const Vec x0 = vec4(0.0, 0.0, 0.0, 4.0);
  const SimulationResult r = run(sys, x0, 1.0, tight(Flow::kClosedForm));
  EXPECT_TRUE(r.events.empty()) << "fired at t = " << (r.events.empty() ? 0.0 : r.events[0].t);
  EXPECT_EQ(r.phase, LevelCrossing::kFlight);
}

TEST(GuardGrazing, NearTangentialTouchDoesNotFire) {
  // As above with the level 1e-7 above the apex: a clear miss for the ODE
  // backends too (their state error at rtol 1e-12 is ~1e-12 m).
  for (Flow f : kAllFlows) {
    SCOPED_TRACE(flow_name(f));
    LevelCrossing sys(f == Flow::kClosedForm, -1.0, CrossingDirection::kDecreasing, 8.0, 1.0 + 1e-7);
    const SimulationResult r = run(sys, vec4(0.0, 0.0, 0.0, 4.0), 1.0, tight(f));
    EXPECT_TRUE(r.events.empty());
  }
  // The spring-mass x = A cos(w t) comes within 1e-7 A of the touch guard
  // h = x + A (1 + 1e-7) at every half period without reaching it.
  for (IntegratorKind kind : kIntegrators) {
    SCOPED_TRACE(integrator_name(kind));
    const double A = 0.2;
    SpringMass sys(1.0, 25.0, A * (1.0 + 1e-7));
    SimulationOptions o;
    o.integrator = kind;
    o.rtol = o.atol = 1e-12;
    Vec s0(2);
    s0 << A, 0.0;
    const SimulationResult r = run(sys, s0, 3.0, o);
    EXPECT_TRUE(r.events.empty());
  }
}

// --- Crossing directions --------------------------------------------------------

struct DirectionCase {
  double sign;             // h = sign (y - c)
  CrossingDirection dir;
  bool fires;              // whether the guard fires in the window
  const char* what;
};

/// Runs every case on a trajectory that crosses y = c exactly once in the time
/// window (so no integrator step can step over a pair of crossings) and checks
/// the event against the closed-form crossing time @p t_cross.
void check_directions(const Vec& x0, double g, double c, double t_final, double t_cross,
                      const std::vector<DirectionCase>& cases) {
  for (Flow f : kAllFlows) {
    for (const DirectionCase& cs : cases) {
      SCOPED_TRACE(std::string(flow_name(f)) + ": " + cs.what);
      LevelCrossing sys(f == Flow::kClosedForm, cs.sign, cs.dir, g, c);
      const SimulationResult r = run(sys, x0, t_final, tight(f));
      if (!cs.fires) {
        EXPECT_TRUE(r.events.empty()) << "fired at t = " << r.events[0].t;
        continue;
      }
      EXPECT_EQ(r.events.size(), 1u) << "never fired";
      if (r.events.size() != 1u) continue;
      // Root of a quadratic flow: ~1e-14 s (closed form), ~rtol (ODE).
      EXPECT_NEAR(r.events[0].t, t_cross, 1e-10);
      EXPECT_EQ(r.phase, LevelCrossing::kAfter);
    }
  }
}

TEST(CrossingDirection, RisingThroughTheLevel) {
  // y = 4 t - g t^2 / 2 rises through c = 0.5 at t_up and peaks at t = 0.41 s;
  // the window [0, 0.3] s contains the upward crossing only.
  const double g = 9.81, v = 4.0, c = 0.5;
  const double t_up = (v - std::sqrt(v * v - 2.0 * g * c)) / g;
  check_directions(vec4(0.0, 0.0, 0.0, v), g, c, 0.3, t_up,
                   {{+1.0, CrossingDirection::kIncreasing, true, "h = y - c (from -0.5), - to +"},
                    {+1.0, CrossingDirection::kEither, true, "h = y - c (from -0.5), either"},
                    {-1.0, CrossingDirection::kDecreasing, true, "h = c - y (from +0.5), + to -"},
                    {-1.0, CrossingDirection::kEither, true, "h = c - y (from +0.5), either"},
                    // Crossings against the guard's direction never fire; these
                    // guards start on their firing side ("beyond zero") and must
                    // first come back before they can fire.
                    {+1.0, CrossingDirection::kDecreasing, false, "h = y - c (from -0.5), + to -"},
                    {-1.0, CrossingDirection::kIncreasing, false, "h = c - y (from +0.5), - to +"}});
}

TEST(CrossingDirection, FallingThroughTheLevel) {
  // Dropped from y = 1 at rest: falls through c = 0.5 at t = sqrt(2 (1 - c) / g).
  const double g = 9.81, c = 0.5;
  const double t_down = std::sqrt(2.0 * (1.0 - c) / g);
  check_directions(vec4(0.0, 1.0, 0.0, 0.0), g, c, 0.5, t_down,
                   {{+1.0, CrossingDirection::kDecreasing, true, "h = y - c (from +0.5), + to -"},
                    {+1.0, CrossingDirection::kEither, true, "h = y - c (from +0.5), either"},
                    {-1.0, CrossingDirection::kIncreasing, true, "h = c - y (from -0.5), - to +"},
                    {-1.0, CrossingDirection::kEither, true, "h = c - y (from -0.5), either"},
                    {+1.0, CrossingDirection::kIncreasing, false, "h = y - c (from +0.5), - to +"},
                    {-1.0, CrossingDirection::kDecreasing, false, "h = c - y (from -0.5), + to -"}});
}

// --- Two guards at the same instant --------------------------------------------

TEST(SimultaneousGuards, BothFireInPhaseGuardOrderDeterministically) {
  const double g = 9.81, y0 = 1.0, h = 0.5;
  const double t_star = std::sqrt(2.0 * (y0 - h) / g);
  const double T = t_star + 0.2;
  for (Flow f : kAllFlows) {
    for (bool b_first : {false, true}) {
      SCOPED_TRACE(std::string(flow_name(f)) + (b_first ? ", b first" : ", a first"));
      TwoContacts sys(f == Flow::kClosedForm, b_first, g, h, h);
      const Vec x0 = vec4(0.0, y0, 0.3, 0.0);
      Mat S0 = Mat::Identity(9, 9);
      std::vector<SimulationResult> runs;
      for (int i = 0; i < 3; ++i) runs.push_back(run(sys, x0, T, tight(f), &S0));
      const SimulationResult& r = runs[0];
      const int first = b_first ? TwoContacts::kContactB : TwoContacts::kContactA;
      const int second = b_first ? TwoContacts::kContactA : TwoContacts::kContactB;
      ASSERT_EQ(r.events.size(), 2u);
      EXPECT_EQ(r.events[0].guard, first);
      EXPECT_EQ(r.events[1].guard, second);
      EXPECT_EQ(r.events[0].from_phase, TwoContacts::kFlight);
      EXPECT_EQ(r.events[0].to_phase, b_first ? TwoContacts::kStanceB : TwoContacts::kStanceA);
      EXPECT_EQ(r.events[1].to_phase, TwoContacts::kStanceAB);
      EXPECT_EQ(r.phases, (std::vector<int>{TwoContacts::kFlight,
                                            b_first ? TwoContacts::kStanceB : TwoContacts::kStanceA,
                                            TwoContacts::kStanceAB}));
      // Both at the same instant (the second fires on entering the phase: the
      // very same time), located to the root-finding accuracy.
      EXPECT_EQ(r.events[1].t, r.events[0].t);
      EXPECT_NEAR(r.events[0].t, t_star, 1e-10);
      // Both resets applied exactly once.
      EXPECT_EQ(r.q[TwoContacts::kCountA], 1.0);
      EXPECT_EQ(r.q[TwoContacts::kCountB], 1.0);
      // The resets do not change x and f is continuous, so the final
      // sensitivities are those of free fall: [[I, T I], [0, I]], d/dg =
      // (0, -T^2/2, 0, -T), nothing in the heights (same error budget as the
      // free flight above).
      Mat ex = Mat::Zero(4, 9);
      ex.leftCols(4).setIdentity();
      ex(0, 2) = ex(1, 3) = T;
      ex(1, 4) = -0.5 * T * T;
      ex(3, 4) = -T;
      EXPECT_LT((r.S.topRows(4) - ex).cwiseAbs().maxCoeff(), 1e-10);
      // The event-time sensitivity of each contact depends on its own height
      // only: dt/dheight = 1 / yd = -1 / (g t*) (a higher contact is reached
      // earlier); roundoff-level agreement for the closed-form crossing.
      const double yd = -g * t_star;
      const int ha = 4 + TwoContacts::kHeightA, hb = 4 + TwoContacts::kHeightB;
      EXPECT_NEAR(r.events[0].dt[b_first ? hb : ha], 1.0 / yd, 1e-9);
      EXPECT_NEAR(r.events[1].dt[b_first ? ha : hb], 1.0 / yd, 1e-9);
      EXPECT_EQ(r.events[0].dt[b_first ? ha : hb], 0.0);
      EXPECT_EQ(r.events[1].dt[b_first ? hb : ha], 0.0);
      // Deterministic: repeated runs give bit-identical results.
      for (int i = 1; i < 3; ++i) {
        EXPECT_EQ(runs[static_cast<std::size_t>(i)].events.size(), r.events.size());
        EXPECT_EQ(runs[static_cast<std::size_t>(i)].x, r.x);
        EXPECT_EQ(runs[static_cast<std::size_t>(i)].S, r.S);
        EXPECT_EQ(runs[static_cast<std::size_t>(i)].events[1].t, r.events[1].t);
      }
    }
  }
}

// --- Masks and other events in one step -------------------------------------------

/// A level guard h = y masked at the start (y0 = -0.01 below the ground, rising at
/// yd0 = 1 with xd = 1) and a no-op mark at x = X: the level guard must fire once,
/// on the way down at the closed-form time t_d = (v + sqrt(v^2 + 2 g y0)) / g, and
/// the mark once at t = X, wherever X falls relative to the instant at which the
/// level guard rises out of its mask (y = guard_tol). Before the fix of the native
/// backend, a mark inside the step in which the mask rose fired the level guard at
/// the mark (the mask was lifted at its rise, after the mark, and the guard, still
/// below zero at the mark, counted as at zero there).
SimulationResult masked_level_run(Flow f, double X, const SimulationOptions& o) {
  LevelAndMark sys(f == Flow::kClosedForm, 9.81, X);
  return run(sys, vec4(0.0, -0.01, 1.0, 1.0), 0.5, o);
}

/// The mark at X, then the level guard at t_level. Event times to within 10 tol:
/// the ODE backends' state errors are ~tol (CVODES at 1e-10: 1.1e-10 s on t_level,
/// measured) and |yd| ~ 1 m/s at the crossing.
void check_mark_then_level(const SimulationResult& r, double X, double t_level, double tol) {
  ASSERT_EQ(r.events.size(), 2u);
  EXPECT_EQ(r.events[0].guard, LevelAndMark::kMarkGuard);
  EXPECT_NEAR(r.events[0].t, X, 10.0 * tol);
  EXPECT_EQ(r.events[1].guard, LevelAndMark::kLevelGuard);
  EXPECT_NEAR(r.events[1].t, t_level, 10.0 * tol);
  EXPECT_EQ(r.phase, LevelAndMark::kAfter);
}

TEST(Masks, AMaskRisingAfterAnEarlierEventOfTheSameStepStaysMasked) {
  const double g = 9.81, y0 = -0.01, v = 1.0;
  const double t_down = (v + std::sqrt(v * v + 2.0 * g * y0)) / g;
  const double t_rise = (v - std::sqrt(v * v + 2.0 * g * y0)) / g;  // y = 0 on the way up
  for (Flow f : kAllFlows) {
    // The marks before the rise, at the default tolerances (long steps of the
    // native backend, which integrates the quadratic flow exactly) and tight ones.
    for (double frac : {0.3, 0.45, 0.6, 0.75, 0.9, 0.99}) {
      for (double tol : {1e-10, 1e-12}) {
        SCOPED_TRACE(std::string(flow_name(f)) + ", X = " + std::to_string(frac) + " t_rise, tol 1e" +
                     std::to_string(static_cast<int>(std::lround(std::log10(tol)))));
        SimulationOptions o = tight(f);
        o.rtol = o.atol = tol;
        const double X = frac * t_rise;
        check_mark_then_level(masked_level_run(f, X, o), X, t_down, tol);
      }
    }
  }
}

TEST(SimultaneousGuards, AGuardWithinGuardTolMovingAwayDoesNotFireWithAnotherEvent) {
  // The body rises to its apex y_max = v^2 / (2 g) at t_a = v / g, under a level
  // guard h = c - y with c = y_max + guard_tol / 2: h comes down to guard_tol / 2
  // at the apex and rises again, never reaching zero. A mark 2 us after the apex
  // finds h = guard_tol / 2 + g (2 us)^2 / 2 = 0.7 guard_tol, within guard_tol of
  // zero but moving away: only the mark fires, and the run ends in flight. A mark
  // 2 us before the apex finds the guard as close to zero, moving towards it: the
  // two fire together (the simultaneity that guard_tol is for).
  const double g = 9.81, v = 1.0;
  const double t_a = v / g, y_max = v * v / (2.0 * g);
  for (Flow f : kAllFlows) {
    SCOPED_TRACE(flow_name(f));
    const SimulationOptions o = tight(f);
    const double c = y_max + 0.5 * o.guard_tol;
    {
      LevelAndMark sys(f == Flow::kClosedForm, g, t_a + 2e-6, -1.0, c);
      const SimulationResult r = run(sys, vec4(0.0, 0.0, 1.0, v), 0.3, o);
      ASSERT_EQ(r.events.size(), 1u);
      EXPECT_EQ(r.events[0].guard, LevelAndMark::kMarkGuard);
      EXPECT_EQ(r.phase, LevelAndMark::kFlight);
    }
    {
      LevelAndMark sys(f == Flow::kClosedForm, g, t_a - 2e-6, -1.0, c);
      const SimulationResult r = run(sys, vec4(0.0, 0.0, 1.0, v), 0.3, o);
      ASSERT_EQ(r.events.size(), 1u);
      EXPECT_EQ(r.events[0].guard, LevelAndMark::kLevelGuard);
      EXPECT_NEAR(r.events[0].t, t_a - 2e-6, 1e-10);
      EXPECT_EQ(r.phase, LevelAndMark::kAfter);
    }
  }
}

}  // namespace
}  // namespace stridemap_test
