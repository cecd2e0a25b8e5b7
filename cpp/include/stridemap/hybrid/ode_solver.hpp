#pragma once
/// @file
/// The ODE backends used inside a phase, all with event location (rootfinding):
/// the native explicit Runge-Kutta method DOP853 (dop853.hpp, the default for
/// the small non-stiff phases of the built-in models), and SUNDIALS CVODES
/// (Adams) and ARKODE (explicit Fehlberg 7(8)), the reference backends. The
/// simulator integrates the state together with its variational system as one
/// vector.
#include <exception>
#include <memory>
#include <string>
#include <vector>

namespace stridemap {

/// Which integrator integrates the phases that have no closed form.
enum class IntegratorKind { kCvodes, kArkode, kDop853 };

/// The name of a backend: "cvodes", "arkode" or "dop853".
const char* integrator_name(IntegratorKind kind);

/// Right-hand side and root functions of one ODE. Implementations may throw;
/// the backends catch, store and rethrow after the SUNDIALS call returns, so no
/// exception crosses the C library.
class OdeProblem {
 public:
  virtual ~OdeProblem() = default;
  virtual void rhs(double t, const double* y, double* ydot) = 0;
  /// Checks a value ydot = rhs(t, y) (e.g. throws for a non-finite vector
  /// field); the default accepts every value. The native backend calls it on the
  /// values it keeps (the first and last stage of every step, the dense-output
  /// stages) and, when a step's error norm is not finite, on every stage of the
  /// step (with y the step's start); a problem integrated by the native backend
  /// need not check in rhs().
  virtual void check_rhs(double t, const double* y, const double* ydot) {
    (void)t, (void)y, (void)ydot;
  }
  virtual void roots(double t, const double* y, double* g) = 0;
  /// Root function @p i alone at (t, y); @p scratch has room for every root.
  /// The default evaluates them all.
  virtual double root(int i, double t, const double* y, double* scratch) {
    roots(t, y, scratch);
    return scratch[i];
  }
  /// The time derivatives of the root functions, dg/dt = grad g . ydot, at (t, y)
  /// with ydot = rhs(t, y). Returns false when the problem does not provide them
  /// (the default); a backend may use them to detect a root function that dips
  /// through zero and back within one step.
  virtual bool root_rates(double t, const double* y, const double* ydot, double* gdot) {
    (void)t, (void)y, (void)ydot, (void)gdot;
    return false;
  }
  /// roots() and root_rates() in one call (a problem may share work between
  /// them); returns whether the rates were given.
  virtual bool roots_and_rates(double t, const double* y, const double* ydot, double* g,
                               double* gdot) {
    roots(t, y, g);
    return root_rates(t, y, ydot, gdot);
  }
  /// Whether root @p i is a mask: a root function whose crossing (in its
  /// direction) does not end the integration but arms the root function it
  /// stands in for. Default: none.
  virtual bool is_mask(int i) const {
    (void)i;
    return false;
  }
  /// Arms mask @p i at its crossing (t, y): from then on root i is the root
  /// function it stood in for, watched for a decreasing crossing. Returns false
  /// when the problem leaves the crossing to be reported as a root (the
  /// default). A backend may call it; the SUNDIALS backends report masks as
  /// roots and the caller restarts them.
  virtual bool unmask(int i, double t, const double* y) {
    (void)i, (void)t, (void)y;
    return false;
  }
  /// The number of leading components of y that the root functions depend on
  /// (-1: all). A backend may interpolate only these while it locates a root.
  virtual int root_dependence() const { return -1; }
};

/// Why advance() returned.
enum class OdeStop { kRoot, kStopTime, kStep };

/// A reusable integrator of fixed dimension and number of roots.
/// Non-copyable; owns its memory (for SUNDIALS, its context).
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
  /// sensitivities, get zero error weight). @p first_step is the size of the
  /// first step to try (0: the backend's own estimate).
  virtual void start(OdeProblem& problem, double t0, const double* y0, const int* directions,
                     double t_stop, double rtol, double atol, long max_steps, double max_step,
                     int n_controlled, double first_step) = 0;
  /// Advances to the next root or to the stop time (or by one internal step if
  /// @p one_step); writes the time and state reached.
  virtual OdeStop advance(bool one_step, double& t, double* y) = 0;
  /// Which roots were found at the last kRoot return (nonzero entries).
  virtual void root_info(int* found) = 0;
  /// Dense output of the last step at time t.
  virtual void interpolate(double t, double* y) = 0;
  /// Internal steps taken since start().
  virtual long steps() const = 0;
  /// Size of the last step taken (0 before the first one).
  virtual double last_step() const = 0;
};

/// Creates a backend of the given kind for an ODE of @p n states and @p nroots roots.
std::unique_ptr<OdeSolver> make_ode_solver(IntegratorKind kind, int n, int nroots);

}  // namespace stridemap
