/// @file
/// The shortcuts of the simulator's hot path give the results of the general path:
/// an unused marker guard (the flight apex) is not watched (unless a trajectory is
/// recorded), and the stride equals the one in which it is; a non-finite vector field is still an integrator failure
/// when the native backend checks it once per step.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "fixtures.hpp"
#include "stridemap/analysis/return_map.hpp"
#include "stridemap/control/fixed_controls.hpp"
#include "stridemap/models/bounding.hpp"
#include "test_systems.hpp"

namespace {

using namespace stridemap;
using stridemap_test::fixed_point;

/// The touchdown angles of FixedControls (0.20, 0.26) set at the stride start, and
/// an identity update at every flight apex: a policy that "acts on" the apex, so
/// that the simulator must watch it, without changing the stride.
class TouchdownAnglesAndApexWatch final : public StridePolicy {
 public:
  explicit TouchdownAnglesAndApexWatch(const Bounding& b)
      : StridePolicy({}, Vec()), apex_(b.guard_apex()) {}
  std::string name() const override { return "TouchdownAnglesAndApexWatch"; }
  bool acts_on(int event) const override { return event == kStrideStart || event == apex_; }
  void apply(int event, int, const CRef&, const CRef& p, const CRef&, VRef p_plus) const override {
    p_plus = p;
    if (event == kStrideStart) {
      p_plus[Bounding::kGammaA] = 0.20;
      p_plus[Bounding::kGammaP] = 0.26;
    }
  }
  void apply_jacobian(int event, int, const CRef&, const CRef&, const CRef&, MRef px, MRef pp,
                      MRef pth) const override {
    px.setZero();
    pp.setIdentity();
    pth.setZero();
    if (event == kStrideStart) pp(Bounding::kGammaA, Bounding::kGammaA) = pp(Bounding::kGammaP, Bounding::kGammaP) = 0.0;
  }

 private:
  int apex_;
};

int count_guard(const SimulationResult& sim, int guard) {
  int n = 0;
  for (const auto& e : sim.events) n += e.guard == guard ? 1 : 0;
  return n;
}

TEST(Markers, AnUnusedApexDoesNotSplitTheFlight) {
  auto model = std::make_shared<Bounding>();
  auto fixed = std::make_shared<FixedControls>(
      *model, std::vector<std::string>{"touchdown_anterior", "touchdown_posterior"}, stridemap_test::vec({0.20, 0.26}));
  auto watching = std::make_shared<TouchdownAnglesAndApexWatch>(*model);
  const auto section = model->anterior_touchdown_section();
  ReturnMap P(model, fixed, section), Q(model, watching, section);
  Workspace ws;
  // A stride with a flight between the stances (the gait of the fixed point) and a
  // slower one; both have apexes in their flights.
  for (const Vec& z : {fixed_point(), Vec(fixed_point() + stridemap_test::vec({0.002, 0.01, -0.05, 0.02, 0.1}))}) {
    const StrideEvaluation a = P.evaluate(z, Derivatives::kState, ws);
    const StrideEvaluation b = Q.evaluate(z, Derivatives::kState, ws);
    // Nobody needs the apex under FixedControls: no apex event; the watching policy
    // gets one in every flight (the stride ends in its flight).
    EXPECT_EQ(count_guard(a.simulation, model->guard_apex()), 0);
    EXPECT_GE(count_guard(b.simulation, model->guard_apex()), 1);
    EXPECT_EQ(a.simulation.events.size() + static_cast<std::size_t>(count_guard(b.simulation, model->guard_apex())),
              b.simulation.events.size());
    // The same stride: the closed-form flight restarted at the apex gives the same
    // flow up to rounding (1e-16 relative), which the stride amplifies by its
    // sensitivity (|DP| ~ 10) and the touchdown location by less than 1e-13 s:
    // 1e-12 covers it with a margin; DP likewise to 1e-9 relative.
    EXPECT_LT((a.z - b.z).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT(std::abs(a.period - b.period), 1e-12);
    EXPECT_LT((a.jacobian - b.jacobian).cwiseAbs().maxCoeff(), 1e-9 * b.jacobian.cwiseAbs().maxCoeff());
    // A run that records a trajectory (for plots) records the apex crossings without
    // watching them: bitwise the same stride, with an apex event per flight (at the
    // time of the watched run's apex).
    const StrideEvaluation plain = P.evaluate(z, Derivatives::kNone, ws);
    Trajectory traj;
    const StrideEvaluation plotted = P.evaluate(z, Derivatives::kNone, ws, &traj);
    EXPECT_EQ(count_guard(plain.simulation, model->guard_apex()), 0);
    EXPECT_EQ(count_guard(plotted.simulation, model->guard_apex()), count_guard(b.simulation, model->guard_apex()));
    EXPECT_EQ(plain.z, plotted.z);
    for (const auto& e : plotted.simulation.events) {
      if (e.guard != model->guard_apex()) continue;
      EXPECT_EQ(e.from_phase, e.to_phase);
      double t_watched = -1.0;
      for (const auto& w : b.simulation.events)
        if (w.guard == e.guard && std::abs(w.t - e.t) < 1e-6) t_watched = w.t;
      EXPECT_NEAR(e.t, t_watched, 1e-9);
    }
    // The trajectory has a sample at each apex, in time order.
    for (std::size_t k = 1; k < traj.t.size(); ++k) EXPECT_LE(traj.t[k - 1], traj.t[k]);
  }
}

/// One ODE phase x' = -1, v' = 1 while x >= 0 and NaN beyond (unit-free test
/// system, a field with no values past x = 0): from x0 = 0.5 it is NaN after
/// t = 0.5; no guard stops the phase before.
class NanBeyondZero final : public Phase {
 public:
  NanBeyondZero() : Phase("nan_beyond_zero", {0}, StrideStatus::kNoTouchdown) {}
  void vector_field(const CRef& x, const CRef&, VRef f) const override {
    f[0] = -1.0;
    f[1] = x[0] >= 0.0 ? 1.0 : std::numeric_limits<double>::quiet_NaN();
  }
  void jacobians(const CRef&, const CRef&, MRef fx, MRef fp) const override {
    fx.setZero();
    fp.setZero();
  }
};

/// h = 10 - x: never reached (x only decreases).
class NeverGuard final : public Guard {
 public:
  NeverGuard() : Guard("never", CrossingDirection::kDecreasing) {}
  double value(const CRef& x, const CRef&) const override { return 10.0 - x[0]; }
  void gradient(const CRef&, const CRef&, VRef hx, VRef hp) const override {
    hx.setZero();
    hp.setZero();
    hx[0] = -1.0;
  }
  int target_phase(int from) const override { return from; }
};

class NanSystem final : public HybridSystem {
 public:
  NanSystem() {
    set_states({"x", "v"});
    set_parameters({"unused"}, stridemap_test::vec({1.0}));
    add_guard(std::make_unique<NeverGuard>());
    add_phase(std::make_unique<NanBeyondZero>());
  }
  std::string name() const override { return "NanSystem"; }
};

TEST(Dop853, ANonFiniteVectorFieldIsAnIntegratorFailure) {
  // The native backend checks the stages once per step (through the error norm and
  // the last stage): a NaN field must still end the run as an integrator failure
  // naming the vector field, for every backend, not as a step-size collapse.
  NanSystem sys;
  for (IntegratorKind kind : {IntegratorKind::kDop853, IntegratorKind::kCvodes, IntegratorKind::kArkode}) {
    SCOPED_TRACE(integrator_name(kind));
    SimulationOptions opt;
    opt.integrator = kind;
    Workspace ws;
    try {
      simulate(sys, nullptr, nullptr, 0, stridemap_test::vec({0.5, 0.0}), sys.initial_p(), nullptr, 2.0, opt, ws);
      ADD_FAILURE() << "the run went through a NaN vector field";
    } catch (const StrideError& e) {
      EXPECT_EQ(e.status(), StrideStatus::kIntegratorFailure);
      EXPECT_NE(std::string(e.what()).find("non-finite vector field"), std::string::npos) << e.what();
      EXPECT_EQ(e.phase(), "nan_beyond_zero");
    }
  }
}

}  // namespace
