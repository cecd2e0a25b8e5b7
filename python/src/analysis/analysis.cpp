// Bindings of the analysis layer: return maps, batch evaluation, fixed points,
// stability and discrete LQR. Long calls release the GIL.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>

#include <pybind11/numpy.h>

#include "bindings.hpp"
#include "core/interrupt.hpp"
#include "stridemap/analysis/batch.hpp"
#include "stridemap/analysis/dlqr.hpp"
#include "stridemap/analysis/fixed_point.hpp"
#include "stridemap/analysis/minimize.hpp"
#include "stridemap/analysis/return_map.hpp"
#include "stridemap/analysis/stability.hpp"

namespace stridemap::bindings {

namespace {

Derivatives parse_derivatives(const std::string& d) {
  if (d == "none") return Derivatives::kNone;
  if (d == "state") return Derivatives::kState;
  if (d == "all") return Derivatives::kStateAndParameters;
  throw InvalidArgument("derivatives", "must be 'none', 'state' or 'all', got '" + d + "'");
}

/// The section state of a direct call, when @p z is exactly a NumPy float64 array
/// of shape (nz,) (any stride): copied into @p out. False for anything else, which
/// the Python layer's checked path handles (and names in its errors).
bool exact_state_array(py::handle z, Eigen::Index nz, Vec& out) {
  // numpy.ndarray itself (not a subclass), looked up once (the GIL is held).
  static PyObject* const ndarray = py::object(py::module_::import("numpy").attr("ndarray")).release().ptr();
  if (reinterpret_cast<PyObject*>(Py_TYPE(z.ptr())) != ndarray) return false;
  const auto a = py::reinterpret_borrow<py::array>(z);
  if (a.ndim() != 1 || a.shape(0) != nz) return false;
  const py::dtype dt = a.dtype();  // a borrowed view of the array's descriptor
  if (dt.num() != py::dtype::num_of<double>() || dt.byteorder() != '=')  // native byte order
    return false;
  const auto* base = static_cast<const char*>(a.data());
  const py::ssize_t stride = a.strides(0);
  out.resize(nz);
  for (Eigen::Index i = 0; i < nz; ++i)
    out[i] = *reinterpret_cast<const double*>(base + i * stride);
  return true;
}

/// A new C-ordered NumPy array with the entries of @p m (rows x cols).
py::array_t<double> to_array(const Mat& m) {
  py::array_t<double> a({m.rows(), m.cols()});
  double* d = a.mutable_data();
  for (Eigen::Index r = 0; r < m.rows(); ++r)
    for (Eigen::Index c = 0; c < m.cols(); ++c) *d++ = m(r, c);
  return a;
}

py::array_t<double> to_array(const Vec& v) {
  py::array_t<double> a(v.size());
  std::copy(v.data(), v.data() + v.size(), a.mutable_data());
  return a;
}

/// stridemap.ReturnMap.__call__ and .jacobian, bound directly: for z an exact
/// float64 array of the map's dimension and no alpha, the C++ map of the Python
/// object (its `_map`) runs at once (the GIL released, Ctrl-C polled); any other
/// argument goes to the Python layer's checked path, `_call_checked` or
/// `_jacobian_checked`, which validates it and raises its errors.
void bind_return_map_calls(py::object cls) {
  cls.attr("__call__") = py::cpp_function(
      [](py::handle self, py::handle z, py::handle alpha) -> py::object {
        thread_local StrideEvaluation ev;
        thread_local Vec zz;
        const auto& P = py::cast<const ReturnMap&>(self.attr("_map"));
        if (!alpha.is_none() || !exact_state_array(z, P.dim(), zz))
          return self.attr("_call_checked")(z, alpha);
        interruptible([&](Workspace& ws) {
          P.evaluate_into(zz, P.alpha(), Derivatives::kNone, ws, ev);
          return 0;
        });
        return to_array(ev.z);
      },
      py::name("__call__"), py::is_method(cls), py::arg("z"), py::arg("alpha") = py::none(),
      "P(z, alpha) as an array of shape (dim,).");
  cls.attr("jacobian") = py::cpp_function(
      [](py::handle self, py::handle z, py::handle alpha) -> py::object {
        thread_local StrideEvaluation ev;
        thread_local Vec zz;
        const auto& P = py::cast<const ReturnMap&>(self.attr("_map"));
        if (!alpha.is_none() || !exact_state_array(z, P.dim(), zz))
          return self.attr("_jacobian_checked")(z, alpha);
        interruptible([&](Workspace& ws) {
          P.evaluate_into(zz, P.alpha(), Derivatives::kState, ws, ev);
          return 0;
        });
        return py::make_tuple(to_array(ev.z), to_array(ev.jacobian));
      },
      py::name("jacobian"), py::is_method(cls), py::arg("z"), py::arg("alpha") = py::none(),
      "(P(z), dP/dz) with the exact Jacobian (variational equations + saltation).");
}

py::tuple trajectory_tuple(const Trajectory& traj, int nx) {
  Mat X(static_cast<Eigen::Index>(traj.x.size()), nx);
  for (std::size_t i = 0; i < traj.x.size(); ++i) X.row(static_cast<Eigen::Index>(i)) = traj.x[i].transpose();
  return py::make_tuple(traj.t, X, traj.phase);
}

/// The Python overhead's baseline in the same binary and process (benchmarks/bench_strides.py):
/// @p n evaluations of @p P at @p z (the core call of the direct __call__, or of .jacobian when
/// @p jacobian) in one loop with the GIL released once, on the calling thread's Workspace (as
/// the direct calls) and a thread-local result object reused like theirs. Returns the last image.
Vec repeat_stride(const ReturnMap& P, const Vec& z, long n, bool jacobian) {
  if (n < 1) throw InvalidArgument("n", "must be >= 1, got " + std::to_string(n));
  if (z.size() != P.dim())
    throw InvalidArgument("z", "must have " + std::to_string(P.dim()) + " entries, got " + std::to_string(z.size()));
  thread_local StrideEvaluation ev;
  const Derivatives d = jacobian ? Derivatives::kState : Derivatives::kNone;
  interruptible([&](Workspace& ws) {
    for (long i = 0; i < n; ++i) P.evaluate_into(z, P.alpha(), d, ws, ev);
    return 0;
  });
  return ev.z;
}

}  // namespace

void init_analysis(py::module_& m) {
  m.def("_bind_return_map_calls", &bind_return_map_calls, py::arg("cls"),
        "Installs the direct __call__ and jacobian of stridemap.ReturnMap on @p cls.");
  m.def("_repeat_stride", &repeat_stride, py::arg("map"), py::arg("z"), py::arg("n"), py::arg("jacobian") = false,
        "n evaluations of the core ReturnMap `map` at z in one C++ loop (the GIL released once): the "
        "baseline of the Python overhead in benchmarks/bench_strides.py. Returns the last image.");
  m.def(
      "minimize",
      [](const py::function& f, const Vec& x0, const Vec& lower, const Vec& upper, bool use_gradient,
         const std::string& algorithm, const std::string& local_algorithm, int max_evaluations,
         double xtol_rel, double ftol_rel, double ftol_abs, double stopval, const Vec& initial_step,
         const std::vector<py::function>& constraints, double constraint_tolerance) {
        MinimizeOptions o;
        o.algorithm = algorithm;
        o.local_algorithm = local_algorithm;
        o.max_evaluations = max_evaluations;
        o.xtol_rel = xtol_rel;
        o.ftol_rel = ftol_rel;
        o.ftol_abs = ftol_abs;
        o.stopval = stopval;
        o.initial_step = initial_step;
        // The objective and the constraints c(x) <= 0 are Python: they run with the GIL held
        // (no release around NLopt). With use_gradient, each returns (value, gradient);
        // otherwise the value.
        auto wrap = [use_gradient](const py::function& fn, const char* what) -> Objective {
          return [fn, use_gradient, what](const Vec& x, Vec* grad) -> double {
            py::object r = fn(x);
            if (!use_gradient) return r.cast<double>();
            auto t = r.cast<py::tuple>();
            if (t.size() != 2) throw InvalidArgument(what, "expected (value, gradient) with gradient=True");
            if (grad) *grad = t[1].cast<Vec>();
            return t[0].cast<double>();
          };
        };
        const Objective obj = wrap(f, "objective");
        std::vector<Objective> inequality;
        for (const py::function& c : constraints) inequality.push_back(wrap(c, "constraints"));
        return minimize(obj, x0, lower, upper, o, inequality, constraint_tolerance);
      },
      py::arg("f"), py::arg("x0"), py::arg("lower"), py::arg("upper"), py::arg("use_gradient"),
      py::arg("algorithm"), py::arg("local_algorithm"), py::arg("max_evaluations"), py::arg("xtol_rel"),
      py::arg("ftol_rel"), py::arg("ftol_abs"), py::arg("stopval"), py::arg("initial_step"),
      py::arg("constraints") = std::vector<py::function>(), py::arg("constraint_tolerance") = 1e-8,
      "Bound-constrained minimisation over NLopt (see stridemap.tune).");
  m.def("minimize_algorithms", &minimize_algorithms, "The NLopt algorithm names of this build.");
  m.def("minimize_algorithm_uses_gradient", &minimize_algorithm_uses_gradient, py::arg("algorithm"));
  m.def("nlopt_code_message", &nlopt_code_message, py::arg("code"));
  py::class_<MinimizeResult>(m, "MinimizeResult", "Result of minimize (NLopt).")
      .def_readonly("x", &MinimizeResult::x)
      .def_readonly("fun", &MinimizeResult::fun)
      .def_readonly("code", &MinimizeResult::code)
      .def_readonly("message", &MinimizeResult::message)
      .def_readonly("evaluations", &MinimizeResult::evaluations)
      .def_readonly("history_f", &MinimizeResult::history_f)
      .def_readonly("history_x", &MinimizeResult::history_x)
      .def_readonly("constraint_evaluations", &MinimizeResult::constraint_evaluations)
      .def_readonly("max_constraint", &MinimizeResult::max_constraint);

  py::class_<StrideEvaluation>(m, "StrideEvaluation", "One evaluation of a return map.")
      .def_readonly("z", &StrideEvaluation::z)
      .def_readonly("jacobian", &StrideEvaluation::jacobian)
      .def_readonly("parameter_jacobian", &StrideEvaluation::parameter_jacobian)
      .def_readonly("period", &StrideEvaluation::period)
      .def_readonly("period_gradient", &StrideEvaluation::period_gradient)
      .def_readonly("simulation", &StrideEvaluation::simulation)
      .def_readonly("failure_refuted", &StrideEvaluation::failure_refuted);

  py::class_<ReturnMap, std::shared_ptr<ReturnMap>>(m, "ReturnMap", "Poincare return map P(z, alpha).")
      .def(py::init<std::shared_ptr<const HybridSystem>, std::shared_ptr<const StridePolicy>,
                    std::shared_ptr<const Section>, SimulationOptions>(),
           py::arg("system"), py::arg("policy"), py::arg("section"),
           py::arg("options") = SimulationOptions())
      .def_property_readonly("dim", &ReturnMap::dim)
      .def_property_readonly("alpha_names", &ReturnMap::alpha_names)
      .def_property_readonly("alpha", &ReturnMap::alpha)
      .def_property_readonly("options", &ReturnMap::options)
      .def_property_readonly("system", &ReturnMap::system_ptr)
      .def_property_readonly("section", &ReturnMap::section_ptr)
      .def_property_readonly("policy", &ReturnMap::policy_ptr)
      .def("alpha_index", &ReturnMap::alpha_index, py::arg("name"))
      .def(
          "lift",
          [](const ReturnMap& P, const Vec& z) {
            if (z.size() != P.dim()) throw InvalidArgument("z", "expected size " + std::to_string(P.dim()));
            if (!z.allFinite()) throw InvalidArgument("z", "must be finite");
            const HybridSystem& s = P.system();
            Vec x0(s.num_states()), p0(s.num_p());
            P.section().lift(z, s.initial_p(), x0, p0);
            return py::make_tuple(x0, p0, P.section().start_phase());
          },
          py::arg("z"), "Lift Sigma(z): (x0, p0, start phase) of a stride from z.")
      .def(
          "evaluate",
          [](const ReturnMap& P, const Vec& z, std::optional<Vec> alpha, const std::string& d) {
            const Derivatives der = parse_derivatives(d);
            return interruptible([&](Workspace& ws) {
              return alpha ? P.evaluate(z, *alpha, der, ws) : P.evaluate(z, der, ws);
            });
          },
          py::arg("z"), py::arg("alpha") = py::none(), py::arg("derivatives") = "none",
          "Evaluates one stride; derivatives in {'none', 'state', 'all'}.")
      .def(
          "image",
          [](const ReturnMap& P, const Eigen::Ref<const Vec>& z, std::optional<Vec> alpha) {
            // One result object and input vector per thread, reused: a warm call
            // allocates nothing below the returned array.
            thread_local StrideEvaluation ev;
            thread_local Vec zz;
            zz = z;
            interruptible([&](Workspace& ws) {
              P.evaluate_into(zz, alpha ? *alpha : P.alpha(), Derivatives::kNone, ws, ev);
              return 0;
            });
            return Vec(ev.z);
          },
          py::arg("z"), py::arg("alpha") = py::none(), "P(z, alpha) alone (the fast path of __call__).")
      .def(
          "image_and_jacobian",
          [](const ReturnMap& P, const Eigen::Ref<const Vec>& z, std::optional<Vec> alpha) {
            thread_local StrideEvaluation ev;
            thread_local Vec zz;
            zz = z;
            interruptible([&](Workspace& ws) {
              P.evaluate_into(zz, alpha ? *alpha : P.alpha(), Derivatives::kState, ws, ev);
              return 0;
            });
            return py::make_tuple(Vec(ev.z), Mat(ev.jacobian));
          },
          py::arg("z"), py::arg("alpha") = py::none(), "(P(z, alpha), dP/dz) (the fast path of jacobian).")
      .def(
          "trajectory",
          [](const ReturnMap& P, const Vec& z, std::optional<Vec> alpha, double dense_dt,
             std::optional<long> max_samples) {
            SimulationOptions opt = P.options();
            opt.dense_dt = dense_dt;
            if (max_samples) opt.max_samples = *max_samples;
            opt.validate();
            ReturnMap Pd(P.system_ptr(), P.policy_ptr(), P.section_ptr(), opt);
            Trajectory traj;
            const StrideEvaluation ev = interruptible([&](Workspace& ws) {
              return alpha ? Pd.evaluate(z, *alpha, Derivatives::kNone, ws, &traj)
                           : Pd.evaluate(z, Derivatives::kNone, ws, &traj);
            });
            return py::make_tuple(ev, trajectory_tuple(traj, P.system().num_states()));
          },
          py::arg("z"), py::arg("alpha") = py::none(), py::arg("dense_dt") = 1e-3,
          py::arg("max_samples") = py::none(),
          "One stride with a dense record: (evaluation, (t, x, phase)); samples every dense_dt s\n"
          "(0: the integrator's steps only, else >= 1e-6 s) and at the events, at most max_samples\n"
          "(default: the map's options) or ValueError.")
      .def(
          "batch",
          [](const ReturnMap& P, const Mat& Z, std::optional<Mat> alphas, bool jacobian,
             int threads) {
            std::atomic<bool> cancel{false};
            bool done = false;  // guarded by done_mutex
            std::mutex done_mutex;
            std::condition_variable done_cv;
            BatchResult out;
            std::exception_ptr err;
            {
              py::gil_scoped_release release;
              std::thread runner([&] {
                try {
                  out = batch_evaluate(P, Z, alphas ? &*alphas : nullptr, jacobian, threads, &cancel);
                } catch (...) {
                  err = std::current_exception();
                }
                {
                  const std::lock_guard<std::mutex> lock(done_mutex);
                  done = true;
                }
                done_cv.notify_one();
              });
              // Poll for Ctrl-C (or a request to this thread: interrupt.hpp) every 20 ms while
              // the workers run, and return as soon as they are done: a sleep of 20 ms between
              // checks of a flag added its remainder (10 ms on average) to every call, 2 us a
              // stride of a batch of 2000 Scout II strides.
              for (;;) {
                {
                  std::unique_lock<std::mutex> lock(done_mutex);
                  if (done_cv.wait_for(lock, std::chrono::milliseconds(20), [&] { return done; })) break;
                }
                py::gil_scoped_acquire acquire;
                if (thread_interrupt_requested() || PyErr_CheckSignals() != 0) {
                  cancel = true;
                  {
                    py::gil_scoped_release again;
                    runner.join();
                  }
                  raise_interrupt();
                }
              }
              runner.join();
            }
            if (err) std::rethrow_exception(err);
            py::dict d;
            d["z"] = out.z;
            d["status"] = out.status;
            d["message"] = out.message;
            d["refuted"] = std::vector<int>(out.refuted.begin(), out.refuted.end());
            d["period"] = out.period;
            if (jacobian) d["jacobians"] = out.jacobians;
            return d;
          },
          py::arg("z"), py::arg("alphas") = py::none(), py::arg("jacobian") = false,
          py::arg("threads") = 0,
          "Parallel evaluation of many rows; failures give a status code per sample.");

  py::class_<StrideEquation, std::shared_ptr<StrideEquation>>(m, "StrideEquation")
      .def_property_readonly("name", &StrideEquation::name);
  m.def("fix_coordinate", &fix_coordinate, py::arg("index"), py::arg("target"),
        "Extra equation z[index] = target.");
  m.def("fix_parameter", &fix_parameter, py::arg("index"), py::arg("target"),
        "Extra equation alpha[index] = target.");

  py::class_<FixedPointOptions>(m, "FixedPointOptions")
      .def(py::init<>())
      .def_readwrite("tolerance", &FixedPointOptions::tolerance)
      .def_readwrite("max_iterations", &FixedPointOptions::max_iterations)
      .def_readwrite("initial_damping", &FixedPointOptions::initial_damping);

  py::class_<FixedPointResult>(m, "FixedPointResult")
      .def_readonly("z", &FixedPointResult::z)
      .def_readonly("alpha", &FixedPointResult::alpha)
      .def_readonly("residual", &FixedPointResult::residual)
      .def_readonly("iterations", &FixedPointResult::iterations)
      .def_readonly("stride", &FixedPointResult::stride);

  m.def(
      "solve_fixed_point",
      [](const ReturnMap& P, const Vec& z0, const Vec& alpha0, const std::vector<int>& free,
         const std::vector<std::shared_ptr<const StrideEquation>>& eqs,
         const FixedPointOptions& opt) {
        return interruptible(
            [&](Workspace& ws) { return solve_fixed_point(P, z0, alpha0, free, eqs, opt, ws); });
      },
      py::arg("map"), py::arg("z0"), py::arg("alpha0"), py::arg("free"), py::arg("equations"),
      py::arg("options") = FixedPointOptions(),
      "Gauss-Newton / Levenberg-Marquardt on z - P(z, alpha) = 0 plus extra equations.");
  m.def(
      "solve_fixed_point_bounded",
      [](const ReturnMap& P, const Vec& z0, const Vec& alpha0, const std::vector<int>& free,
         const std::vector<std::shared_ptr<const StrideEquation>>& eqs, const Vec& lower,
         const Vec& upper, const FixedPointOptions& opt) {
        return interruptible([&](Workspace& ws) {
          return solve_fixed_point_bounded(P, z0, alpha0, free, eqs, lower, upper, opt, ws);
        });
      },
      py::arg("map"), py::arg("z0"), py::arg("alpha0"), py::arg("free"), py::arg("equations"),
      py::arg("lower"), py::arg("upper"), py::arg("options") = FixedPointOptions(),
      "Bound-constrained fixed-point search (NLopt SLSQP on the squared residual).");

  py::class_<StabilityReport>(m, "StabilityReport")
      .def_readonly("eigenvalues", &StabilityReport::eigenvalues)
      .def_readonly("spectral_radius", &StabilityReport::spectral_radius)
      .def_readonly("abs_determinant", &StabilityReport::abs_determinant);
  m.def("analyze_stability", &analyze_stability, py::arg("A"));

  py::class_<DlqrResult>(m, "DlqrResult")
      .def_readonly("K", &DlqrResult::K)
      .def_readonly("P", &DlqrResult::P)
      .def_readonly("closed_loop_eigenvalues", &DlqrResult::closed_loop_eigenvalues);
  m.def("dlqr", &dlqr, py::arg("A"), py::arg("B"), py::arg("Q"), py::arg("R"));
}

}  // namespace stridemap::bindings
