#pragma once
// Shared declarations of the binding layer (the only code that sees Python).
#include <cmath>
#include <string>

#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "stridemap/core/errors.hpp"
#include "stridemap/hybrid/simulator.hpp"

namespace stridemap::bindings {

namespace py = pybind11;

void init_errors(py::module_& m);
void init_hybrid(py::module_& m);
void init_analysis(py::module_& m);
void init_models(py::module_& m);
void init_control(py::module_& m);
void init_minitaur(py::module_& m);
void init_pronking(py::module_& m);
void init_constrained(py::module_& m);
void init_interrupt(py::module_& m);

/// One Workspace per OS thread for calls made from Python.
Workspace& thread_workspace();

/// Argument checks of the raw bindings (InvalidArgument, i.e. ValueError, naming the
/// argument): a vector of @p n finite entries; an index in [0, n).
void require_vector(const char* name, const Vec& v, Eigen::Index n);
void require_index(const char* name, int i, int n);

/// @p value, computed by a raw core function from finite arguments, if it is finite;
/// otherwise (an overflow for extreme arguments) InvalidArgument naming @p names, the
/// arguments it was computed from, and @p what it is.
inline bool all_finite(double v) { return std::isfinite(v); }
template <typename D>
bool all_finite(const Eigen::MatrixBase<D>& v) { return v.allFinite(); }
template <typename T>
T finite_result(T value, const char* names, const char* what) {
  if (!all_finite(value))
    throw InvalidArgument(names, std::string(what) +
                                     " is not finite for these arguments (out of the floating-point range)");
  return value;
}

/// Pickle states hold plain Python objects only (floats, bools, tuples, lists, the
/// picklable core classes), never NumPy arrays: unpickling a state then never runs
/// NumPy's own unpickling (its dtype state), so a corrupted pickle cannot reach it.
///
/// The parameters @p v as a tuple of Python floats.
py::tuple parameters_state(const Vec& v);

/// The parameter vector of a model's pickle state (parameters, then @p items - 1 more
/// entries): the state a tuple of @p items entries whose first is a tuple (or list) of
/// @p n finite Python floats; otherwise a ValueError "state: invalid <model> pickle
/// state (...)" naming @p model and what is wrong.
Vec pickle_parameters(const py::handle& state, std::size_t items, Eigen::Index n, const char* model);

/// Entry @p i of a pickle state checked to be of the Python type @p T (bool, a core
/// class); otherwise the ValueError of pickle_parameters().
template <typename T>
T pickle_item(const py::tuple& state, std::size_t i, const char* what, const char* model);

/// Throws the ValueError "state: invalid <model> pickle state (<why>)".
[[noreturn]] void invalid_pickle_state(const char* model, const std::string& why);

/// Builds an object from a checked pickle state: a parameter refused by the object's
/// own checks (InvalidArgument) is reported as an invalid pickle state of @p model.
template <typename F>
auto rebuild_from_state(const char* model, F&& build) -> decltype(build()) {
  try {
    return build();
  } catch (const InvalidArgument& e) {
    invalid_pickle_state(model, e.what());
  }
}

/// Models and the other immutable core objects are built once: __setstate__ on a built
/// object (which pybind11 would silently ignore) raises TypeError naming the class.
void refuse_rebuilding(py::module_& m, const char* name);

template <typename T>
T pickle_item(const py::tuple& state, std::size_t i, const char* what, const char* model) {
  if (!py::isinstance<T>(state[i]))
    invalid_pickle_state(model, "entry " + std::to_string(i) + " must be " + what + ", got " +
                                    py::repr(state[i]).cast<std::string>().substr(0, 80));
  return state[i].cast<T>();
}

}  // namespace stridemap::bindings
