#pragma once
/// @file
/// The native integrator: the explicit Runge-Kutta pair DOP853 of Dormand and
/// Prince (order 8, error estimators of orders 5 and 3, dense output of order 7;
/// coefficients in dop853_tableau.hpp) with event location on its dense output.
/// For the small non-stiff phases of legged-robot models it needs a fraction of
/// the work of the SUNDIALS backends per stride: no per-step vector machinery,
/// no heap allocation after construction.
///
/// Step-size control (Hairer, Norsett & Wanner, Solving ODEs I, sections II.4
/// and IV.2): the error norm of dop853.f on the first n_controlled components,
/// the PI controller h_new = h / fac with
///   fac = clamp(err^(1/8 - 0.2 beta) / err_old^beta / safety, 1/max_factor, 1/min_factor),
/// a rejected step retried with a smaller h (and no increase right after a
/// rejection), the first step from Hairer's estimate (hinit of dop853.f, one
/// extra evaluation) unless the caller gives one, steps clipped to max_step and
/// to the stop time (which is hit exactly).
///
/// Events. After every accepted step [t0, t1] each root function g_i is checked
/// for a crossing in its direction (for -1: g_i(t0) > 0 >= g_i(t1); +1 the
/// mirror; 0 either). A root function that stays on one side at both ends but
/// whose rate dg/dt (OdeProblem::root_rates) points towards zero at t0 and away
/// from it at t1 has an extremum inside the step; the extremum is located on the
/// dense output (the zero of dg/dt along the interpolant) and, when g has gone
/// past zero there by more than its rounding, the step holds a dip through zero
/// and back, located like a crossing. This test needs only the rates at the step
/// ends (no interpolation on steps without events); it does not see two extrema
/// inside one step whose rates at the ends point the same way, which the
/// max_step option rules out where it matters. A problem without rates gets the
/// interpolant checked at three interior points of every step instead. Each
/// crossing is located on the dense output, from the root of the cubic Hermite
/// interpolant of the root function (values and rates at the step ends), by
/// Anderson-Bjorck regula falsi to a bracket of root_time_tolerance(t); the
/// earliest fires, and every other root
/// function that has also gone past zero at that instant is reported with it
/// (the simulator then applies them in the phase's guard order).
#include <array>
#include <vector>

#include "stridemap/hybrid/ode_solver.hpp"

namespace stridemap {

/// Largest width of the final bracket of an event time, s.
constexpr double kRootTimeTolerance = 1e-13;

/// Width of the final bracket of an event time t in a step of size h:
/// 100 unit roundoffs of max(|t|, |h|) (as CVODES), at most kRootTimeTolerance.
/// Tight, because a guard may be steep (a leg force in N changes by ~1e4 N/s)
/// and the simulator takes a guard within guard_tol of zero as having fired
/// with its partner.
double root_time_tolerance(double t, double h);

/// Step-size controller constants (dop853.f defaults, with the PI term beta of
/// Hairer & Wanner IV.2).
struct Dop853Controller {
  double safety = 0.9;      ///< safety factor on the optimal step
  double min_factor = 1.0 / 3.0;  ///< smallest ratio h_new / h
  double max_factor = 6.0;  ///< largest ratio h_new / h
  double beta = 0.04;       ///< PI (stabilisation) exponent
};

/// DOP853 with event location behind the OdeSolver interface.
class Dop853Solver final : public OdeSolver {
 public:
  Dop853Solver(int n, int nroots, Dop853Controller controller = {});

  int size() const override { return n_; }
  int num_roots() const override { return nroots_; }
  void start(OdeProblem& problem, double t0, const double* y0, const int* directions,
             double t_stop, double rtol, double atol, long max_steps, double max_step,
             int n_controlled, double first_step) override;
  OdeStop advance(bool one_step, double& t, double* y) override;
  void root_info(int* found) override;
  void interpolate(double t, double* y) override;
  long steps() const override { return steps_; }
  double last_step() const override { return h_last_; }
  /// Steps rejected by the error test since start().
  long rejected_steps() const { return rejected_; }
  /// Right-hand-side evaluations since start() (stages, first-step estimate,
  /// dense output).
  long evaluations() const { return evaluations_; }

 private:
  double* stage(int s) { return K_.data() + static_cast<std::size_t>(s) * static_cast<std::size_t>(n_); }
  /// f = rhs(t, y), checked by OdeProblem::check_rhs (the first stage, the last
  /// stage of an accepted step, the first-step estimate and the dense output).
  void eval(double t, const double* y, double* ydot);
  /// f = rhs(t, y) unchecked: the inner stages of a step, checked through its
  /// error norm (take_step).
  void eval_unchecked(double t, const double* y, double* ydot);
  double initial_step();
  void take_step();
  void build_dense();
  /// The first @p m components of the interpolant at t (and dy/dt if @p dy).
  void dense_at(double t, double* y, double* dy, int m);
  /// Root function i along the interpolant, signed so that it fires decreasing.
  double signed_root(int i, double t);
  double signed_rate(int i, double t);
  bool check_roots();
  /// The first event time of root i (not a rising mask) in the step [a0, b0] of
  /// size h, by the kind event_[i] of its sign pattern; +inf if it has none.
  double first_crossing(int i, double a0, double b0, double h, bool rates);
  double locate(int i, double a, double Ga, double b, double Gb, double guess);
  /// The state at an event time t in (t_prev_, t_]: one full-order step of size
  /// t - t_prev_ from the last accepted step's start, into @p y (the interpolant
  /// is of order 7, the step of order 8; see check_roots).
  void restep_to(double t, double* y);
  /// One Newton step of the event time on the full-order state (check_roots).
  void refine_root(double t_first);

  int n_, nroots_;
  Dop853Controller ctl_;
  OdeProblem* problem_ = nullptr;
  std::vector<int> dir_;
  double rtol_ = 0.0, atol_ = 0.0, max_step_ = 0.0, t_stop_ = 0.0;
  long max_steps_ = 0;
  int nc_ = 0;   ///< controlled components
  int dep_ = 0;  ///< components the roots depend on
  bool use_rates_ = false;

  double t_ = 0.0, t_prev_ = 0.0, h_ = 0.0, h_last_ = 0.0;
  double log_err_old_ = 0.0;  ///< log of the previous accepted step's error norm (at least 1e-4)
  bool rejected_last_ = false, dense_ready_ = false, root_pending_ = false;
  long steps_ = 0, rejected_ = 0, evaluations_ = 0;
  double t_root_ = 0.0;

  bool fsal_pending_ = false;  ///< stage 12 holds f at the current point, to move to stage 0

  std::vector<double> y_, y_prev_, ynew_, ytmp_, yroot_, K_, Kroot_, dense_, scratch_, dscratch_;
  std::vector<double> g_prev_, g_, gd_prev_, gd_, groot_, gdroot_;
  std::vector<int> found_;
  std::vector<char> event_;
  std::vector<double> t_event_, t_unmask_, sigma_;
};

}  // namespace stridemap
