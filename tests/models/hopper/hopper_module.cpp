// The binding of the test-only hopper: its own pybind11 module over the installed
// stridemap headers and core library. The classes it derives from (HybridSystem,
// Section), their methods (the sections the model declares, section(name)) and the
// error translators come from stridemap._core, imported first.
#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "hopper.hpp"

namespace py = pybind11;
using stridemap::HybridSystem;
using stridemap::testing::Hopper;

PYBIND11_MODULE(_hopper, m) {
  py::module_::import("stridemap._core");
  m.doc() = "A test-only stridemap model: a planar hopper with a hardening leg spring";
  py::class_<Hopper, HybridSystem, std::shared_ptr<Hopper>>(
      m, "Hopper",
      "Planar one-legged hopper, F = k c + k3 c^3: state (x, y, xd, yd), touchdown angle from "
      "the vertical (toe ahead positive). Section 'apex': z = (y, xd).")
      .def(py::init<double, double, double, double, double>(), py::arg("mass") = 10.0,
           py::arg("stiffness") = 4000.0, py::arg("hardening") = 4e5, py::arg("leg_length") = 0.5,
           py::arg("gravity") = 9.81);
}
