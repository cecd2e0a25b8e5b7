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
      .def("section",
           [](const Slip& s, const std::string& name) -> std::shared_ptr<const Section> {
             if (name == "apex") return s.apex_section();
             throw InvalidArgument("section", "unknown section '" + name + "' (known: apex)");
           },
           py::arg("name") = "apex")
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
      .def("section",
           [](const Bounding& b, const std::string& name) -> std::shared_ptr<const Section> {
             if (name == "anterior_touchdown") return b.anterior_touchdown_section();
             if (name == "apex") return b.apex_section();
             if (name == "anterior_touchdown_to_posterior_liftoff")
               return b.anterior_touchdown_to_posterior_liftoff_section();
             if (name == "posterior_liftoff_to_anterior_touchdown")
               return b.posterior_liftoff_to_anterior_touchdown_section();
             throw InvalidArgument("section", "unknown section '" + name +
                                                  "' (known: anterior_touchdown, apex, "
                                                  "anterior_touchdown_to_posterior_liftoff, "
                                                  "posterior_liftoff_to_anterior_touchdown)");
           },
           py::arg("name") = "anterior_touchdown")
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
                        BoundingParameters q;
                        q.mass = v[0];
                        q.inertia = v[1];
                        q.hip_to_com = v[2];
                        q.leg_length = v[3];
                        q.stiffness = v[4];
                        q.gravity = v[5];
                        return rebuild_from_state("Bounding", [&] { return std::make_shared<Bounding>(q); });
                      }));
}

}  // namespace stridemap::bindings
