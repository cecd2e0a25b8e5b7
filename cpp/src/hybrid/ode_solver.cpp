#include "stridemap/hybrid/ode_solver.hpp"

#include <arkode/arkode_erkstep.h>
#include <cvodes/cvodes.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <vector>

#include "stridemap/core/errors.hpp"
#include "stridemap/hybrid/dop853.hpp"
#include "stridemap/hybrid/sundials_check.hpp"

namespace stridemap {

namespace {

/// State shared by both backends: the SUNDIALS context and vector, the problem,
/// and the exception / message captured inside callbacks.
class SundialsBase : public OdeSolver {
 public:
  SundialsBase(int n, int nroots) : n_(n), nroots_(nroots), directions_(static_cast<std::size_t>(nroots)) {
    if (SUNContext_Create(nullptr, &ctx_) != 0 || ctx_ == nullptr)
      throw IntegratorError(StrideStatus::kIntegratorFailure, "SUNContext_Create failed", "", 0,
                            Vec());
    y_ = N_VNew_Serial(n, ctx_);
    if (y_ == nullptr) {
      SUNContext_Free(&ctx_);
      throw IntegratorError(StrideStatus::kIntegratorFailure, "N_VNew_Serial failed", "", 0, Vec());
    }
    // Fused vector operations (linear combinations in one pass): the vectors
    // here are short, so per-call overhead dominates the integrators' cost.
    N_VEnableFusedOps_Serial(y_, SUNTRUE);
  }
  ~SundialsBase() override {
    if (y_) N_VDestroy(y_);
    if (ctx_) SUNContext_Free(&ctx_);
  }
  int size() const override { return n_; }
  int num_roots() const override { return nroots_; }

 protected:
  /// No-throw trampolines: run f, store any exception, return a SUNDIALS code.
  /// Once an exception is stored every later callback fails at once: CVODES's
  /// fixed-point corrector may accept a step whose right-hand side failed and go
  /// on, but a failing root function stops it.
  template <class F>
  int guarded(F&& f) noexcept {
    if (error_) return -1;
    try {
      f();
      return 0;
    } catch (...) {
      error_ = std::current_exception();
      return -1;
    }
  }
  static int rhs_cb(realtype t, N_Vector y, N_Vector ydot, void* ud) {
    auto* s = static_cast<SundialsBase*>(ud);
    return s->guarded([&] { s->problem_->rhs(t, NV_DATA_S(y), NV_DATA_S(ydot)); });
  }
  static int root_cb(realtype t, N_Vector y, realtype* g, void* ud) {
    auto* s = static_cast<SundialsBase*>(ud);
    return s->guarded([&] { s->problem_->roots(t, NV_DATA_S(y), g); });
  }
  /// Error weights w_i = 1 / (rtol |y_i| + atol) on the controlled components, 0 elsewhere.
  static int weight_cb(N_Vector y, N_Vector w, void* ud) {
    auto* s = static_cast<SundialsBase*>(ud);
    const double* yd = NV_DATA_S(y);
    double* wd = NV_DATA_S(w);
    for (int i = 0; i < s->n_; ++i)
      wd[i] = i < s->n_controlled_ ? 1.0 / (s->rtol_ * std::abs(yd[i]) + s->atol_) : 0.0;
    return 0;
  }
  static void err_cb(int, const char* module, const char* function, char* msg, void* ud) {
    auto* s = static_cast<SundialsBase*>(ud);
    s->message_ = std::string(module ? module : "") + "::" + (function ? function : "") + ": " +
                  (msg ? msg : "");
  }
  /// SUNDIALS' GetReturnFlagName functions return a malloc'ed string.
  using FlagNamer = char* (*)(long int);
  /// Rethrows an exception captured in a callback, else checks @p flag; the flag
  /// name is only looked up (and freed) on failure.
  void check(int flag, const char* call, FlagNamer namer) {
    if (error_) {
      std::exception_ptr e = error_;
      error_ = nullptr;
      std::rethrow_exception(e);
    }
    if (flag >= 0) return;
    char* name = namer ? namer(flag) : nullptr;
    const std::string flag_name = name ? name : "?";
    std::free(name);
    check_sundials(flag, call, flag_name.c_str(), message_);
  }
  void set_tolerances(double rtol, double atol, int n_controlled) {
    rtol_ = rtol;
    atol_ = atol;
    n_controlled_ = std::min(std::max(n_controlled, 1), n_);
  }
  void begin(OdeProblem& problem, const double* y0, const int* directions) {
    problem_ = &problem;
    error_ = nullptr;
    message_.clear();
    double* d = NV_DATA_S(y_);
    for (int i = 0; i < n_; ++i) d[i] = y0[i];
    for (int i = 0; i < nroots_; ++i) directions_[static_cast<std::size_t>(i)] = directions[i];
  }

  int n_;
  int nroots_;
  SUNContext ctx_ = nullptr;
  N_Vector y_ = nullptr;
  OdeProblem* problem_ = nullptr;
  std::exception_ptr error_;
  std::string message_;
  std::vector<int> directions_;
  bool initialized_ = false;
  int n_controlled_ = 0;
  double rtol_ = 0.0, atol_ = 0.0;
};

/// CVODES, variable-order Adams-Moulton with fixed-point (functional) iteration:
/// the method of choice for the smooth, non-stiff stance dynamics.
class CvodesSolver final : public SundialsBase {
 public:
  CvodesSolver(int n, int nroots) : SundialsBase(n, nroots) {
    mem_ = CVodeCreate(CV_ADAMS, ctx_);
    if (mem_ == nullptr)
      throw IntegratorError(StrideStatus::kIntegratorFailure, "CVodeCreate failed", "", 0, Vec());
  }
  ~CvodesSolver() override {
    if (mem_) CVodeFree(&mem_);
    if (nls_) SUNNonlinSolFree(nls_);
  }

  void start(OdeProblem& problem, double t0, const double* y0, const int* directions,
             double t_stop, double rtol, double atol, long max_steps, double max_step,
             int n_controlled, double first_step) override {
    begin(problem, y0, directions);
    int flag;
    if (!initialized_) {
      flag = CVodeInit(mem_, rhs_cb, t0, y_);
      check(flag, "CVodeInit", CVodeGetReturnFlagName);
      flag = CVodeSetUserData(mem_, this);
      check(flag, "CVodeSetUserData", CVodeGetReturnFlagName);
      flag = CVodeSetErrHandlerFn(mem_, err_cb, this);
      check(flag, "CVodeSetErrHandlerFn", CVodeGetReturnFlagName);
      nls_ = SUNNonlinSol_FixedPoint(y_, 0, ctx_);
      if (nls_ == nullptr) check(-1, "SUNNonlinSol_FixedPoint", nullptr);
      flag = CVodeSetNonlinearSolver(mem_, nls_);
      check(flag, "CVodeSetNonlinearSolver", CVodeGetReturnFlagName);
      if (nroots_ > 0) {
        flag = CVodeRootInit(mem_, nroots_, root_cb);
        check(flag, "CVodeRootInit", CVodeGetReturnFlagName);
        flag = CVodeSetNoInactiveRootWarn(mem_);
        check(flag, "CVodeSetNoInactiveRootWarn", CVodeGetReturnFlagName);
      }
      initialized_ = true;
    } else {
      flag = CVodeReInit(mem_, t0, y_);
      check(flag, "CVodeReInit", CVodeGetReturnFlagName);
    }
    set_tolerances(rtol, atol, n_controlled);
    if (n_controlled < n_) {
      flag = CVodeWFtolerances(mem_, weight_cb);
      check(flag, "CVodeWFtolerances", CVodeGetReturnFlagName);
    } else {
      flag = CVodeSStolerances(mem_, rtol, atol);
      check(flag, "CVodeSStolerances", CVodeGetReturnFlagName);
    }
    flag = CVodeSetMaxNumSteps(mem_, max_steps);
    check(flag, "CVodeSetMaxNumSteps", CVodeGetReturnFlagName);
    flag = CVodeSetMaxStep(mem_, max_step);
    check(flag, "CVodeSetMaxStep", CVodeGetReturnFlagName);
    flag = CVodeSetStopTime(mem_, t_stop);
    check(flag, "CVodeSetStopTime", CVodeGetReturnFlagName);
    flag = CVodeSetInitStep(mem_, first_step);
    check(flag, "CVodeSetInitStep", CVodeGetReturnFlagName);
    if (nroots_ > 0) {
      flag = CVodeSetRootDirection(mem_, directions_.data());
      check(flag, "CVodeSetRootDirection", CVodeGetReturnFlagName);
    }
    t_stop_ = t_stop;
  }

  OdeStop advance(bool one_step, double& t, double* y) override {
    const int flag = CVode(mem_, t_stop_, y_, &t, one_step ? CV_ONE_STEP : CV_NORMAL);
    check(flag, "CVode", CVodeGetReturnFlagName);
    const double* d = NV_DATA_S(y_);
    for (int i = 0; i < n_; ++i) y[i] = d[i];
    if (flag == CV_ROOT_RETURN) return OdeStop::kRoot;
    // In normal mode the output time is t_stop: reaching it is the stop time
    // (CVode reports CV_SUCCESS there, not CV_TSTOP_RETURN).
    if (flag == CV_TSTOP_RETURN || !one_step || t >= t_stop_) return OdeStop::kStopTime;
    return OdeStop::kStep;
  }

  void root_info(int* found) override {
    const int flag = CVodeGetRootInfo(mem_, found);
    check(flag, "CVodeGetRootInfo", CVodeGetReturnFlagName);
  }

  void interpolate(double t, double* y) override {
    N_Vector out = N_VMake_Serial(n_, y, ctx_);
    const int flag = CVodeGetDky(mem_, t, 0, out);
    N_VDestroy(out);
    check(flag, "CVodeGetDky", CVodeGetReturnFlagName);
  }

  long steps() const override {
    long nst = 0;
    CVodeGetNumSteps(mem_, &nst);
    return nst;
  }

  double last_step() const override {
    double h = 0.0;
    CVodeGetLastStep(mem_, &h);
    return h;
  }

 private:
  void* mem_ = nullptr;
  SUNNonlinearSolver nls_ = nullptr;
  double t_stop_ = 0.0;
};

/// ARKODE ERKStep with the Fehlberg 7(8) explicit Runge-Kutta pair (13 stages,
/// the highest-order ERK table SUNDIALS 6.4 ships).
class ArkodeSolver final : public SundialsBase {
 public:
  using SundialsBase::SundialsBase;
  ~ArkodeSolver() override {
    if (mem_) ERKStepFree(&mem_);
  }

  void start(OdeProblem& problem, double t0, const double* y0, const int* directions,
             double t_stop, double rtol, double atol, long max_steps, double max_step,
             int n_controlled, double first_step) override {
    begin(problem, y0, directions);
    int flag;
    if (!initialized_) {
      mem_ = ERKStepCreate(rhs_cb, t0, y_, ctx_);
      if (mem_ == nullptr) check(-1, "ERKStepCreate", nullptr);
      flag = ERKStepSetUserData(mem_, this);
      check(flag, "ERKStepSetUserData", ERKStepGetReturnFlagName);
      flag = ERKStepSetErrHandlerFn(mem_, err_cb, this);
      check(flag, "ERKStepSetErrHandlerFn", ERKStepGetReturnFlagName);
      if (nroots_ > 0) {
        flag = ERKStepRootInit(mem_, nroots_, root_cb);
        check(flag, "ERKStepRootInit", ERKStepGetReturnFlagName);
        flag = ERKStepSetNoInactiveRootWarn(mem_);
        check(flag, "ERKStepSetNoInactiveRootWarn", ERKStepGetReturnFlagName);
      }
      initialized_ = true;
    } else {
      flag = ERKStepReInit(mem_, rhs_cb, t0, y_);
      check(flag, "ERKStepReInit", ERKStepGetReturnFlagName);
    }
    // Set the method after every (re)initialisation: ReInit does not keep it.
    flag = ERKStepSetTableNum(mem_, ARKODE_FEHLBERG_13_7_8);
    check(flag, "ERKStepSetTableNum", ERKStepGetReturnFlagName);
    set_tolerances(rtol, atol, n_controlled);
    if (n_controlled < n_) {
      flag = ERKStepWFtolerances(mem_, weight_cb);
      check(flag, "ERKStepWFtolerances", ERKStepGetReturnFlagName);
    } else {
      flag = ERKStepSStolerances(mem_, rtol, atol);
      check(flag, "ERKStepSStolerances", ERKStepGetReturnFlagName);
    }
    flag = ERKStepSetMaxNumSteps(mem_, max_steps);
    check(flag, "ERKStepSetMaxNumSteps", ERKStepGetReturnFlagName);
    flag = ERKStepSetMaxStep(mem_, max_step);
    check(flag, "ERKStepSetMaxStep", ERKStepGetReturnFlagName);
    flag = ERKStepSetStopTime(mem_, t_stop);
    check(flag, "ERKStepSetStopTime", ERKStepGetReturnFlagName);
    flag = ERKStepSetInitStep(mem_, first_step);
    check(flag, "ERKStepSetInitStep", ERKStepGetReturnFlagName);
    if (nroots_ > 0) {
      flag = ERKStepSetRootDirection(mem_, directions_.data());
      check(flag, "ERKStepSetRootDirection", ERKStepGetReturnFlagName);
    }
    t_stop_ = t_stop;
  }

  OdeStop advance(bool one_step, double& t, double* y) override {
    const int flag = ERKStepEvolve(mem_, t_stop_, y_, &t, one_step ? ARK_ONE_STEP : ARK_NORMAL);
    check(flag, "ERKStepEvolve", ERKStepGetReturnFlagName);
    const double* d = NV_DATA_S(y_);
    for (int i = 0; i < n_; ++i) y[i] = d[i];
    if (flag == ARK_ROOT_RETURN) return OdeStop::kRoot;
    if (flag == ARK_TSTOP_RETURN || !one_step || t >= t_stop_) return OdeStop::kStopTime;
    return OdeStop::kStep;
  }

  void root_info(int* found) override {
    const int flag = ERKStepGetRootInfo(mem_, found);
    check(flag, "ERKStepGetRootInfo", ERKStepGetReturnFlagName);
  }

  void interpolate(double t, double* y) override {
    N_Vector out = N_VMake_Serial(n_, y, ctx_);
    const int flag = ERKStepGetDky(mem_, t, 0, out);
    N_VDestroy(out);
    check(flag, "ERKStepGetDky", ERKStepGetReturnFlagName);
  }

  long steps() const override {
    long nst = 0;
    ERKStepGetNumSteps(mem_, &nst);
    return nst;
  }

  double last_step() const override {
    double h = 0.0;
    ERKStepGetLastStep(mem_, &h);
    return h;
  }

 private:
  void* mem_ = nullptr;
  double t_stop_ = 0.0;
};

}  // namespace

const char* integrator_name(IntegratorKind kind) {
  switch (kind) {
    case IntegratorKind::kCvodes: return "cvodes";
    case IntegratorKind::kArkode: return "arkode";
    case IntegratorKind::kDop853: return "dop853";
  }
  return "?";
}

std::unique_ptr<OdeSolver> make_ode_solver(IntegratorKind kind, int n, int nroots) {
  switch (kind) {
    case IntegratorKind::kArkode: return std::make_unique<ArkodeSolver>(n, nroots);
    case IntegratorKind::kDop853: return std::make_unique<Dop853Solver>(n, nroots);
    case IntegratorKind::kCvodes: break;
  }
  return std::make_unique<CvodesSolver>(n, nroots);
}

}  // namespace stridemap
