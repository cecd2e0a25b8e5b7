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

Vec pickle_parameters(const py::tuple& state, std::size_t items, Eigen::Index n, const char* model) {
  const std::string what = std::string("invalid ") + model + " pickle state";
  if (state.size() != items) throw InvalidArgument("state", what);
  const Vec v = state[0].cast<Vec>();
  if (v.size() != n) throw InvalidArgument("state", what);
  return v;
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
}
