#pragma once
/// @file
/// The hybrid simulator: integrates a HybridSystem phase by phase, locates the
/// events, applies resets and stride-policy updates, and carries the first-order
/// sensitivities across every event with the saltation matrix.
///
/// Sensitivities. The simulator tracks S = d[x; q]/dw for a set of seed
/// directions w (the columns of S), where q = [p; theta] stacks the model's
/// parameter vector and the policy's parameters. Inside a phase, p and theta are
/// constant and the state rows obey the variational equation
///   d/dt S_x = f_x S_x + f_p S_p,
/// integrated alongside the state (or given by the closed-form flow Jacobians).
/// At an event of guard h at time t*, the event-time sensitivity is
///   dt*/dw = -(h_x S_x + h_p S_p) / (h_x f^-),
/// the reset (x+, p+) = Delta(x, p) and the policy p++ = pi(x+, p+, theta) map
/// the event-point variation [S_x + f^- dt*/dw; S_p], and the fixed-time
/// sensitivity after the event is S_x+ = (...) - f^+ dt*/dw. For a reset-free
/// guard this is the classical saltation matrix
///   Xi = Delta_x + (f^+ - Delta_x f^-) h_x^T / (h_x^T f^-).
///
/// Event semantics. Guards are watched for crossings in their direction. When a
/// phase is entered, a transition guard whose value is within guard_tol of zero
/// and moving in its direction fires at once (this is how simultaneous events,
/// e.g. both legs touching down in a pronk, are taken: deterministically in the
/// phase's guard order); any other guard that starts at or beyond zero is masked
/// until it has become positive again (a toe below the ground at liftoff must
/// first clear it). Failure guards always take precedence.
#include <chrono>
#include <cstddef>
#include <map>
#include <memory>
#include <tuple>
#include <vector>

#include "stridemap/hybrid/stride_policy.hpp"
#include "stridemap/core/interrupt.hpp"
#include "stridemap/hybrid/hybrid_system.hpp"
#include "stridemap/hybrid/ode_solver.hpp"
#include "stridemap/hybrid/section.hpp"

namespace stridemap {

/// Smallest nonzero SimulationOptions::dense_dt, s: finer sampling than this
/// resolves nothing the integrator's dense output can show.
constexpr double kMinDenseDt = 1e-6;

/// How a ReturnMap confirms a failed stride before it reports it (simulate()
/// itself reports every failure as it happens).
enum class FailureCheck {
  kNone,      ///< report the first failure
  kTighter,   ///< re-run the stride on the same backend at rtol, atol / 100 (not below 1e-13)
  kOtherBackend,  ///< re-run on another backend at the same tolerances: CVODES for the
                  ///< native DOP853, DOP853 for CVODES and ARKODE
};

/// Options of a simulation.
struct SimulationOptions {
  IntegratorKind integrator = IntegratorKind::kDop853;  ///< the ODE backend (dop853.hpp, ode_solver.hpp)
  double rtol = 1e-10;          ///< relative tolerance of the ODE backend
  double atol = 1e-10;          ///< absolute tolerance (states and sensitivities)
  double max_phase_time = 5.0;  ///< maximum duration of one phase, s
  long max_steps = 50000;       ///< maximum internal steps per phase
  double max_step = 0.0;        ///< maximum step size of the ODE backend, s (0: unbounded)
  int max_events = 40;          ///< maximum events per stride before giving up
  double guard_tol = 1e-10;     ///< |h| below which a guard counts as at zero
  double dense_dt = 0.0;        ///< spacing of recorded trajectory samples, s (0: steps only; else >= kMinDenseDt)
  long max_samples = 1000000;   ///< most trajectory samples one simulate() call records
  /// Whether the variational (sensitivity) components enter the integrator's
  /// error test. With false the steps are chosen by the state alone (the
  /// variational system is then integrated on the state's steps, so DP is the
  /// exact derivative of the computed map): about 16 % less work for the native
  /// backend on the Scout II stride, but the steps may be too long for the
  /// sensitivities of a model with sharp transients (the pronk's leg
  /// trajectories: relative error of DP 6e-7 instead of 3e-10 at 1e-10).
  bool sensitivity_error_control = true;
  /// How ReturnMap confirms a failed stride (analysis/return_map.hpp): a failure is
  /// reported only when the confirming run fails too; when it completes, its stride
  /// is the result. Default: kTighter.
  FailureCheck confirm_failures = FailureCheck::kTighter;
  /// Throws InvalidArgument naming the first invalid option.
  void validate() const;
};

/// One event (a guard firing) of a simulation.
struct EventRecord {
  int guard = -1;       ///< guard index
  int from_phase = -1;  ///< phase in which it fired
  int to_phase = -1;    ///< phase entered (-1 when the event ends the stride)
  double t = 0.0;       ///< event time, s
  Vec x;                ///< state at the event, before the reset
  Vec p;                ///< model parameter vector at the event, before the reset
  Mat S;                ///< d[x; q]/dw at the event (variation of the event point), or empty
  Vec dt;               ///< d t_event / dw, or empty
};

/// Dense record of a simulation, for plotting.
struct Trajectory {
  std::vector<double> t;
  std::vector<Vec> x;
  std::vector<int> phase;
  void push(double time, const Vec& state, int ph) {
    t.push_back(time);
    x.push_back(state);
    phase.push_back(ph);
  }
};

/// Result of simulate().
struct SimulationResult {
  bool reached_section = false;
  double t = 0.0;           ///< final time (the section event's time)
  int phase = -1;           ///< final phase
  Vec x;                    ///< final state (before any reset)
  Vec q;                    ///< final [p; theta]
  Mat S;                    ///< final d[x; q]/dw (empty without sensitivities)
  Vec dt;                   ///< d t_final / dw at a section event
  std::vector<int> phases;  ///< the phase sequence, starting with the initial phase
  std::vector<EventRecord> events;
};

/// Per-thread working memory: the ODE integrators (one per backend, size and
/// number of roots, created on first use), the scratch memory of the simulator
/// and of the analysis routines (created on first use, kept between calls, so
/// that a warm Workspace makes a stride allocate nothing), and the Interrupter
/// of the running computation. A Workspace must not be shared between threads;
/// models, policies and sections may.
class Workspace {
 public:
  Workspace() = default;
  Workspace(const Workspace&) = delete;
  Workspace& operator=(const Workspace&) = delete;
  OdeSolver& solver(IntegratorKind kind, int n, int nroots);

  /// The workspace's instance of scratch type @p T (default-constructed on first
  /// use). Each routine that keeps working memory between calls defines its own
  /// type, private to its source file.
  template <class T>
  T& scratch() {
    const std::size_t id = scratch_id<T>();
    if (id >= scratch_.size()) scratch_.resize(id + 1);
    auto& slot = scratch_[id];
    if (!slot) slot = std::make_unique<Holder<T>>();
    return static_cast<Holder<T>&>(*slot).value;
  }

  /// Installs @p interrupter (may be null: never interrupted), asked at most once
  /// every @p interval_s seconds of wall time by poll(). The caller keeps it alive
  /// while it is installed.
  void set_interrupter(Interrupter* interrupter, double interval_s = 0.02);
  Interrupter* interrupter() const { return interrupter_; }
  /// Called by the simulator from its inner loops: throws Interrupted when the
  /// installed Interrupter says stop. Costs a counter increment on most calls.
  void poll() {
    if (interrupter_ != nullptr && ++poll_count_ >= kPollEvery) poll_clock();
  }

 private:
  struct HolderBase {
    virtual ~HolderBase() = default;
  };
  template <class T>
  struct Holder final : HolderBase {
    T value;
  };
  static std::size_t next_scratch_id();
  template <class T>
  static std::size_t scratch_id() {
    static const std::size_t id = next_scratch_id();
    return id;
  }
  static constexpr int kPollEvery = 64;
  void poll_clock();
  std::map<std::tuple<int, int, int>, std::unique_ptr<OdeSolver>> solvers_;
  std::vector<std::unique_ptr<HolderBase>> scratch_;
  Interrupter* interrupter_ = nullptr;
  int poll_count_ = 0;
  std::chrono::steady_clock::duration poll_interval_{};
  std::chrono::steady_clock::time_point last_poll_{};
};

/// Simulates @p system under @p policy (may be null) from phase @p phase0 and
/// state (x0, q0) until @p section (may be null) fires or until @p t_final.
/// With @p S0 non-null (rows nx + nq), sensitivities are propagated. Throws a
/// StrideError subclass on failure. If @p trajectory is non-null, dense states
/// are recorded into it.
///
/// The result is written into @p result, reusing its storage; with a warm
/// @p workspace and a @p result that held a simulation with as many events and
/// the same shapes, the call allocates no memory (without a trajectory).
void simulate_into(const HybridSystem& system, const StridePolicy* policy, const Section* section,
                   int phase0, const Vec& x0, const Vec& q0, const Mat* S0, double t_final,
                   const SimulationOptions& options, Workspace& workspace, SimulationResult& result,
                   Trajectory* trajectory = nullptr);

/// As simulate_into(), returning a new result.
SimulationResult simulate(const HybridSystem& system, const StridePolicy* policy,
                          const Section* section, int phase0, const Vec& x0, const Vec& q0,
                          const Mat* S0, double t_final, const SimulationOptions& options,
                          Workspace& workspace, Trajectory* trajectory = nullptr);

/// The saltation matrix of guard @p guard fired from @p phase at (x, p), for
/// the combined variation of [x; p] (size nx + np), policy excluded:
/// maps the fixed-time variation just before the event to the one just after.
Mat saltation_matrix(const HybridSystem& system, int guard, int phase, const Vec& x, const Vec& p);

}  // namespace stridemap
