#include <cmath>

#include "bindings.hpp"
#include "stridemap/core/errors.hpp"

namespace stridemap::bindings {

Workspace& thread_workspace() {
  thread_local Workspace ws;
  return ws;
}

void require_vector(const char* name, const Vec& v, Eigen::Index n) {
  if (v.size() != n)
    throw InvalidArgument(name, "expected size " + std::to_string(n) + ", got " + std::to_string(v.size()));
  if (!v.allFinite()) throw InvalidArgument(name, "must be finite");
}

void require_index(const char* name, int i, int n) {
  if (i < 0 || i >= n)
    throw InvalidArgument(name, "must be in [0, " + std::to_string(n) + "), got " + std::to_string(i));
}

namespace {
std::string shown(const py::handle& o) {
  std::string r = py::repr(o).cast<std::string>();
  return r.size() <= 80 ? r : r.substr(0, 77) + "...";
}
}  // namespace

void invalid_pickle_state(const char* model, const std::string& why) {
  throw InvalidArgument("state", std::string("invalid ") + model + " pickle state (" + why + ")");
}

py::tuple parameters_state(const Vec& v) {
  py::tuple t(static_cast<std::size_t>(v.size()));
  for (Eigen::Index i = 0; i < v.size(); ++i) t[static_cast<std::size_t>(i)] = py::float_(v[i]);
  return t;
}

Vec pickle_parameters(const py::handle& state, std::size_t items, Eigen::Index n, const char* model) {
  if (!py::isinstance<py::tuple>(state))
    invalid_pickle_state(model, "expected a tuple, got " + shown(state));
  const py::tuple t = py::reinterpret_borrow<py::tuple>(state);
  if (t.size() != items)
    invalid_pickle_state(model, "expected " + std::to_string(items) + " entries, got " + std::to_string(t.size()));
  const py::handle params = t[0];
  if (!py::isinstance<py::tuple>(params) && !py::isinstance<py::list>(params))
    invalid_pickle_state(model, "the parameters must be a tuple of " + std::to_string(n) + " floats, got " +
                                    shown(params));
  const py::sequence seq = py::reinterpret_borrow<py::sequence>(params);
  if (static_cast<Eigen::Index>(seq.size()) != n)
    invalid_pickle_state(model, "expected " + std::to_string(n) + " parameters, got " +
                                    std::to_string(seq.size()));
  Vec v(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const py::handle x = seq[static_cast<std::size_t>(i)];
    if (!PyFloat_Check(x.ptr()))
      invalid_pickle_state(model, "parameter " + std::to_string(i) + " must be a float, got " + shown(x));
    v[i] = PyFloat_AS_DOUBLE(x.ptr());
    if (!std::isfinite(v[i]))
      invalid_pickle_state(model, "parameter " + std::to_string(i) + " must be finite, got " + shown(x));
  }
  return v;
}

void refuse_rebuilding(py::module_& m, const char* name) {
  const py::object cls = m.attr(name);
  const py::detail::type_info* type = py::detail::get_type_info(reinterpret_cast<PyTypeObject*>(cls.ptr()));
  const py::object original = cls.attr("__setstate__");
  const std::string label = name;
  cls.attr("__setstate__") = py::cpp_function(
      [original, type, label](py::handle self, py::object state) {
        // pybind11 ignores a second initialisation of a registered instance; say so instead
        if (py::isinstance(self, py::handle(reinterpret_cast<PyObject*>(type->type)))) {
          auto* inst = reinterpret_cast<py::detail::instance*>(self.ptr());
          const py::detail::value_and_holder vh = inst->get_value_and_holder(type, false);
          if (vh && vh.holder_constructed())
            throw py::type_error(label + ".__setstate__: this " + label +
                                 " is already built and immutable: its state cannot be "
                                 "replaced (pickle.loads builds a new object)");
        }
        if (!py::isinstance<py::tuple>(state))
          invalid_pickle_state(label.c_str(), "expected a tuple, got " + shown(state));
        original(self, state);
      },
      // (not named __setstate__: pybind11 treats a function of that name as a constructor and
      // skips it on a built instance, which is the silence this wrapper replaces)
      py::name("setstate"), py::is_method(cls), py::arg("state"));
}

}  // namespace stridemap::bindings

PYBIND11_MODULE(_core, m) {
  using namespace stridemap::bindings;
  m.doc() = "stridemap C++ core: hybrid integration, return maps and exact Jacobians";
  init_errors(m);
  init_hybrid(m);
  init_models(m);
  init_control(m);
  init_minitaur(m);
  init_pronking(m);
  init_analysis(m);
  init_constrained(m);
  init_interrupt(m);
  for (const char* name : {"SLIP", "Bounding", "Minitaur", "Pronking", "FiveBarLeg", "Terrain"})
    refuse_rebuilding(m, name);
}
