#pragma once
/// @file
/// The ODE backends used inside a phase: SUNDIALS CVODES (Adams) and ARKODE
/// (explicit Fehlberg 7(8) Runge-Kutta), both with rootfinding. The simulator
/// integrates the state together with its variational system as one vector.
#include <exception>
#include <memory>
#include <string>
#include <vector>

namespace stridemap {

/// Which SUNDIALS integrator integrates the phases that have no closed form.
enum class IntegratorKind { kCvodes, kArkode };

/// Right-hand side and root functions of one ODE. Implementations may throw;
/// the backends catch, store and rethrow after the SUNDIALS call returns, so no
/// exception crosses the C library.
class OdeProblem {
 public:
  virtual ~OdeProblem() = default;
  virtual void rhs(double t, const double* y, double* ydot) = 0;
  virtual void roots(double t, const double* y, double* g) = 0;
};

/// Why advance() returned.
enum class OdeStop { kRoot, kStopTime, kStep };

/// A reusable SUNDIALS integrator of fixed dimension and number of roots.
/// Non-copyable; owns its SUNDIALS context and memory.
class OdeSolver {
 public:
  virtual ~OdeSolver() = default;
  OdeSolver() = default;
  OdeSolver(const OdeSolver&) = delete;
  OdeSolver& operator=(const OdeSolver&) = delete;

  virtual int size() const = 0;
  virtual int num_roots() const = 0;
  /// Starts a new integration at (t0, y0) with the given root directions
  /// (-1, 0, +1 per root), stop time, tolerances and maximum number of steps.
  /// @p max_step bounds the step size (0: unbounded). Only the first
  /// @p n_controlled components enter the local error test (the others, e.g.
  /// sensitivities, get zero error weight).
  virtual void start(OdeProblem& problem, double t0, const double* y0, const int* directions,
                     double t_stop, double rtol, double atol, long max_steps, double max_step,
                     int n_controlled) = 0;
  /// Advances to the next root or to the stop time (or by one internal step if
  /// @p one_step); writes the time and state reached.
  virtual OdeStop advance(bool one_step, double& t, double* y) = 0;
  /// Which roots were found at the last kRoot return (nonzero entries).
  virtual void root_info(int* found) = 0;
  /// Dense output of the last step at time t.
  virtual void interpolate(double t, double* y) = 0;
  /// Internal steps taken since start().
  virtual long steps() const = 0;
};

/// Creates a backend of the given kind for an ODE of @p n states and @p nroots roots.
std::unique_ptr<OdeSolver> make_ode_solver(IntegratorKind kind, int n, int nroots);

}  // namespace stridemap
