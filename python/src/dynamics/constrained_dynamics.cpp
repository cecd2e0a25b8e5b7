// Bindings of the constrained equations of motion (seed 001, (2), (3), (26)-(27),
// (A10)-(A13), (b.1)-(b.2)) as the submodule _core.constrained. Argument names
// equal the C++ parameter names; errors map to ValueError naming the argument.
#include <optional>
#include <vector>

#include "bindings.hpp"
#include "stridemap/core/errors.hpp"
#include "stridemap/dynamics/constrained_dynamics.hpp"

namespace stridemap::bindings {

void init_constrained(py::module_& parent) {
  py::module_ m = parent.def_submodule(
      "constrained",
      "Constrained equations of motion A xdd = C u + g + E^T f, h + E xdd = 0 (seed 001, App. A).");
  m.attr("RANK_TOLERANCE") = kRankTolerance;
  m.attr("CONSTRAINT_TOLERANCE") = kConstraintTolerance;

  m.def(
      "accelerations",
      [](const Mat& A, const Mat& C, const Vec& u, const Vec& g, const Mat& E, const Vec& h) {
        const ConstrainedAccelerations r = constrained_accelerations(A, C, u, g, E, h);
        return py::make_tuple(r.xdd, r.f);
      },
      py::arg("A"), py::arg("C"), py::arg("u"), py::arg("g"), py::arg("E"), py::arg("h"),
      "(xdd, f): accelerations (A11) and constraint forces (A10) for torques u.\n\n"
      "f = -(E A^-1 E^T)^-1 (E A^-1 (C u + g) + h), xdd = A^-1 (C u + g + E^T f).");
  m.def("projector", &constrained_projector, py::arg("A"), py::arg("E"),
        "P = A^-1 - A^-1 E^T (E A^-1 E^T)^-1 E A^-1 of (A13); E P = 0.");
  m.def("complement_basis", &complement_basis, py::arg("E"),
        "E_p, (n - m) x n: orthonormal rows completing E to a basis (A6), E_p E^T = 0.");

  py::class_<ReducedEquation>(m, "ReducedEquation",
                              "The reduced relation (3)/(A12): QC u = rhs with Q = E_p P.")
      .def_readonly("Ep", &ReducedEquation::Ep)
      .def_readonly("P", &ReducedEquation::P)
      .def_readonly("Q", &ReducedEquation::Q)
      .def_readonly("QC", &ReducedEquation::QC)
      .def_readonly("rhs", &ReducedEquation::rhs);
  m.def(
      "reduced_equation",
      [](const Mat& A, const Mat& C, const Vec& g, const Mat& E, const Vec& xdd, std::optional<Mat> Ep) {
        return reduced_equation(A, C, g, E, xdd, Ep ? *Ep : Mat());
      },
      py::arg("A"), py::arg("C"), py::arg("g"), py::arg("E"), py::arg("xdd"), py::arg("E_p") = py::none(),
      "Q C u = Q (A xdd - g), Q = E_p P (3)/(A12)-(A13); E_p defaults to complement_basis(E).");
  m.def("minimum_norm_torque", &minimum_norm_torque, py::arg("A"), py::arg("C"), py::arg("g"),
        py::arg("E"), py::arg("h"), py::arg("xdd"),
        "u minimising |u|^2 subject to (3), from the KKT system (27). Raises ValueError if xdd violates\n"
        "h + E xdd = 0 or QC lacks full row rank n - m (then (27) is singular).");

  py::class_<FloorCheck>(m, "FloorCheck", "The floor conditions (b.1)-(b.2), per contact.")
      .def_readonly("normal_force", &FloorCheck::normal_force)
      .def_readonly("tangential_force", &FloorCheck::tangential_force)
      .def_readonly("friction_margin", &FloorCheck::friction_margin)
      .def_readonly("unilateral", &FloorCheck::unilateral)
      .def_readonly("friction", &FloorCheck::friction)
      .def_property_readonly("ok", &FloorCheck::ok);
  m.def(
      "floor_conditions",
      [](const Vec& f, const std::vector<int>& normal, const std::vector<std::vector<int>>& tangential,
         double mu) {
        if (tangential.size() != normal.size())
          throw InvalidArgument("tangential", "needs one list of indices per contact (one per normal index)");
        std::vector<FloorContact> contacts(normal.size());
        for (std::size_t i = 0; i < normal.size(); ++i) contacts[i] = FloorContact{normal[i], tangential[i]};
        return check_floor_conditions(f, contacts, mu);
      },
      py::arg("f"), py::arg("normal"), py::arg("tangential"), py::arg("mu"),
      "(b.1) f[normal[c]] >= 0 and (b.2) |f[tangential[c]]| <= mu f[normal[c]] for every contact c.");
}

}  // namespace stridemap::bindings
