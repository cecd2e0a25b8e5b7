#pragma once
// Shared declarations of the binding layer (the only code that sees Python).
#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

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

/// The parameter vector of a model's pickle state (parameters, then @p items - 1 more
/// entries): checks the tuple's size and the vector's (@p n), naming @p model otherwise.
Vec pickle_parameters(const py::tuple& state, std::size_t items, Eigen::Index n, const char* model);

}  // namespace stridemap::bindings
