/// @file
/// Every derivative against central finite differences, by one test factory:
/// a registry of model cases (SLIP, Bounding and the test systems) with sample
/// states in every phase, points on every transition guard, section samples
/// and policy events, and a registry of return maps. Each TEST_P checks one
/// kind of derivative for every registered case.
///
/// Finite-difference budget. For the model functions (smooth closed-form
/// expressions) the step is h = 1e-6 max(1, |u|): truncation ~h^2 = 1e-12 and
/// roundoff ~eps/h = 2e-10 relative to the function's size, so a relative
/// tolerance of 1e-6 leaves three orders of margin. For whole return maps the
/// integration noise delta ~ rtol = 1e-12 (times the state's size) dominates:
/// with h = 1e-5 the error is ~delta/h = 1e-7 plus truncation ~h^2 |P'''|, so
/// agreement to ~1e-6..1e-5 (relative to the row's size) is expected.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "finite_differences.hpp"
#include "hopper.hpp"
#include "stridemap/analysis/return_map.hpp"
#include "stridemap/control/bounding_controller.hpp"
#include "stridemap/control/fixed_controls.hpp"
#include "stridemap/control/pronk_pitch_control.hpp"
#include "stridemap/hybrid/simulator.hpp"
#include "stridemap/control/virtual_pivot.hpp"
#include "stridemap/models/bounding.hpp"
#include "stridemap/models/minitaur.hpp"
#include "stridemap/models/pronking.hpp"
#include "stridemap/models/slip.hpp"
#include "test_systems.hpp"

namespace stridemap_test {
namespace {

using stridemap::Bounding;
using stridemap::BoundingController;
using stridemap::BoundingGaitReference;
using stridemap::Derivatives;
using stridemap::FixedControls;
using stridemap::IntegratorKind;
using stridemap::kStrideStart;
using stridemap::Minitaur;
using stridemap::VirtualPivot;
using stridemap::ReturnMap;
using stridemap::SimulationOptions;
using stridemap::Slip;
using stridemap::StrideEvaluation;
using stridemap::StridePolicy;
using stridemap::Workspace;

/// Relative step and tolerance for the closed-form model functions (see the
/// file comment).
constexpr double kStep = 1e-6;
constexpr double kRtol = 1e-6;
constexpr double kAtol = 1e-9;

// ===========================================================================
// The registry of model cases
// ===========================================================================

struct StateSample {
  std::string label;
  int phase;
  Vec x, p;
};

/// A point (x, p) on guard @p guard (h = 0) with the flow of @p phase crossing
/// it transversally in the guard's direction.
struct TransitionSample {
  std::string label;
  int guard, phase;
  Vec x, p;
};

struct SectionSample {
  std::shared_ptr<const Section> section;
  Vec z, p;    // lift at (z, p)
  Vec x_end;   // project at (x_end, p)
  bool round_trip = true;  // project(lift(z)) == z (false if the lift applies a reset)
};

struct PolicyEvent {
  int event, phase;  // event index (guard or kStrideStart) and the phase entered
  Vec x, p;
};

struct PolicySample {
  std::string label;
  std::shared_ptr<const StridePolicy> policy;
  std::vector<PolicyEvent> events;
};

struct ModelCase {
  std::string name;
  std::shared_ptr<const HybridSystem> system;
  std::vector<StateSample> states;            // at least one per phase
  std::vector<TransitionSample> transitions;  // every (phase, transition guard) pair
  std::vector<SectionSample> sections;
  std::vector<PolicySample> policies;
  bool has_energy = false;
};

Vec vec(std::initializer_list<double> v) {
  Vec out(static_cast<Eigen::Index>(v.size()));
  Eigen::Index i = 0;
  for (double a : v) out[i++] = a;
  return out;
}

// --- SLIP ---------------------------------------------------------------------

ModelCase slip_case() {
  auto sys = std::make_shared<Slip>();
  ModelCase c;
  c.name = "SLIP";
  c.system = sys;
  c.has_energy = true;
  Vec p = sys->initial_p();
  p[Slip::kTouchdownAngle] = 0.3;
  Vec ps = p;
  ps[Slip::kToeX] = 0.3;
  ps[Slip::kHadStance] = 1.0;
  c.states = {{"flight", Slip::kFlight, vec({0.1, 1.05, 4.0, -0.5}), p},
              {"stance, compressed leg", Slip::kStance, vec({0.05, 0.93, 4.0, -0.8}), ps}};
  // Touchdown: y = l0 cos(gamma), falling.
  c.transitions.push_back(
      {"touchdown", sys->guard_touchdown(), Slip::kFlight, vec({0.1, std::cos(0.3), 4.0, -1.0}), p});
  // Liftoff: the leg at rest length behind the mass, extending.
  {
    Vec pl = ps;
    pl[Slip::kToeX] = 0.2;
    c.transitions.push_back({"liftoff", sys->guard_liftoff(), Slip::kStance,
                             vec({0.2 + std::sin(0.35), std::cos(0.35), 4.0, 1.0}), pl});
  }
  c.transitions.push_back(
      {"apex", sys->guard_apex(), Slip::kFlight, vec({0.1, 1.05, 4.0, 0.0}), p});
  c.sections.push_back({sys->apex_section(), vec({1.0, 5.0}), p, vec({1.3, 0.9, 5.2, 0.0})});
  c.policies.push_back(
      {"FixedControls(touchdown_angle)",
       std::make_shared<FixedControls>(*sys, std::vector<std::string>{"touchdown_angle"}, vec({0.3})),
       {{kStrideStart, Slip::kFlight, vec({0.0, 1.0, 5.0, 0.0}), p}}});
  return c;
}

// --- Bounding -----------------------------------------------------------------

/// The passive bounding fixed point (seed 003 parameters; the scipy reference's FP_Z) at
/// anterior touchdown with gamma_a = 0.2, gamma_p = 0.26.
Vec bounding_fixed_point() {
  return vec({0.322965936451375, -0.023206545975564, 1.2, -0.048585848929677, -4.685648620654215});
}

/// The gait reference of that fixed point (computed from its stride: liftoff
/// angles, energy, relative leg sweeps), used to build controllers.
BoundingGaitReference bounding_gait() {
  BoundingGaitReference g;
  g.gamma_a_td = 0.2;
  g.gamma_p_td = 0.26;
  g.gamma_p_lo = -0.2;
  g.energy = 96.41285501286;
  g.dphi_a = -0.3337;
  g.dphi_p = -0.8876;
  g.forward_speed = 1.2;
  return g;
}

struct Hips {
  double ax, ay, px, py;
};
Hips hips(const Vec& x, double L) {
  return {x[0] + L * std::cos(x[2]), x[1] + L * std::sin(x[2]), x[0] - L * std::cos(x[2]),
          x[1] - L * std::sin(x[2])};
}

ModelCase bounding_case() {
  auto sys = std::make_shared<Bounding>();
  using B = Bounding;
  ModelCase c;
  c.name = "Bounding";
  c.system = sys;
  c.has_energy = true;
  const Vec base = sys->initial_p();
  const double L = base[B::kHipToCom], l0 = base[B::kLegLength];
  Vec p = base;
  p[B::kGammaA] = 0.2;
  p[B::kGammaP] = 0.26;
  p[B::kTauA] = 1.5;
  p[B::kTauP] = -2.0;
  p[B::kHadA] = 1.0;
  // Stance samples: the toes ahead of the hips, legs compressed (l < l0).
  const Vec xs = vec({0.0, 0.30, 0.05, 1.2, -0.3, 0.8});
  const Hips hs = hips(xs, L);
  Vec pst = p;
  pst[B::kToeA] = hs.ax + 0.05;  // l_a = |(0.05, 0.314)| = 0.318 < l0
  pst[B::kToeP] = hs.px + 0.04;  // l_p = |(0.04, 0.286)| = 0.289 < l0
  c.states = {{"flight", B::kFlight, vec({0.0, 0.34, 0.05, 1.2, -0.3, 0.8}), p},
              {"stance_anterior", B::kStanceA, xs, pst},
              {"stance_posterior", B::kStanceP, xs, pst},
              {"double_stance", B::kDouble, xs, pst}};

  // Transition points.
  const Vec x_down = vec({0.0, 0.30, 0.05, 1.2, -0.5, 0.4});  // hips moving down
  const Vec x_up = vec({0.0, 0.30, 0.05, 1.2, 0.3, 0.4});     // hips moving up/forward
  const Hips hd = hips(x_down, L), hu = hips(x_up, L);
  auto touchdown_angle = [&](double hip_y) { return std::acos(hip_y / l0); };
  auto rest_toe_behind = [&](double hip_x, double hip_y) {
    return hip_x - std::sqrt(l0 * l0 - hip_y * hip_y);  // |H - T| = l0, toe behind the hip
  };
  {  // touchdowns from flight
    Vec q = p;
    q[B::kGammaA] = touchdown_angle(hd.ay);
    c.transitions.push_back({"touchdown_anterior from flight", sys->guard_touchdown(B::kAnterior),
                             B::kFlight, x_down, q});
    q = p;
    q[B::kGammaP] = touchdown_angle(hd.py);
    c.transitions.push_back({"touchdown_posterior from flight",
                             sys->guard_touchdown(B::kPosterior), B::kFlight, x_down, q});
  }
  c.transitions.push_back({"apex from flight", sys->guard_apex(), B::kFlight,
                           vec({0.0, 0.34, 0.05, 1.2, 0.0, 0.8}), p});
  {  // from stance_anterior: liftoff_anterior, touchdown_posterior
    Vec q = pst;
    q[B::kToeA] = rest_toe_behind(hu.ax, hu.ay);
    c.transitions.push_back({"liftoff_anterior from stance_anterior",
                             sys->guard_liftoff(B::kAnterior), B::kStanceA, x_up, q});
    q = pst;
    q[B::kToeA] = hd.ax + 0.05;
    q[B::kGammaP] = touchdown_angle(hd.py);
    c.transitions.push_back({"touchdown_posterior from stance_anterior",
                             sys->guard_touchdown(B::kPosterior), B::kStanceA, x_down, q});
  }
  {  // from stance_posterior: liftoff_posterior, touchdown_anterior
    Vec q = pst;
    q[B::kToeP] = rest_toe_behind(hu.px, hu.py);
    c.transitions.push_back({"liftoff_posterior from stance_posterior",
                             sys->guard_liftoff(B::kPosterior), B::kStanceP, x_up, q});
    q = pst;
    q[B::kToeP] = hd.px + 0.04;
    q[B::kGammaA] = touchdown_angle(hd.ay);
    c.transitions.push_back({"touchdown_anterior from stance_posterior",
                             sys->guard_touchdown(B::kAnterior), B::kStanceP, x_down, q});
  }
  {  // from double stance: either liftoff, the other leg compressed
    Vec q = pst;
    q[B::kToeA] = rest_toe_behind(hu.ax, hu.ay);
    q[B::kToeP] = hu.px + 0.04;
    c.transitions.push_back({"liftoff_anterior from double_stance",
                             sys->guard_liftoff(B::kAnterior), B::kDouble, x_up, q});
    q = pst;
    q[B::kToeP] = rest_toe_behind(hu.px, hu.py);
    q[B::kToeA] = hu.ax + 0.05;
    c.transitions.push_back({"liftoff_posterior from double_stance",
                             sys->guard_liftoff(B::kPosterior), B::kDouble, x_up, q});
  }

  c.sections.push_back({sys->anterior_touchdown_section(), bounding_fixed_point(), p, xs});
  c.sections.push_back(
      {sys->apex_section(), vec({0.323, 0.01, 1.2, -4.7}), p, vec({0.1, 0.32, 0.02, 1.2, 0.0, -4.7})});
  c.sections.push_back({sys->anterior_touchdown_to_posterior_liftoff_section(),
                        bounding_fixed_point(), p, xs});
  c.sections.push_back({sys->posterior_liftoff_to_anterior_touchdown_section(),
                        vec({0.33, 0.02, 1.2, 0.3, -4.7}), p, xs});

  // Policies.
  c.policies.push_back(
      {"FixedControls(touchdown_anterior, touchdown_posterior)",
       std::make_shared<FixedControls>(
           *sys, std::vector<std::string>{"touchdown_anterior", "touchdown_posterior"},
           vec({0.2, 0.26})),
       {{kStrideStart, B::kStanceA, xs, pst}}});
  const int td_a = sys->guard_touchdown(B::kAnterior), td_p = sys->guard_touchdown(B::kPosterior);
  const int lo_a = sys->guard_liftoff(B::kAnterior), lo_p = sys->guard_liftoff(B::kPosterior);
  const std::vector<PolicyEvent> controller_events = {
      {kStrideStart, B::kStanceA, xs, pst},   {kStrideStart, B::kFlight, xs, pst},
      {td_a, B::kStanceA, xs, pst},           {td_a, B::kDouble, xs, pst},
      {td_p, B::kStanceP, xs, pst},           {td_p, B::kDouble, xs, pst},
      {lo_a, B::kFlight, xs, pst},            {lo_a, B::kStanceP, xs, pst},
      {lo_p, B::kFlight, xs, pst},            {lo_p, B::kStanceA, xs, pst}};
  // Gains away from zero so that every term of (32)-(36) is exercised, and K = 0
  // (the torque vanishes identically; only dtau/dK survives).
  c.policies.push_back({"BoundingController(c = 0.4, K = 0.5, K_vel = 0.1)",
                        std::make_shared<BoundingController>(*sys, bounding_gait(), 0.4, 0.5, 0.1),
                        controller_events});
  c.policies.push_back({"BoundingController(c = 0.4, K = 0, K_vel = 0.1)",
                        std::make_shared<BoundingController>(*sys, bounding_gait(), 0.4, 0.0, 0.1),
                        controller_events});
  return c;
}

// --- Minitaur (seed 002) ----------------------------------------------------------

/// The passive fixed point (4.1) in the section coordinates of the Minitaur.
Vec minitaur_z() { return vec({3.1784, 0.1305, 0.0288, -16.6392, 12.4912, -6.7321}); }

/// The alpha_1 policy (not symmetric, thrust ratios) off the passive values, so
/// that every term (pivots, thrust) is exercised.
std::shared_ptr<VirtualPivot> minitaur_policy(const Minitaur& m) {
  return std::make_shared<VirtualPivot>(
      m, vec({2300, 2250, 0.01, -0.01, 0.2, 1.8294, 0.2, 1.5632, 1.02, 0.97}), false, true);
}

ModelCase minitaur_case() {
  auto sys = std::make_shared<Minitaur>();
  using M = Minitaur;
  ModelCase c;
  c.name = "Minitaur";
  c.system = sys;
  c.has_energy = true;
  // The events of one stride give points on every transition guard, crossed in
  // its direction, and a state in each of the four bounding phases.
  ReturnMap P(sys, minitaur_policy(*sys), sys->posterior_liftoff_section());
  Workspace ws;
  const StrideEvaluation ev = P.evaluate(minitaur_z(), Derivatives::kNone, ws);
  for (const auto& e : ev.simulation.events) {
    c.transitions.push_back({sys->guard(e.guard).name() + " from " + sys->phase(e.from_phase).name(),
                             e.guard, e.from_phase, e.x, e.p});
    c.states.push_back({sys->phase(e.from_phase).name(), e.from_phase, e.x, e.p});
  }
  // The liftoff guards are also watched in the compression halves: the same
  // points (the leg at rest length, lengthening) under those vector fields.
  for (const auto& e : ev.simulation.events) {
    if (e.guard == sys->guard_liftoff(M::kAnterior))
      c.transitions.push_back({"liftoff_anterior from stance_anterior", e.guard, M::kStanceA, e.x, e.p});
    if (e.guard == sys->guard_liftoff(M::kPosterior))
      c.transitions.push_back({"liftoff_posterior from stance_posterior", e.guard, M::kStanceP, e.x, e.p});
  }
  // The constraint guards: a touchdown configuration of the other leg exactly at
  // the ground, the hips descending; the stance toes where the stride put them.
  const Vec p_end = ev.simulation.events.back().p;
  const double L = p_end[M::kHipSpacing];
  const Vec x = vec({0.30, 0.18, 0.03, 1.1, -0.6, 0.5});  // both hips below 0.2 m
  auto at_ground = [&](double s, int slot_l, int slot_td, Vec p) {
    const double hy = x[1] + 0.5 * s * L * std::sin(x[2]);
    p[slot_td] = M_PI - std::asin(hy / p[slot_l]);  // the toe ahead of the hip
    return p;
  };
  Vec pa = p_end, pp = p_end;
  const double hax = x[0] + 0.5 * L * std::cos(x[2]), hpx = x[0] - 0.5 * L * std::cos(x[2]);
  pa[M::kToeAx] = hax - 0.02;  // anterior stance toe: leg compressed below 0.2 m
  pa[M::kToeAy] = 0.0;
  pp[M::kToePx] = hpx - 0.03;
  pp[M::kToePy] = 0.0;
  const int ds_p = sys->guard_index("double_stance_posterior");
  const int ds_a = sys->guard_index("double_stance_anterior");
  const int order_p = sys->guard_index("order_posterior");
  const Vec q_dsp = at_ground(-1.0, M::kLp, M::kTdP, pa), q_dsa = at_ground(+1.0, M::kLa, M::kTdA, pp);
  c.transitions.push_back({"double_stance_posterior from stance_anterior", ds_p, M::kStanceA, x, q_dsp});
  c.transitions.push_back({"double_stance_posterior from stance_anterior_thrust", ds_p, M::kStanceAThrust, x, q_dsp});
  c.transitions.push_back({"double_stance_anterior from stance_posterior", ds_a, M::kStanceP, x, q_dsa});
  c.transitions.push_back({"double_stance_anterior from stance_posterior_thrust", ds_a, M::kStancePThrust, x, q_dsa});
  c.transitions.push_back({"order_posterior from flight_1", order_p, M::kFlight1, x, at_ground(-1.0, M::kLp, M::kTdP, p_end)});
  c.states.push_back({"double_stance", M::kDoubleStance, x, p_end});
  c.states.push_back({"phase_order", M::kPhaseOrder, x, p_end});
  // Section: lift at the fixed point, project the lifted state.
  {
    auto sec = sys->posterior_liftoff_section();
    Vec p0 = sys->initial_p();
    p0[M::kStartX] = 0.25;
    Vec x0(6), q0(sys->num_p());
    sec->lift(minitaur_z(), p0, x0, q0);
    c.sections.push_back({sec, minitaur_z(), q0, x0});
  }
  c.policies.push_back({"VirtualPivot(alpha_1)", minitaur_policy(*sys), {{kStrideStart, M::kFlight1, x, pp}}});
  c.policies.push_back({"VirtualPivot(alpha_3)",
                        std::make_shared<VirtualPivot>(*sys, vec({2300, 2250, 0.01, -0.01, 0.2, 1.83}), true),
                        {{kStrideStart, M::kFlight1, x, pp}}});
  return c;
}

// --- Test systems ----------------------------------------------------------------

ModelCase bouncing_ball_case(bool closed_form) {
  auto sys = std::make_shared<BouncingBall>(closed_form, 9.81, 0.8);
  ModelCase c;
  c.name = closed_form ? "BouncingBallClosedForm" : "BouncingBallOde";
  c.system = sys;
  c.has_energy = true;
  const Vec p = sys->initial_p();
  c.states = {{"flight", BouncingBall::kFlight, vec({0.1, 0.7, 0.4, -1.3}), p}};
  c.transitions = {{"impact", BouncingBall::kImpact, BouncingBall::kFlight,
                    vec({0.1, 0.0, 0.4, -3.0}), p}};
  c.sections.push_back(
      {std::make_shared<BallImpactSection>(), vec({0.4, -3.0}), p, vec({1.0, 0.0, 0.4, -2.4}),
       false});
  return c;
}

ModelCase spring_mass_case() {
  auto sys = std::make_shared<SpringMass>(2.0, 50.0, 0.25);
  ModelCase c;
  c.name = "SpringMass";
  c.system = sys;
  c.has_energy = true;
  const Vec p = sys->initial_p();
  c.states = {{"spring", 0, vec({0.3, -0.7}), p}};
  c.transitions = {{"touch", 0, 0, vec({-0.25, -0.5}), p}};
  return c;
}

ModelCase two_contacts_case() {
  auto sys = std::make_shared<TwoContacts>(false, false, 9.81, 0.5, 0.4);
  using T = TwoContacts;
  ModelCase c;
  c.name = "TwoContacts";
  c.system = sys;
  Vec p = sys->initial_p();
  p[T::kCountA] = 1.0;
  const Vec x = vec({0.0, 0.8, 0.3, -1.0});
  c.states = {{"flight", T::kFlight, x, p},
              {"stance_a", T::kStanceA, x, p},
              {"stance_b", T::kStanceB, x, p},
              {"stance_ab", T::kStanceAB, x, p}};
  c.transitions = {{"contact_a from flight", T::kContactA, T::kFlight, vec({0.0, 0.5, 0.3, -1.0}), p},
                   {"contact_b from flight", T::kContactB, T::kFlight, vec({0.0, 0.4, 0.3, -1.0}), p},
                   {"contact_b from stance_a", T::kContactB, T::kStanceA, vec({0.0, 0.4, 0.3, -1.0}), p},
                   {"contact_a from stance_b", T::kContactA, T::kStanceB, vec({0.0, 0.5, 0.3, -1.0}), p}};
  return c;
}

#include "pronking_cases.hpp"

// --- the test-only hopper (tests/models/hopper, docs/adding_a_model.md) ---------

ModelCase hopper_case() {
  using stridemap::testing::Hopper;
  auto sys = std::make_shared<Hopper>();
  ModelCase c;
  c.name = "Hopper";
  c.system = sys;
  c.has_energy = true;
  Vec p = sys->initial_p();
  p[Hopper::kTouchdownAngle] = 0.25;
  Vec ps = p;
  ps[Hopper::kToeX] = 0.15;
  ps[Hopper::kHadStance] = 1.0;
  c.states = {{"flight", Hopper::kFlight, vec({0.1, 0.6, 2.0, -0.5}), p},
              {"stance, compressed leg", Hopper::kStance, vec({0.05, 0.42, 2.0, -0.8}), ps}};
  // Touchdown: y = l0 cos(gamma), falling.
  c.transitions.push_back({"touchdown", sys->guard_touchdown(), Hopper::kFlight,
                           vec({0.1, 0.5 * std::cos(0.25), 2.0, -1.0}), p});
  // Liftoff: the leg at rest length behind the mass, extending.
  c.transitions.push_back({"liftoff", sys->guard_liftoff(), Hopper::kStance,
                           vec({0.15 + 0.5 * std::sin(0.3), 0.5 * std::cos(0.3), 2.0, 1.0}), ps});
  c.transitions.push_back({"apex", sys->guard_apex(), Hopper::kFlight, vec({0.1, 0.6, 2.0, 0.0}), p});
  c.sections.push_back({sys->apex_section(), vec({0.6, 2.0}), p, vec({0.8, 0.62, 2.1, 0.0})});
  c.policies.push_back(
      {"FixedControls(touchdown_angle)",
       std::make_shared<FixedControls>(*sys, std::vector<std::string>{"touchdown_angle"}, vec({0.25})),
       {{kStrideStart, Hopper::kFlight, vec({0.0, 0.6, 2.0, 0.0}), p}}});
  return c;
}

const std::vector<ModelCase>& model_cases() {
  static const std::vector<ModelCase> cases = {slip_case(),          bounding_case(),
                                               bouncing_ball_case(false), bouncing_ball_case(true),
                                               spring_mass_case(),   two_contacts_case(),
                                               minitaur_case(),
                                               pronking_case(),       hopper_case()};
  return cases;
}

std::vector<std::string> model_names() {
  std::vector<std::string> names;
  for (const auto& c : model_cases()) names.push_back(c.name);
  return names;
}

const ModelCase& model_case(const std::string& name) {
  for (const auto& c : model_cases())
    if (c.name == name) return c;
  throw std::logic_error("no model case " + name);
}

// ===========================================================================
// The model-level checks
// ===========================================================================

class ModelDerivatives : public ::testing::TestWithParam<std::string> {
 protected:
  const ModelCase& mc() const { return model_case(GetParam()); }
  const HybridSystem& sys() const { return *mc().system; }
  int nx() const { return sys().num_states(); }
  int np() const { return sys().num_p(); }
};

TEST_P(ModelDerivatives, EveryPhaseAndTransitionIsSampled) {
  // The registry must cover every phase and every (phase, transition guard)
  // pair, or the checks below would silently skip derivatives.
  std::set<int> phases;
  for (const auto& s : mc().states) phases.insert(s.phase);
  for (int ph = 0; ph < sys().num_phases(); ++ph)
    EXPECT_TRUE(phases.count(ph)) << "no state sample in phase " << sys().phase(ph).name();
  std::set<std::pair<int, int>> covered;
  for (const auto& t : mc().transitions) covered.insert({t.phase, t.guard});
  for (int ph = 0; ph < sys().num_phases(); ++ph)
    for (int g : sys().phase(ph).guards())
      if (!sys().guard(g).is_failure())
        EXPECT_TRUE(covered.count({ph, g}))
            << "no transition sample for guard " << sys().guard(g).name() << " from phase "
            << sys().phase(ph).name();
}

TEST_P(ModelDerivatives, VectorFieldJacobians) {
  for (const auto& s : mc().states) {
    SCOPED_TRACE(s.label);
    const Phase& ph = sys().phase(s.phase);
    Mat fx(nx(), nx()), fp(nx(), np());
    ph.jacobians(s.x, s.p, fx, fp);
    auto f_of_x = [&](const Vec& x) {
      Vec f(nx());
      ph.vector_field(x, s.p, f);
      return f;
    };
    auto f_of_p = [&](const Vec& p) {
      Vec f(nx());
      ph.vector_field(s.x, p, f);
      return f;
    };
    // Smooth closed-form expressions: see kStep / kRtol.
    EXPECT_TRUE(jacobian_near(fx, central_difference(f_of_x, s.x, kStep), kRtol, kAtol)) << "df/dx";
    EXPECT_TRUE(jacobian_near(fp, central_difference(f_of_p, s.p, kStep), kRtol, kAtol)) << "df/dp";
    // The declared kinematic rows are exactly f_i = x_{nq + i}.
    const int nq = ph.kinematic_rows();
    ASSERT_LE(2 * nq, nx());
    Vec f(nx());
    ph.vector_field(s.x, s.p, f);
    for (int i = 0; i < nq; ++i) {
      EXPECT_EQ(f[i], s.x[nq + i]) << "kinematic row " << i;
      for (int j = 0; j < nx(); ++j) EXPECT_EQ(fx(i, j), j == nq + i ? 1.0 : 0.0) << "kinematic row " << i;
      for (int j = 0; j < np(); ++j) EXPECT_EQ(fp(i, j), 0.0) << "kinematic row " << i;
    }
  }
}

TEST_P(ModelDerivatives, ClosedFormFlowJacobians) {
  for (const auto& s : mc().states) {
    const Phase& ph = sys().phase(s.phase);
    if (!ph.has_closed_form()) continue;
    SCOPED_TRACE(s.label);
    for (double t : {0.0, 0.05, 0.3}) {
      Mat dx0(nx(), nx()), dp(nx(), np());
      ph.flow_jacobians(t, s.x, s.p, dx0, dp);
      auto flow_x = [&](const Vec& x) {
        Vec out(nx());
        ph.flow(t, x, s.p, out);
        return out;
      };
      auto flow_p = [&](const Vec& p) {
        Vec out(nx());
        ph.flow(t, s.x, p, out);
        return out;
      };
      // Polynomial in x0, p: the finite differences are exact up to roundoff.
      EXPECT_TRUE(jacobian_near(dx0, central_difference(flow_x, s.x, kStep), kRtol, kAtol))
          << "dphi/dx0 at t = " << t;
      EXPECT_TRUE(jacobian_near(dp, central_difference(flow_p, s.p, kStep), kRtol, kAtol))
          << "dphi/dp at t = " << t;
      // The flow solves the ODE: d/dt phi = f(phi) (central difference in t with
      // step 1e-6 s: exact for the quadratic flow up to roundoff ~1e-16 / 1e-6).
      Vec a(nx()), b(nx()), f(nx()), xt(nx());
      ph.flow(t + 1e-6, s.x, s.p, a);
      ph.flow(t - 1e-6, s.x, s.p, b);
      ph.flow(t, s.x, s.p, xt);
      ph.vector_field(xt, s.p, f);
      EXPECT_LT(((a - b) / 2e-6 - f).cwiseAbs().maxCoeff(), 1e-7) << "phi' = f at t = " << t;
    }
  }
}

/// Samples at which the guards are evaluated: the state samples (every guard of
/// the phase) and the transition points (their guard).
TEST_P(ModelDerivatives, GuardGradients) {
  std::set<int> checked;
  auto check = [&](int gi, const Vec& x, const Vec& p, const std::string& label) {
    SCOPED_TRACE(label + ", guard " + sys().guard(gi).name());
    const Guard& g = sys().guard(gi);
    Vec hx(nx()), hp(np());
    g.gradient(x, p, hx, hp);
    auto h_of_x = [&](const Vec& xx) { return Vec::Constant(1, g.value(xx, p)); };
    auto h_of_p = [&](const Vec& pp) { return Vec::Constant(1, g.value(x, pp)); };
    EXPECT_TRUE(jacobian_near(hx.transpose(), central_difference(h_of_x, x, kStep), kRtol, kAtol))
        << "dh/dx";
    EXPECT_TRUE(jacobian_near(hp.transpose(), central_difference(h_of_p, p, kStep), kRtol, kAtol))
        << "dh/dp";
    checked.insert(gi);
  };
  for (const auto& s : mc().states)
    for (int gi : sys().phase(s.phase).guards()) check(gi, s.x, s.p, s.label);
  for (const auto& t : mc().transitions) check(t.guard, t.x, t.p, t.label);
  for (int gi = 0; gi < sys().num_guards(); ++gi)
    EXPECT_TRUE(checked.count(gi)) << "guard " << sys().guard(gi).name() << " never checked";
}

/// The hot path's forms of the vector field and the guards give what the general
/// forms give: a phase's field kernel the values of vector_field() (bit for bit:
/// the same arithmetic), jacobians_for_columns() those columns of jacobians(),
/// variational_product() the product of the Jacobians,
/// a guard's value_and_rate() its value() and the rate
/// dh/dx . f of its gradient (checked above against finite differences), and the
/// trigonometric form value_and_rate_trig() the same from the library's sin and cos.
TEST_P(ModelDerivatives, HotPathFormsAgreeWithTheGeneralForms) {
  for (const auto& s : mc().states) {
    SCOPED_TRACE(s.label);
    const Phase& ph = sys().phase(s.phase);
    Vec f(nx());
    ph.vector_field(s.x, s.p, f);
    if (ph.field_kernel() != nullptr) {
      Vec fk = Vec::Constant(nx(), std::numeric_limits<double>::quiet_NaN());
      ph.field_kernel()(ph, s.x.data(), s.p.data(), fk.data());
      EXPECT_EQ(fk, f) << "field kernel of phase " << ph.name();
    }
    // The Jacobians for a subset of the parameters (every other one, the last
    // included): those columns as jacobians() gives them, to rounding (1e-13 of
    // the largest entry: the same derivative arithmetic, other directions).
    Mat fx(nx(), nx()), fp(nx(), np()), fx_c(nx(), nx()), fp_c = Mat::Zero(nx(), np());
    ph.jacobians(s.x, s.p, fx, fp);
    // A phase whose forces depend on the positions alone: rows nq.. of f_x are zero in
    // the rate columns nq.. (the variational products skip them).
    const int nq = ph.kinematic_rows();
    if (ph.forces_depend_on_positions_only()) {
      ASSERT_GT(nq, 0) << "phase " << ph.name();
      ASSERT_EQ(2 * nq, nx()) << "phase " << ph.name();
      EXPECT_EQ(fx.bottomRightCorner(nx() - nq, nx() - nq).cwiseAbs().maxCoeff(), 0.0)
          << "phase " << ph.name() << ": d(forces)/d(rates)";
    }
    std::vector<int> columns;
    for (int j = np() - 1; j >= 0; j -= 2) columns.push_back(j);
    ph.jacobians_for_columns(s.x, s.p, columns, fx_c, fp_c);
    const double scale = 1.0 + std::max(fx.cwiseAbs().maxCoeff(), fp.cwiseAbs().maxCoeff());
    EXPECT_LE((fx_c - fx).cwiseAbs().maxCoeff(), 1e-13 * scale) << "df/dx for columns";
    for (int j : columns)
      EXPECT_LE((fp_c.col(j) - fp.col(j)).cwiseAbs().maxCoeff(), 1e-13 * scale) << "df/dp column " << j;
    // The variational product f_x Sx + f_p Sp along 6 columns (rows `columns` of Sp
    // nonzero), where the phase gives it directly: the product of the Jacobians above,
    // to rounding (1e-13 of the largest term).
    const int nc = 6;
    Mat Sx(nx(), nc), Sp = Mat::Zero(np(), nc), dS(nx(), nc);
    for (int i = 0; i < nx(); ++i)
      for (int c = 0; c < nc; ++c) Sx(i, c) = std::sin(1.0 + i + 7.0 * c);  // a fixed, dense S
    for (int j : columns)
      for (int c = 0; c < nc; ++c) Sp(j, c) = std::cos(2.0 + j + 5.0 * c);
    if (ph.variational_product(s.x, s.p, nc, Sx.data(), Sp, columns, dS.data())) {
      const Mat ref = fx * Sx + fp * Sp;
      const double sc = 1.0 + (fx.cwiseAbs() * Sx.cwiseAbs() + fp.cwiseAbs() * Sp.cwiseAbs()).maxCoeff();
      EXPECT_LE((dS - ref).cwiseAbs().maxCoeff(), 1e-13 * sc) << "variational product";
    }
    for (int gi : ph.guards()) {
      const Guard& g = sys().guard(gi);
      SCOPED_TRACE("guard " + g.name());
      Vec hx(nx()), hp(np());
      g.gradient(s.x, s.p, hx, hp);
      const double h_ref = g.value(s.x, s.p), rate_ref = hx.dot(f);
      // Rounding of an expression of O(1) terms, rates of O(10) (m/s, rad/s).
      const double tol_h = 1e-14 * (1.0 + std::abs(h_ref));
      const double tol_rate = 1e-12 * (1.0 + hx.cwiseAbs().dot(f.cwiseAbs()));
      double h, hdot;
      Vec sx(nx()), sp(np());
      g.value_and_rate(s.x, s.p, f, h, hdot, sx, sp);
      EXPECT_NEAR(h, h_ref, tol_h);
      EXPECT_NEAR(hdot, rate_ref, tol_rate);
      const int a = g.trig_state();
      if (a >= 0) {
        ASSERT_LT(a, nx());
        g.value_and_rate_trig(s.x, s.p, f, std::sin(s.x[a]), std::cos(s.x[a]), h, hdot);
        EXPECT_NEAR(h, h_ref, tol_h);
        EXPECT_NEAR(hdot, rate_ref, tol_rate);
      }
    }
  }
}

TEST_P(ModelDerivatives, ResetJacobians) {
  auto check = [&](int gi, const Vec& x, const Vec& p, const std::string& label) {
    const Guard& g = sys().guard(gi);
    if (g.is_failure()) return;
    SCOPED_TRACE(label + ", guard " + g.name());
    const int n = nx() + np();
    Mat D(n, n);
    g.reset_jacobian(x, p, D);
    auto reset = [&](const Vec& u) {
      Vec xp(nx()), pp(np());
      g.reset(u.head(nx()), u.tail(np()), xp, pp);
      return stack(xp, pp);
    };
    EXPECT_TRUE(jacobian_near(D, central_difference(reset, stack(x, p), kStep), kRtol, kAtol));
  };
  for (const auto& s : mc().states)
    for (int gi : sys().phase(s.phase).guards()) check(gi, s.x, s.p, s.label);
  for (const auto& t : mc().transitions) check(t.guard, t.x, t.p, t.label);
}

/// One classical Runge-Kutta step (two half steps) of the phase's vector field:
/// for the tiny |tau| <~ 1e-5 s used below its error ~|tau|^5 |f^(5)| is far
/// below roundoff.
Vec rk4(const Phase& ph, const Vec& x, const Vec& p, double tau) {
  const Eigen::Index n = x.size();
  Vec y = x, k1(n), k2(n), k3(n), k4(n);
  const double h = tau / 2.0;
  for (int i = 0; i < 2; ++i) {
    ph.vector_field(y, p, k1);
    ph.vector_field(y + 0.5 * h * k1, p, k2);
    ph.vector_field(y + 0.5 * h * k2, p, k3);
    ph.vector_field(y + h * k3, p, k4);
    y += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  return y;
}

/// The saltation matrix as the derivative of a map, computed without any of the
/// library's derivatives: a state (x, p) near the guard at a fixed time t* is
/// flowed (in the phase before the event, extended across the guard if needed)
/// for the time tau(x, p) that puts it on the guard, reset, and flowed back by
/// -tau in the phase after the event:
///   N(x, p) = phi_plus(-tau, Delta(phi_minus(tau, x, p), p)).
/// N maps the state "just before" the event to the state "just after" at the
/// same time t* (the limit eps -> 0 of the map x(t* - eps) -> x(t* + eps), with
/// the flows over the common 2 eps removed), so dN/d(x, p) at a point on the
/// guard is exactly the saltation matrix.
Vec saltation_map(const HybridSystem& sys, int guard, int phase, const Vec& u) {
  const int nx = sys.num_states(), np = sys.num_p();
  const Vec x = u.head(nx), p = u.tail(np);
  const Guard& g = sys.guard(guard);
  const Phase& before = sys.phase(phase);
  const Phase& after = sys.phase(g.target_phase(phase));
  auto H = [&](double tau) { return g.value(rk4(before, x, p, tau), p); };
  // Secant iteration for H(tau) = 0 from tau = 0 (|tau| ~ perturbation / |hdot|).
  const double d = 1e-7;
  const double slope = (H(d) - H(-d)) / (2.0 * d);
  double t0 = 0.0, h0 = H(0.0);
  double t1 = -h0 / slope, h1 = H(t1);
  for (int it = 0; it < 50 && h1 != 0.0 && h1 != h0; ++it) {
    const double t2 = t1 - h1 * (t1 - t0) / (h1 - h0);
    t0 = t1;
    h0 = h1;
    t1 = t2;
    h1 = H(t1);
    if (std::abs(t1 - t0) <= 1e-19) break;
  }
  const Vec xe = rk4(before, x, p, t1);
  Vec xp(nx), pp(np);
  g.reset(xe, p, xp, pp);
  return stack(rk4(after, xp, pp, -t1), pp);
}

TEST_P(ModelDerivatives, SaltationMatrices) {
  for (const auto& t : mc().transitions) {
    SCOPED_TRACE(t.label);
    const Guard& g = sys().guard(t.guard);
    // The sample lies on the guard, with the flow crossing it in its direction.
    Vec f(nx()), hx(nx()), hp(np());
    sys().phase(t.phase).vector_field(t.x, t.p, f);
    g.gradient(t.x, t.p, hx, hp);
    ASSERT_NEAR(g.value(t.x, t.p), 0.0, 1e-12) << "sample not on the guard";
    ASSERT_LT(std::abs(hx.dot(f)), 1e300);
    if (g.direction() == CrossingDirection::kDecreasing) ASSERT_LT(hx.dot(f), -1e-3);
    const Mat Xi = stridemap::saltation_matrix(sys(), t.guard, t.phase, t.x, t.p);
    auto N = [&](const Vec& u) { return saltation_map(sys(), t.guard, t.phase, u); };
    // N is smooth; its evaluation is accurate to roundoff (secant to |h| ~ eps,
    // RK4 over |tau| ~ 1e-5 s), so the budget of the closed-form checks applies,
    // with a 10x wider relative tolerance for the nested root solve.
    EXPECT_TRUE(jacobian_near(Xi, central_difference(N, stack(t.x, t.p), kStep), 10 * kRtol,
                              10 * kAtol));
  }
}

TEST_P(ModelDerivatives, EnergyGradient) {
  if (!mc().has_energy) return;  // the model defines no energy (NaN)
  for (const auto& s : mc().states) {
    SCOPED_TRACE(s.label);
    Vec ex(nx()), ep(np());
    sys().energy_gradient(s.phase, s.x, s.p, ex, ep);
    auto E_x = [&](const Vec& x) { return Vec::Constant(1, sys().energy(s.phase, x, s.p)); };
    auto E_p = [&](const Vec& p) { return Vec::Constant(1, sys().energy(s.phase, s.x, p)); };
    EXPECT_TRUE(jacobian_near(ex.transpose(), central_difference(E_x, s.x, kStep), kRtol, kAtol))
        << "dE/dx";
    EXPECT_TRUE(jacobian_near(ep.transpose(), central_difference(E_p, s.p, kStep), kRtol, kAtol))
        << "dE/dp";
  }
}

TEST_P(ModelDerivatives, SectionLiftAndProjectionJacobians) {
  if (mc().sections.empty()) return;  // nothing to check for this model
  for (const auto& s : mc().sections) {
    SCOPED_TRACE("section " + s.section->name());
    const Section& sec = *s.section;
    const int nz = sec.dim();
    Mat xz(nx(), nz), xp(nx(), np()), pz(np(), nz), pp(np(), np());
    sec.lift_jacobian(s.z, s.p, xz, xp, pz, pp);
    auto lift_z = [&](const Vec& z) {
      Vec x0(nx()), p0(np());
      sec.lift(z, s.p, x0, p0);
      return stack(x0, p0);
    };
    auto lift_p = [&](const Vec& p) {
      Vec x0(nx()), p0(np());
      sec.lift(s.z, p, x0, p0);
      return stack(x0, p0);
    };
    Mat dz(nx() + np(), nz), dp(nx() + np(), np());
    dz << xz, pz;
    dp << xp, pp;
    EXPECT_TRUE(jacobian_near(dz, central_difference(lift_z, s.z, kStep), kRtol, kAtol))
        << "d(x0, p0)/dz";
    EXPECT_TRUE(jacobian_near(dp, central_difference(lift_p, s.p, kStep), kRtol, kAtol))
        << "d(x0, p0)/dp";
    // The lift lands on the section: projecting it gives z back (exact copy of
    // coordinates up to roundoff).
    if (s.round_trip) {
      Vec x0(nx()), p0(np()), z(nz);
      sec.lift(s.z, s.p, x0, p0);
      sec.project(x0, p0, z);
      EXPECT_LT((z - s.z).cwiseAbs().maxCoeff(), 1e-14);
    }
    Mat zx(nz, nx()), zp(nz, np());
    sec.project_jacobian(s.x_end, s.p, zx, zp);
    auto proj_x = [&](const Vec& x) {
      Vec z(nz);
      sec.project(x, s.p, z);
      return z;
    };
    auto proj_p = [&](const Vec& p) {
      Vec z(nz);
      sec.project(s.x_end, p, z);
      return z;
    };
    EXPECT_TRUE(jacobian_near(zx, central_difference(proj_x, s.x_end, kStep), kRtol, kAtol))
        << "dz/dx";
    EXPECT_TRUE(jacobian_near(zp, central_difference(proj_p, s.p, kStep), kRtol, kAtol))
        << "dz/dp";
  }
}

TEST_P(ModelDerivatives, PolicyJacobians) {
  if (mc().policies.empty()) return;  // nothing to check for this model
  for (const auto& pol : mc().policies) {
    const StridePolicy& P = *pol.policy;
    const Vec theta = P.parameters();
    const int nth = P.num_parameters();
    for (const auto& e : pol.events) {
      SCOPED_TRACE(pol.label + ", event " +
                   (e.event == kStrideStart ? std::string("stride start")
                                            : sys().guard(e.event).name()) +
                   " into " + sys().phase(e.phase).name());
      ASSERT_TRUE(P.acts_on(e.event));
      Mat px(np(), nx()), pp(np(), np()), pt(np(), nth);
      P.apply_jacobian(e.event, e.phase, e.x, e.p, theta, px, pp, pt);
      auto apply = [&](const Vec& x, const Vec& p, const Vec& th) {
        Vec out(np());
        P.apply(e.event, e.phase, x, p, th, out);
        return out;
      };
      auto by_x = [&](const Vec& x) { return apply(x, e.p, theta); };
      auto by_p = [&](const Vec& p) { return apply(e.x, p, theta); };
      auto by_t = [&](const Vec& th) { return apply(e.x, e.p, th); };
      EXPECT_TRUE(jacobian_near(px, central_difference(by_x, e.x, kStep), kRtol, kAtol)) << "dp+/dx";
      EXPECT_TRUE(jacobian_near(pp, central_difference(by_p, e.p, kStep), kRtol, kAtol)) << "dp+/dp";
      EXPECT_TRUE(jacobian_near(pt, central_difference(by_t, theta, kStep), kRtol, kAtol))
          << "dp+/dtheta";
    }
  }
}

INSTANTIATE_TEST_SUITE_P(AllModels, ModelDerivatives, ::testing::ValuesIn(model_names()),
                         [](const ::testing::TestParamInfo<std::string>& i) { return i.param; });

// --- Closed-form derivatives of the test systems and model helpers ----------------

TEST(SaltationClosedForm, BouncingBall) {
  // Xi = Delta_x + (f+ - Delta_x f-) h_x^T / (h_x . f-) with Delta_x = diag(1, 1,
  // 1, -e), f- = (xd, v, 0, -g), f+ = (xd, -e v, 0, -g), h_x = e_y:
  // in (y, yd): [[-e, 0], [-(1 + e) g / v, -e]]; x and xd rows are
  // [1, -(xd - xd)/v = 0, ...] so identity there. Column of e: d yd+/de = -v.
  const double g = 9.81, e = 0.8, v = -3.0, xd = 0.4;
  for (bool closed_form : {false, true}) {
    BouncingBall ball(closed_form, g, e);
    const Vec x = vec({0.1, 0.0, xd, v});
    const Mat Xi = stridemap::saltation_matrix(ball, BouncingBall::kImpact, BouncingBall::kFlight,
                                               x, ball.initial_p());
    Mat expect = Mat::Identity(6, 6);
    expect(1, 1) = -e;
    expect(3, 1) = -(1.0 + e) * g / v;
    expect(3, 3) = -e;
    expect(3, 4 + BouncingBall::kRestitution) = -v;
    // A few arithmetic operations: roundoff only.
    EXPECT_LT((Xi - expect).cwiseAbs().maxCoeff(), 1e-13) << Xi;
  }
}

TEST(SaltationClosedForm, FixedTimeMapAcrossAnImpact) {
  // The literal definition: the map M from the state at t* - eps to the state at
  // t* + eps across the impact at t*. Its derivative is Phi(eps) Xi Phi(eps)
  // with the closed-form flow Jacobian Phi(eps) = [[I, eps I, d/dg], [0, I]] of
  // the extended state [x; p]. The closed-form phase is used, so M itself is
  // exact up to the roundoff of the event-time root.
  const double g = 9.81, e = 0.8, eps = 1e-3;
  BouncingBall ball(true, g, e);
  const Vec p = ball.initial_p();
  const Vec x_star = vec({0.1, 0.0, 0.4, -3.0});
  Vec x_minus(4);
  ball.phase(BouncingBall::kFlight).flow(-eps, x_star, p, x_minus);
  auto M = [&](const Vec& u) {
    Workspace ws;
    const stridemap::SimulationResult r = stridemap::simulate(
        ball, nullptr, nullptr, BouncingBall::kFlight, u.head(4), u.tail(2), nullptr, 2.0 * eps,
        SimulationOptions(), ws);
    EXPECT_EQ(r.events.size(), 1u);
    return stack(r.x, r.q);
  };
  Mat Phi = Mat::Identity(6, 6);
  Phi(0, 2) = Phi(1, 3) = eps;
  Phi(1, 4 + BouncingBall::kGravity) = -0.5 * eps * eps;
  Phi(3, 4 + BouncingBall::kGravity) = -eps;
  const Mat Xi = stridemap::saltation_matrix(ball, BouncingBall::kImpact, BouncingBall::kFlight,
                                             x_star, p);
  const Vec u = stack(x_minus, p);
  const Mat fd = central_difference(M, u, kStep);
  // Closed-form flows and a root located to ~1e-15 s: the budget of the model
  // functions applies (roundoff / h ~ 1e-10 relative).
  EXPECT_TRUE(jacobian_near(Phi * Xi * Phi, fd, kRtol, kAtol));
  // The simulator's own sensitivities across the event agree as well.
  Workspace ws;
  const Mat S0 = Mat::Identity(6, 6);
  const stridemap::SimulationResult r = stridemap::simulate(
      ball, nullptr, nullptr, BouncingBall::kFlight, x_minus, p, &S0, 2.0 * eps, SimulationOptions(), ws);
  EXPECT_TRUE(jacobian_near(r.S, fd, kRtol, kAtol));
}

TEST(SaltationClosedForm, FailureGuardHasNoSaltationMatrix) {
  // A failure guard ends the stride: there is no phase after it.
  Slip slip;
  EXPECT_THROW(stridemap::saltation_matrix(slip, slip.guard_index("fall"), Slip::kFlight,
                                           vec({0.0, 0.0, 1.0, -1.0}), slip.initial_p()),
               stridemap::InvalidArgument);
}

TEST(BoundingLegAngle, GradientMatchesFiniteDifferences) {
  Bounding b;
  Vec p = b.initial_p();
  p[Bounding::kToeA] = 0.35;
  p[Bounding::kToeP] = -0.3;
  const Vec x = vec({0.02, 0.3, 0.07, 1.0, 0.0, 0.0});
  for (Bounding::Leg leg : {Bounding::kAnterior, Bounding::kPosterior}) {
    SCOPED_TRACE(leg == Bounding::kAnterior ? "anterior" : "posterior");
    Vec gx(6), gp(14);
    Bounding::leg_angle(leg, x, p, gx, gp);
    Vec tx(6), tp(14);
    auto by_x = [&](const Vec& xx) { return Vec::Constant(1, Bounding::leg_angle(leg, xx, p, tx, tp)); };
    auto by_p = [&](const Vec& pp) { return Vec::Constant(1, Bounding::leg_angle(leg, x, pp, tx, tp)); };
    EXPECT_TRUE(jacobian_near(gx.transpose(), central_difference(by_x, x, kStep), kRtol, kAtol));
    EXPECT_TRUE(jacobian_near(gp.transpose(), central_difference(by_p, p, kStep), kRtol, kAtol));
  }
}

// ===========================================================================
// Whole return maps
// ===========================================================================

/// Tight integration for finite differences of whole maps (see the file comment).
SimulationOptions map_options(IntegratorKind kind) {
  SimulationOptions o;
  o.integrator = kind;
  o.rtol = 1e-12;
  o.atol = 1e-12;
  return o;
}

struct MapCase {
  std::string name;
  std::function<std::shared_ptr<const ReturnMap>(IntegratorKind)> make;
  Vec z;
  /// Optional closed-form dP/dz, dP/dalpha and d period/d[z; alpha].
  std::function<void(const Vec& z, const Vec& alpha, Mat& DP, Mat& DA, Vec& dT)> exact;
};

std::shared_ptr<const ReturnMap> slip_map(IntegratorKind kind) {
  auto s = std::make_shared<Slip>();
  return std::make_shared<ReturnMap>(
      s, std::make_shared<FixedControls>(*s, std::vector<std::string>{"touchdown_angle"}, vec({0.3})),
      s->apex_section(), map_options(kind));
}

std::shared_ptr<const StridePolicy> bounding_fixed_controls(const Bounding& b) {
  return std::make_shared<FixedControls>(
      b, std::vector<std::string>{"touchdown_anterior", "touchdown_posterior"}, vec({0.2, 0.26}));
}

const std::vector<MapCase>& map_cases() {
  static const std::vector<MapCase> cases = {
      {"SlipApex", slip_map, vec({1.0, 5.0}), nullptr},
      {"BoundingAnteriorTouchdown",
       [](IntegratorKind kind) -> std::shared_ptr<const ReturnMap> {
         auto b = std::make_shared<Bounding>();
         return std::make_shared<ReturnMap>(b, bounding_fixed_controls(*b),
                                            b->anterior_touchdown_section(), map_options(kind));
       },
       bounding_fixed_point(), nullptr},
      {"BoundingApex",
       [](IntegratorKind kind) -> std::shared_ptr<const ReturnMap> {
         auto b = std::make_shared<Bounding>();
         return std::make_shared<ReturnMap>(b, bounding_fixed_controls(*b), b->apex_section(),
                                            map_options(kind));
       },
       // The apex (after both stances) of the passive fixed-point stride.
       vec({0.323086251676543, 0.0, 1.2, -4.68564862065332}), nullptr},
      // The two factors of (23) from the passive fixed point: anterior touchdown to
      // posterior liftoff, and the flight from that posterior liftoff state (the
      // fixed point's stride, with a ~10 ms final flight).
      {"BoundingFirstFactor",
       [](IntegratorKind kind) -> std::shared_ptr<const ReturnMap> {
         auto b = std::make_shared<Bounding>();
         return std::make_shared<ReturnMap>(b, bounding_fixed_controls(*b),
                                            b->anterior_touchdown_to_posterior_liftoff_section(),
                                            map_options(kind));
       },
       bounding_fixed_point(), nullptr},
      {"BoundingFlightFactor",
       [](IntegratorKind kind) -> std::shared_ptr<const ReturnMap> {
         auto b = std::make_shared<Bounding>();
         return std::make_shared<ReturnMap>(b, bounding_fixed_controls(*b),
                                            b->posterior_liftoff_to_anterior_touchdown_section(),
                                            map_options(kind));
       },
       // G z_bar of the fixed point (its posterior liftoff state, eq. 16), but
       // rising at 0.10 m/s instead of 0.049, so that the flight lasts ~40 ms.
       vec({0.322965936451375, 0.023206545975564, 1.2, 0.10, -4.685648620654215}), nullptr},
      {"BoundingController",
       [](IntegratorKind kind) -> std::shared_ptr<const ReturnMap> {
         auto b = std::make_shared<Bounding>();
         return std::make_shared<ReturnMap>(
             b, std::make_shared<BoundingController>(*b, bounding_gait(), 0.4, 0.5, 0.1),
             b->anterior_touchdown_section(), map_options(kind));
       },
       // Off the gait, so that the energy controller applies nonzero torques;
       // chosen so that the final flight lasts ~45 ms (the perturbations keep the
       // event sequence: a shorter flight puts td_a near lo_p, where the
       // sequence changes and finite differences straddle the switch).
       bounding_fixed_point() + vec({-0.002, 0.0, 0.03, -0.05, -0.1}), nullptr},
      {"MinitaurVirtualPivot",
       [](IntegratorKind kind) -> std::shared_ptr<const ReturnMap> {
         auto m = std::make_shared<Minitaur>();
         return std::make_shared<ReturnMap>(m, minitaur_policy(*m), m->posterior_liftoff_section(),
                                            map_options(kind));
       },
       minitaur_z(), nullptr},
      {"BouncingBallOde",
       [](IntegratorKind kind) -> std::shared_ptr<const ReturnMap> {
         return std::make_shared<ReturnMap>(std::make_shared<BouncingBall>(false, 9.81, 0.8), nullptr,
                                            std::make_shared<BallImpactSection>(), map_options(kind));
       },
       vec({0.4, -3.0}),
       // P = (xd, e yd), T = -2 e yd / g; alpha = (g, e).
       [](const Vec& z, const Vec& a, Mat& DP, Mat& DA, Vec& dT) {
         const double g = a[0], e = a[1];
         DP = Mat::Zero(2, 2);
         DP(0, 0) = 1.0;
         DP(1, 1) = e;
         DA = Mat::Zero(2, 2);
         DA(1, 1) = z[1];
         dT = vec({0.0, -2.0 * e / g, 2.0 * e * z[1] / (g * g), -2.0 * z[1] / g});
       }},
  };
  return cases;
}

using MapParam = std::tuple<std::string, IntegratorKind>;

class ReturnMapDerivatives : public ::testing::TestWithParam<MapParam> {};

TEST_P(ReturnMapDerivatives, StateAndParameterJacobians) {
  const std::string name = std::get<0>(GetParam());
  const IntegratorKind kind = std::get<1>(GetParam());
  const MapCase* mcase = nullptr;
  for (const auto& c : map_cases())
    if (c.name == name) mcase = &c;
  ASSERT_NE(mcase, nullptr);
  const auto map = mcase->make(kind);
  const Vec z = mcase->z, alpha = map->alpha();
  const int nz = map->dim(), na = map->num_alpha();
  Workspace ws;
  const StrideEvaluation ev = map->evaluate(z, alpha, Derivatives::kStateAndParameters, ws);
  ASSERT_EQ(ev.jacobian.rows(), nz);
  ASSERT_EQ(ev.jacobian.cols(), nz);
  ASSERT_EQ(ev.parameter_jacobian.rows(), nz);
  ASSERT_EQ(ev.parameter_jacobian.cols(), na);
  ASSERT_EQ(ev.period_gradient.size(), nz + na);

  std::vector<int> sequence;
  for (const auto& e : ev.simulation.events) sequence.push_back(e.guard);
  // P and the period as one output, as functions of z and of alpha. The
  // perturbed strides must take the same event sequence, or the finite
  // differences would straddle a switch of the hybrid map.
  auto out = [&](const Vec& zz, const Vec& aa) {
    const StrideEvaluation e = map->evaluate(zz, aa, Derivatives::kNone, ws);
    std::vector<int> seq;
    for (const auto& r : e.simulation.events) seq.push_back(r.guard);
    EXPECT_EQ(seq, sequence) << "the event sequence changed under a perturbation";
    Vec v(nz + 1);
    v << e.z, e.period;
    return v;
  };
  // Map step: see the file comment (integration noise ~1e-12 / h = 1e-5).
  const double step = 1e-5;
  const Mat Fz = central_difference([&](const Vec& zz) { return out(zz, alpha); }, z, step);
  const Mat Fa = central_difference([&](const Vec& aa) { return out(z, aa); }, alpha, step);
  // Expected agreement ~1e-6 relative to the row (noise 1e-7, truncation
  // ~1e-10 |P'''|); 2e-5 leaves room for the stiff bounding stance where
  // |P'''| is large. atol covers entries that vanish exactly.
  const double rtol = 2e-5, atol = 1e-7;
  EXPECT_TRUE(jacobian_near(ev.jacobian, Fz.topRows(nz), rtol, atol)) << "dP/dz";
  EXPECT_TRUE(jacobian_near(ev.parameter_jacobian, Fa.topRows(nz), rtol, atol)) << "dP/dalpha";
  Mat dT(1, nz + na);
  dT << Fz.bottomRows(1), Fa.bottomRows(1);
  EXPECT_TRUE(jacobian_near(ev.period_gradient.transpose(), dT, rtol, atol)) << "dT/d(z, alpha)";

  // kState gives the same dP/dz (the parameter columns do not couple back).
  const StrideEvaluation ev_state = map->evaluate(z, alpha, Derivatives::kState, ws);
  ASSERT_EQ(ev_state.jacobian.rows(), nz);
  // Different column counts change the ODE's error norm (the sensitivities are
  // error-controlled), so only agreement to the integration tolerance.
  EXPECT_TRUE(jacobian_near(ev_state.jacobian, ev.jacobian, 1e-8, 1e-9)) << "kState vs kStateAndParameters";
  EXPECT_EQ(ev_state.parameter_jacobian.size(), 0);

  if (mcase->exact) {
    Mat DP, DA;
    Vec dTe;
    mcase->exact(z, alpha, DP, DA, dTe);
    // Closed form vs sensitivities integrated at rtol 1e-12: 1e-9 is generous.
    EXPECT_TRUE(jacobian_near(ev.jacobian, DP, 1e-9, 1e-10)) << "dP/dz closed form";
    EXPECT_TRUE(jacobian_near(ev.parameter_jacobian, DA, 1e-9, 1e-10)) << "dP/dalpha closed form";
    EXPECT_TRUE(jacobian_near(ev.period_gradient.transpose(), dTe.transpose(), 1e-9, 1e-10))
        << "dT closed form";
  }
}

std::vector<std::string> map_names() {
  std::vector<std::string> v;
  for (const auto& c : map_cases()) v.push_back(c.name);
  return v;
}

INSTANTIATE_TEST_SUITE_P(
    AllMaps, ReturnMapDerivatives,
    ::testing::Combine(::testing::ValuesIn(map_names()),
                       ::testing::Values(IntegratorKind::kCvodes, IntegratorKind::kArkode,
                                         IntegratorKind::kDop853)),
    [](const ::testing::TestParamInfo<MapParam>& i) {
      return std::get<0>(i.param) +
             "_" + stridemap::integrator_name(std::get<1>(i.param));
    });

TEST(SensitivityErrorControl, ExcludingSensitivitiesKeepsTheJacobians) {
  // With the sensitivities excluded from the error test the steps follow the
  // state alone; the variational equation is then integrated with the state's
  // steps, accurate to ~the same order for these smooth phases, so dP/dz still
  // matches the error-controlled Jacobian to ~1e-6 relative.
  for (IntegratorKind kind : {IntegratorKind::kCvodes, IntegratorKind::kArkode, IntegratorKind::kDop853}) {
    SCOPED_TRACE(stridemap::integrator_name(kind));
    auto b = std::make_shared<Bounding>();
    SimulationOptions o = map_options(kind);
    const ReturnMap controlled(b, bounding_fixed_controls(*b), b->anterior_touchdown_section(), o);
    o.sensitivity_error_control = false;
    const ReturnMap free_steps(b, bounding_fixed_controls(*b), b->anterior_touchdown_section(), o);
    Workspace ws;
    const StrideEvaluation a = controlled.evaluate(bounding_fixed_point(), Derivatives::kStateAndParameters, ws);
    const StrideEvaluation c = free_steps.evaluate(bounding_fixed_point(), Derivatives::kStateAndParameters, ws);
    // The state is integrated to the same tolerance either way.
    EXPECT_LT((a.z - c.z).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_TRUE(jacobian_near(c.jacobian, a.jacobian, 1e-6, 1e-8));
    EXPECT_TRUE(jacobian_near(c.parameter_jacobian, a.parameter_jacobian, 1e-6, 1e-8));
  }
}

}  // namespace
}  // namespace stridemap_test
