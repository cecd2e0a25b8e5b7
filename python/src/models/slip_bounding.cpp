// Bindings of the models.
#include "bindings.hpp"
#include "stridemap/models/bounding.hpp"
#include "stridemap/models/slip.hpp"

namespace stridemap::bindings {

void init_models(py::module_& m) {
  py::class_<Slip, HybridSystem, std::shared_ptr<Slip>>(
      m, "SLIP",
      "Spring-loaded inverted pendulum: state (x, y, xd, yd), touchdown angle from the vertical "
      "(toe ahead positive). Section 'apex': z = (y, xd).")
      .def(py::init<double, double, double, double>(), py::arg("mass") = 80.0,
           py::arg("stiffness") = 20000.0, py::arg("leg_length") = 1.0, py::arg("gravity") = 9.81)
      // Pickling (sweeps send models to worker processes): the physical parameters as floats.
      .def(py::pickle([](const Slip& s) { return py::make_tuple(parameters_state(s.parameters())); },
                      [](const py::tuple& t) {
                        const Vec v = pickle_parameters(t, 1, 4, "SLIP");
                        return rebuild_from_state("SLIP", [&] { return std::make_shared<Slip>(v[0], v[1], v[2], v[3]); });
                      }));

  py::class_<Bounding, HybridSystem, std::shared_ptr<Bounding>>(
      m, "Bounding",
      "Sagittal bounding model with massless springy legs (seed 003, Table I). State "
      "(x, y, theta, xd, yd, thetad); theta > 0 nose up; leg angles from the vertical, toe ahead "
      "positive. Sections 'anterior_touchdown' (z = y, theta, xd, yd, thetad) and 'apex' "
      "(z = y, theta, xd, thetad).")
      .def(py::init([](double mass, double inertia, double hip_to_com, double leg_length,
                       double stiffness, double gravity) {
             BoundingParameters q;
             q.mass = mass;
             q.inertia = inertia;
             q.hip_to_com = hip_to_com;
             q.leg_length = leg_length;
             q.stiffness = stiffness;
             q.gravity = gravity;
             return std::make_shared<Bounding>(q);
           }),
           py::arg("mass") = 20.865, py::arg("inertia") = 1.39, py::arg("hip_to_com") = 0.276,
           py::arg("leg_length") = 0.323, py::arg("stiffness") = 7040.0, py::arg("gravity") = 9.81)
      .def_static(
          "leg_angle",
          [](const std::string& leg, const Vec& x, const Vec& p) {
            if (leg != "anterior" && leg != "posterior")
              throw InvalidArgument("leg", "must be 'anterior' or 'posterior'");
            require_vector("x", x, 6);
            require_vector("p", p, 14);
            Vec gx(6), gp(14);
            return finite_result(Bounding::leg_angle(leg == "anterior" ? Bounding::kAnterior : Bounding::kPosterior,
                                                     x, p, gx, gp),
                                 "x, p", "the leg angle");
          },
          py::arg("leg"), py::arg("x"), py::arg("p"),
          "Angle of a stance leg from the vertical (toe ahead positive), rad.")
      // Pickling: the parameter struct as floats, in the order of parameter_names.
      .def(py::pickle([](const Bounding& b) { return py::make_tuple(parameters_state(b.parameters())); },
                      [](const py::tuple& t) {
                        const Vec v = pickle_parameters(t, 1, 6, "Bounding");
                        return rebuild_from_state("Bounding", [&] {
                          return std::make_shared<Bounding>(BoundingParameters::from_vector(v));
                        });
                      }));
}

}  // namespace stridemap::bindings
