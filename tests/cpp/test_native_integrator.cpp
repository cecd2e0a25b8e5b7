/// @file
/// The native DOP853 backend (dop853.hpp): closed forms on the solver alone
/// (order of convergence, root location, two roots in one step, a tangential
/// touch, a dip through zero and back within one step, with and without root
/// rates), agreement with CVODES on every model's stride and Jacobian, and no
/// heap allocation inside a warm stride.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <new>
#include <vector>

#include "fixtures.hpp"
#include "stridemap/analysis/return_map.hpp"
#include "stridemap/control/bounding_controller.hpp"
#include "stridemap/control/fixed_controls.hpp"
#include "stridemap/control/pronk_pitch_control.hpp"
#include "stridemap/control/virtual_pivot.hpp"
#include "stridemap/core/sincos.hpp"
#include "stridemap/hybrid/dop853.hpp"
#include "stridemap/models/bounding.hpp"
#include "stridemap/models/minitaur.hpp"
#include "stridemap/models/pronking.hpp"
#include "stridemap/models/slip.hpp"

// --- Counting heap allocations ---------------------------------------------------------
// Every heap allocation of this test binary is counted while counting is on (by
// AllocationCounter below): the replaced global operator new, and malloc and its
// relatives (Eigen allocates with malloc), interposed on glibc's own. Under
// AddressSanitizer, which owns malloc, only operator new is counted.
namespace {
std::atomic<long> g_allocations{0};
std::atomic<bool> g_counting{false};
inline void count_allocation() {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
}
}  // namespace

#if defined(__SANITIZE_ADDRESS__)
#define STRIDEMAP_COUNT_MALLOC 0
#else
#define STRIDEMAP_COUNT_MALLOC 1
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);
void* malloc(std::size_t n) {
  count_allocation();
  return __libc_malloc(n);
}
void* calloc(std::size_t a, std::size_t b) {
  count_allocation();
  return __libc_calloc(a, b);
}
void* realloc(void* p, std::size_t n) {
  count_allocation();
  return __libc_realloc(p, n);
}
void* aligned_alloc(std::size_t a, std::size_t n) {
  count_allocation();
  return __libc_memalign(a, n);
}
void* memalign(std::size_t a, std::size_t n) {
  count_allocation();
  return __libc_memalign(a, n);
}
int posix_memalign(void** p, std::size_t a, std::size_t n) {
  count_allocation();
  *p = __libc_memalign(a, n);
  return *p ? 0 : 12;  // ENOMEM
}
void free(void* p) { __libc_free(p); }
}
#endif

void* operator new(std::size_t size) {
#if !STRIDEMAP_COUNT_MALLOC
  count_allocation();
#endif
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
// The nothrow forms too (std::stable_sort allocates with them), so that every
// new is paired with the delete below.
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
#if !STRIDEMAP_COUNT_MALLOC
  count_allocation();
#endif
  return std::malloc(size == 0 ? 1 : size);
}
void* operator new[](std::size_t size, const std::nothrow_t& tag) noexcept { return operator new(size, tag); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace stridemap_test {
namespace {

using namespace stridemap;

/// Counts the allocations made during its lifetime.
class AllocationCounter {
 public:
  AllocationCounter() {
    g_allocations = 0;
    g_counting = true;
  }
  ~AllocationCounter() { g_counting = false; }
  long count() const { return g_allocations.load(); }
};

// --- Small problems on the solver alone ------------------------------------------------

/// x'' = -w^2 x, y = (x, x'), with root functions given by a callback of (t, y).
class Oscillator final : public OdeProblem {
 public:
  explicit Oscillator(double w) : w_(w) {}
  void rhs(double, const double* y, double* ydot) override {
    ydot[0] = y[1];
    ydot[1] = -w_ * w_ * y[0];
  }
  void roots(double, const double*, double*) override {}

 private:
  double w_;
};

/// y' = 1 from y = 0 (so y = t), with root functions of y and their rates.
class Clock final : public OdeProblem {
 public:
  using Fn = double (*)(double);
  Clock(std::vector<Fn> g, std::vector<Fn> dg, bool rates) : g_(std::move(g)), dg_(std::move(dg)), rates_(rates) {}
  void rhs(double, const double*, double* ydot) override { ydot[0] = 1.0; }
  void roots(double, const double* y, double* g) override {
    for (std::size_t i = 0; i < g_.size(); ++i) g[i] = g_[i](y[0]);
  }
  bool root_rates(double, const double* y, const double* ydot, double* gdot) override {
    if (!rates_) return false;
    for (std::size_t i = 0; i < dg_.size(); ++i) gdot[i] = dg_[i](y[0]) * ydot[0];
    return true;
  }

 private:
  std::vector<Fn> g_, dg_;
  bool rates_;
};

TEST(Dop853, ConvergesWithOrderEightOnTheLinearOscillator) {
  // Fixed steps h (max_step = first_step = h; tolerances so loose that no step is
  // rejected) over one period of x'' = -x from (1, 0): the global error is C h^8.
  // The slope of log(error) against log(h) between h = T/12 and T/48 must be the
  // method's order within 0.5 (the errors, 1e-6 ... 1e-11, are far above rounding).
  const double T = 2.0 * M_PI;
  std::vector<double> logh, loge;
  for (int steps : {12, 16, 24, 32, 48}) {
    Oscillator osc(1.0);
    Dop853Solver s(2, 0);
    const double h = T / steps, y0[2] = {1.0, 0.0};
    s.start(osc, 0.0, y0, nullptr, T, 1e3, 1e3, 100000, h, 2, h);
    double t = 0.0, y[2];
    ASSERT_EQ(s.advance(false, t, y), OdeStop::kStopTime);
    EXPECT_EQ(s.rejected_steps(), 0);
    EXPECT_EQ(s.steps(), steps);
    logh.push_back(std::log(h));
    loge.push_back(std::log(std::hypot(y[0] - 1.0, y[1])));
  }
  const double n = static_cast<double>(logh.size());
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < logh.size(); ++i) {
    sx += logh[i];
    sy += loge[i];
    sxx += logh[i] * logh[i];
    sxy += logh[i] * loge[i];
  }
  const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  EXPECT_NEAR(slope, 8.0, 0.5);
}

TEST(Dop853, AdaptiveStepsMeetTheToleranceOnTheOscillator) {
  // Ten periods at rtol = atol = 1e-10: the global error stays within a small
  // multiple of the tolerance times the number of periods (no error
  // accumulation beyond linear growth), and the dense output between steps is of
  // the same accuracy (7th-order interpolant).
  Oscillator osc(3.0);
  Dop853Solver s(2, 0);
  const double y0[2] = {1.0, 0.0}, T = 10.0 * 2.0 * M_PI / 3.0;
  s.start(osc, 0.0, y0, nullptr, T, 1e-10, 1e-10, 100000, 0.0, 2, 0.0);
  double t = 0.0, y[2], worst_dense = 0.0, t_prev = 0.0;
  for (;;) {
    const OdeStop stop = s.advance(true, t, y);
    double yi[2];
    const double tm = 0.5 * (t_prev + t);
    s.interpolate(tm, yi);
    worst_dense = std::max(worst_dense, std::abs(yi[0] - std::cos(3.0 * tm)));
    t_prev = t;
    if (stop == OdeStop::kStopTime) break;
  }
  EXPECT_DOUBLE_EQ(t, T);
  EXPECT_LT(std::abs(y[0] - 1.0), 1e-8);
  EXPECT_LT(std::abs(y[1]), 3e-8);  // x' = -3 sin(3t): three times the scale
  EXPECT_LT(worst_dense, 1e-8);
}

double level_06(double y) { return 0.6 - y; }
double level_04(double y) { return 0.4 - y; }
double minus_one(double) { return -1.0; }

TEST(Dop853, OfTwoRootsInOneStepTheEarlierFires) {
  // y = t crosses 0.4 and 0.6 inside one step of size 1: the root at 0.4 is
  // located (to the bracket tolerance) and only it is reported.
  Clock c({level_06, level_04}, {minus_one, minus_one}, true);
  Dop853Solver s(1, 2);
  const double y0[1] = {0.0};
  const int dirs[2] = {-1, -1};
  s.start(c, 0.0, y0, dirs, 10.0, 1e-10, 1e-10, 1000, 0.0, 1, 1.0);
  double t = 0.0, y[1];
  ASSERT_EQ(s.advance(false, t, y), OdeStop::kRoot);
  EXPECT_NEAR(t, 0.4, 1e-13);
  EXPECT_EQ(s.steps(), 1);
  int found[2];
  s.root_info(found);
  EXPECT_EQ(found[0], 0);
  EXPECT_EQ(found[1], -1);
}

double touch(double y) { return (y - 0.5) * (y - 0.5); }
double dtouch(double y) { return 2.0 * (y - 0.5); }
double dip(double y) { return (y - 0.5) * (y - 0.5) - 1e-4; }

TEST(Dop853, TangentialTouchDoesNotFire) {
  // g = (t - 0.5)^2 reaches zero at t = 0.5 without changing sign: no event, with
  // rates or without.
  for (bool rates : {true, false}) {
    SCOPED_TRACE(rates ? "with rates" : "without rates");
    Clock c({touch}, {dtouch}, rates);
    Dop853Solver s(1, 1);
    const double y0[1] = {0.0};
    const int dirs[1] = {-1};
    s.start(c, 0.0, y0, dirs, 2.0, 1e-10, 1e-10, 1000, 0.0, 1, 1.0);
    double t = 0.0, y[1];
    EXPECT_EQ(s.advance(false, t, y), OdeStop::kStopTime);
    EXPECT_DOUBLE_EQ(t, 2.0);
  }
}

TEST(Dop853, DipThroughZeroAndBackWithinOneStepFires) {
  // g = (t - 0.5)^2 - 1e-4 is positive at both ends of the single step [0, 1] but
  // negative on (0.49, 0.51). With root rates the extremum test finds it (the
  // rates point down at 0 and up at 1); without them the interior points of the
  // interpolant do (0.5 is one). The first zero, 0.49, fires.
  for (bool rates : {true, false}) {
    SCOPED_TRACE(rates ? "with rates" : "without rates");
    Clock c({dip}, {dtouch}, rates);
    Dop853Solver s(1, 1);
    const double y0[1] = {0.0};
    const int dirs[1] = {-1};
    s.start(c, 0.0, y0, dirs, 1.0, 1e-10, 1e-10, 1000, 0.0, 1, 1.0);
    double t = 0.0, y[1];
    ASSERT_EQ(s.advance(false, t, y), OdeStop::kRoot);
    EXPECT_EQ(s.steps(), 1);
    EXPECT_NEAR(t, 0.49, 1e-13);
  }
}

TEST(Dop853, RootExactlyAtAStepEndFires) {
  // A step that lands exactly on the zero of g = 0.5 - y (first step 0.5): the
  // root is reported there, once.
  Clock c({[](double y) { return 0.5 - y; }}, {minus_one}, true);
  Dop853Solver s(1, 1);
  const double y0[1] = {0.0};
  const int dirs[1] = {-1};
  s.start(c, 0.0, y0, dirs, 10.0, 1e-10, 1e-10, 1000, 0.0, 1, 0.5);
  double t = 0.0, y[1];
  ASSERT_EQ(s.advance(false, t, y), OdeStop::kRoot);
  EXPECT_EQ(t, 0.5);
  EXPECT_EQ(s.steps(), 1);
}

/// x'' = -w^2 x, y = (x, x'), with the root x - c (watched decreasing) and its rate x'.
class OscillatorLevel final : public OdeProblem {
 public:
  OscillatorLevel(double w, double c) : w_(w), c_(c) {}
  void rhs(double, const double* y, double* ydot) override {
    ydot[0] = y[1];
    ydot[1] = -w_ * w_ * y[0];
  }
  void roots(double, const double* y, double* g) override { g[0] = y[0] - c_; }
  bool root_rates(double, const double*, const double* ydot, double* gdot) override {
    gdot[0] = ydot[0];
    return true;
  }

 private:
  double w_, c_;
};

TEST(Dop853, TheStateAtAnEventHasTheAccuracyOfTheStepsAndLiesOnTheGuard) {
  // x = cos(3 t) reaches c = 0.3 decreasing at t* = acos(0.3) / 3, where x' = -3 sin(3 t*).
  // The event time is located on the 7th-order interpolant, the state there taken from a
  // full-order step and its time moved by one Newton step on the guard: at every rtol =
  // atol from 1e-8 to 1e-13 the state's error is within 10 rtol, tightening the tolerance
  // never makes it worse (beyond 1e-15; the interpolant's state was not monotone: Scout II
  // stride errors 1.8e-12 at 3e-12 and 1.2e-11 at 1e-12), and the state lies on the guard
  // within the band of rounding noise, 1e-14 max(1, |g| at the step's start), below which
  // the time is not moved.
  const double w = 3.0, c = 0.3, ts = std::acos(c) / w, vs = -w * std::sin(w * ts);
  double previous = 1.0;
  for (double tol : {1e-8, 1e-9, 1e-10, 1e-11, 1e-12, 1e-13}) {
    SCOPED_TRACE(tol);
    OscillatorLevel osc(w, c);
    Dop853Solver s(2, 1);
    const double y0[2] = {1.0, 0.0};
    const int dirs[1] = {-1};
    s.start(osc, 0.0, y0, dirs, 10.0, tol, tol, 100000, 0.0, 2, 0.0);
    double t = 0.0, y[2];
    ASSERT_EQ(s.advance(false, t, y), OdeStop::kRoot);
    const double err = std::max(std::abs(t - ts) * std::abs(vs), std::abs(y[1] - vs));
    EXPECT_LT(err, 10.0 * tol);
    EXPECT_LE(err, previous + 1e-15);
    EXPECT_LE(std::abs(y[0] - c), 1e-14);
    previous = err;
  }
}

/// y = t with two roots: root 0 a mask, 0.6 - y watched rising (dir +1) until it
/// crosses, then armed as the guard it stands in for, 0.8 - y (decreasing);
/// root 1 the plain function 0.4 - y. Counts the unmask calls and where they came.
class MaskedClock final : public OdeProblem {
 public:
  void rhs(double, const double*, double* ydot) override { ydot[0] = 1.0; }
  void roots(double, const double* y, double* g) override {
    g[0] = armed ? 0.8 - y[0] : y[0] - 0.6;
    g[1] = 0.4 - y[0];
  }
  bool root_rates(double, const double*, const double* ydot, double* gdot) override {
    gdot[0] = armed ? -ydot[0] : ydot[0];
    gdot[1] = -ydot[0];
    return true;
  }
  bool is_mask(int i) const override { return i == 0 && !armed; }
  bool unmask(int i, double t, const double*) override {
    if (i != 0) return false;
    armed = true;
    ++unmasks;
    t_unmask = t;
    return true;
  }
  bool armed = false;
  int unmasks = 0;
  double t_unmask = 0.0;
};

TEST(Dop853, AMaskRisingAfterAnEarlierRootOfTheStepIsNotArmedBeforeIt) {
  // One step of size 1 holds the root of 0.4 - y at 0.4 and the rise of the mask at
  // 0.6. The step is cut at 0.4, where the mask has not risen: it must not be armed
  // there (arming it early let its guard fire while still beyond zero). Going on,
  // the mask is armed at 0.6 and its guard fires at 0.8.
  MaskedClock c;
  Dop853Solver s(1, 2);
  const double y0[1] = {0.0};
  const int dirs[2] = {+1, -1};
  s.start(c, 0.0, y0, dirs, 10.0, 1e-10, 1e-10, 1000, 0.0, 1, 1.0);
  double t = 0.0, y[1];
  int found[2];
  ASSERT_EQ(s.advance(false, t, y), OdeStop::kRoot);
  EXPECT_NEAR(t, 0.4, 1e-13);
  EXPECT_EQ(c.unmasks, 0);
  s.root_info(found);
  EXPECT_EQ(found[0], 0);
  EXPECT_EQ(found[1], -1);
  ASSERT_EQ(s.advance(false, t, y), OdeStop::kRoot);
  EXPECT_EQ(c.unmasks, 1);
  EXPECT_NEAR(c.t_unmask, 0.6, 1e-13);
  EXPECT_NEAR(t, 0.8, 1e-13);
  s.root_info(found);
  EXPECT_EQ(found[0], -1);
}

/// |a - b| in units in the last place of b.
double ulps(double a, double b) {
  const double ulp = std::nextafter(std::abs(b), INFINITY) - std::abs(b);
  return std::abs(a - b) / ulp;
}

TEST(SinCos, MatchesTheLibraryToTwoUlp) {
  // The inline sincos against std::sin/std::cos on points spread over |x| <= 1e-6,
  // 1, pi, 10, 1e3 and 1e5 (a fixed pseudo-random sequence): at most 2 ulp apart
  // (each is within about 1 ulp of the exact value). Beyond 1e5 it defers to them.
  double worst = 0.0;
  unsigned long long state = 12345;
  for (double range : {1e-6, 1.0, M_PI, 10.0, 1e3, 1e5}) {
    for (int i = 0; i < 100000; ++i) {
      state = state * 6364136223846793005ULL + 1442695040888963407ULL;
      const double u = static_cast<double>(state >> 11) * 0x1.0p-53;  // [0, 1)
      const double x = (2.0 * u - 1.0) * range;
      double s, c;
      sincos(x, s, c);
      worst = std::max({worst, ulps(s, std::sin(x)), ulps(c, std::cos(x))});
    }
  }
  EXPECT_LE(worst, 2.0);
  double s, c;
  sincos(2e5, s, c);
  EXPECT_EQ(s, std::sin(2e5));
  EXPECT_EQ(c, std::cos(2e5));
}

// --- Models ----------------------------------------------------------------------------

struct ModelMap {
  const char* name;
  std::shared_ptr<const HybridSystem> system;
  std::shared_ptr<const StridePolicy> policy;
  std::shared_ptr<const Section> section;
  Vec z;
};

std::vector<ModelMap> model_maps() {
  std::vector<ModelMap> out;
  {
    auto s = std::make_shared<Slip>();
    out.push_back({"SLIP", s,
                   std::make_shared<FixedControls>(*s, std::vector<std::string>{"touchdown_angle"}, vec({0.3})),
                   s->apex_section(), vec({1.0, 5.0})});
  }
  {
    auto b = std::make_shared<Bounding>();
    out.push_back({"Bounding", b,
                   std::make_shared<FixedControls>(
                       *b, std::vector<std::string>{"touchdown_anterior", "touchdown_posterior"},
                       vec({0.2, 0.26})),
                   b->anterior_touchdown_section(), fixed_point()});
  }
  {
    auto p = std::make_shared<Pronking>();
    out.push_back({"PronkingPassive", p, nullptr, p->apex_section(),
                   vec({0.29, 0.02, 0.8, 0.05, 0.12, 0.12})});
    out.push_back({"PronkingControlled", p,
                   std::make_shared<PronkPitchControl>(*p, PronkingParameters(), PronkControlGains(), true),
                   p->apex_section(), vec({0.2864, -0.0012, 0.7003, 0.0325, 0.1492, 0.1956})});
  }
  {
    auto m = std::make_shared<Minitaur>();
    out.push_back({"Minitaur", m,
                   std::make_shared<VirtualPivot>(
                       *m, vec({2300, 2300, 0.0, 0.0, 0.2, 1.8294}), true, false),
                   m->posterior_liftoff_section(), vec({3.1784, 0.1305, 0.0288, -16.6392, 12.4912, -6.7321})});
  }
  return out;
}

SimulationOptions options(IntegratorKind kind, double tol) {
  SimulationOptions o;
  o.integrator = kind;
  o.rtol = o.atol = tol;
  return o;
}

TEST(Dop853Models, StridesAndJacobiansAgreeWithCvodes) {
  // Both backends at rtol = atol = 1e-12 on one stride of every model: the two
  // integrations of the same hybrid system differ by their own errors (each
  // ~1e-11 here), so P agrees to 1e-9 and DP (entries up to ~1e2) to 1e-7
  // relative to its largest entry.
  for (const ModelMap& c : model_maps()) {
    SCOPED_TRACE(c.name);
    const ReturnMap native(c.system, c.policy, c.section, options(IntegratorKind::kDop853, 1e-12));
    const ReturnMap cvodes(c.system, c.policy, c.section, options(IntegratorKind::kCvodes, 1e-12));
    Workspace ws;
    const StrideEvaluation a = native.evaluate(c.z, Derivatives::kState, ws);
    const StrideEvaluation b = cvodes.evaluate(c.z, Derivatives::kState, ws);
    ASSERT_EQ(a.simulation.phases, b.simulation.phases);
    EXPECT_LT((a.z - b.z).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LT((a.jacobian - b.jacobian).cwiseAbs().maxCoeff(),
              1e-7 * std::max(1.0, b.jacobian.cwiseAbs().maxCoeff()));
    EXPECT_NEAR(a.period, b.period, 1e-10);
  }
}

TEST(Dop853Models, AWarmStrideAllocatesNothing) {
  // After one stride of each kind (warm-up: the workspace's memory, the
  // integrators and the result objects take their sizes), P(z) and P.jacobian(z)
  // at default settings make no heap allocation.
  for (const ModelMap& c : model_maps()) {
    SCOPED_TRACE(c.name);
    const ReturnMap P(c.system, c.policy, c.section, SimulationOptions());
    ASSERT_EQ(P.options().integrator, IntegratorKind::kDop853);
    Workspace ws;
    StrideEvaluation plain, jac;
    P.evaluate_into(c.z, P.alpha(), Derivatives::kNone, ws, plain);
    P.evaluate_into(c.z, P.alpha(), Derivatives::kState, ws, jac);
    long allocations;
    {
      AllocationCounter counter;
      for (int i = 0; i < 3; ++i) {
        P.evaluate_into(c.z, P.alpha(), Derivatives::kNone, ws, plain);
        P.evaluate_into(c.z, P.alpha(), Derivatives::kState, ws, jac);
      }
      allocations = counter.count();
    }
    EXPECT_EQ(allocations, 0);
  }
}

TEST(Dop853Models, TheCounterCountsAllocations) {
  // The converse, so that the test above cannot pass vacuously: a stride into a
  // fresh result object allocates (its vectors and event records).
  const ModelMap c = model_maps()[1];
  const ReturnMap P(c.system, c.policy, c.section, SimulationOptions());
  Workspace ws;
  StrideEvaluation warm;
  P.evaluate_into(c.z, P.alpha(), Derivatives::kNone, ws, warm);
  AllocationCounter counter;
  StrideEvaluation fresh;
  P.evaluate_into(c.z, P.alpha(), Derivatives::kNone, ws, fresh);
  EXPECT_GT(counter.count(), 0);
}

}  // namespace
}  // namespace stridemap_test
