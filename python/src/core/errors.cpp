// Exceptions: StrideError and its subclasses carry .status, .phase, .time and
// .state; InvalidArgument maps to ValueError; ConvergenceError to a RuntimeError
// subclass.
#include "bindings.hpp"
#include "stridemap/core/errors.hpp"

namespace stridemap::bindings {

namespace {
PyObject* g_stride = nullptr;
PyObject* g_classes[kNumStatus] = {nullptr};
PyObject* g_convergence = nullptr;

PyObject* make_class(py::module_& m, const char* name, PyObject* base, const char* doc) {
  PyObject* cls = PyErr_NewExceptionWithDoc((std::string("stridemap._core.") + name).c_str(), doc,
                                            base, nullptr);
  if (!cls) throw py::error_already_set();
  m.add_object(name, py::handle(cls));
  return cls;
}

void raise_stride(const StrideError& e) {
  const int s = static_cast<int>(e.status());
  PyObject* cls = (s >= 0 && s < kNumStatus && g_classes[s]) ? g_classes[s] : g_stride;
  py::object inst = py::reinterpret_steal<py::object>(PyObject_CallFunction(cls, "s", e.what()));
  if (!inst) return;  // error already set
  inst.attr("status") = py::str(status_name(e.status()));
  inst.attr("phase") = py::str(e.phase());
  inst.attr("time") = py::float_(e.time());
  inst.attr("state") = py::cast(e.state());
  PyErr_SetObject(cls, inst.ptr());
}
}  // namespace

void init_errors(py::module_& m) {
  g_stride = make_class(m, "StrideError", PyExc_RuntimeError,
                        "A stride could not be completed. Attributes: status, phase, time, state.");
  g_classes[static_cast<int>(StrideStatus::kFell)] =
      make_class(m, "FallError", g_stride, "A hip or the torso reached the ground.");
  g_classes[static_cast<int>(StrideStatus::kNoTouchdown)] =
      make_class(m, "NoTouchdownError", g_stride, "A flight phase exceeded its maximum duration.");
  g_classes[static_cast<int>(StrideStatus::kNoLiftoff)] =
      make_class(m, "NoLiftoffError", g_stride, "A stance phase exceeded its maximum duration.");
  g_classes[static_cast<int>(StrideStatus::kIntegratorFailure)] =
      make_class(m, "IntegratorError", g_stride, "SUNDIALS or the event search failed.");
  g_classes[static_cast<int>(StrideStatus::kInvalidState)] = make_class(
      m, "InvalidStateError", g_stride, "The state lies outside the section's domain.");
  g_classes[static_cast<int>(StrideStatus::kSectionNotReached)] = make_class(
      m, "SectionNotReachedError", g_stride, "Too many events before the section was reached.");
  g_classes[static_cast<int>(StrideStatus::kConstraintViolated)] =
      make_class(m, "ConstraintViolationError", g_stride, "A model constraint was violated.");
  g_convergence = make_class(m, "ConvergenceError", PyExc_RuntimeError,
                             "A numerical search (Newton, NLopt, Riccati) did not converge.");
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const StrideError& e) {
      raise_stride(e);
    } catch (const InvalidArgument& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const ConvergenceError& e) {
      PyErr_SetString(g_convergence, e.what());
    }
  });
  py::dict codes;
  for (int s = 0; s < kNumStatus; ++s) codes[py::int_(s)] = py::str(status_name(static_cast<StrideStatus>(s)));
  m.attr("STATUS_NAMES") = codes;
}

}  // namespace stridemap::bindings
