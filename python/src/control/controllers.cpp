// Bindings of the stride policies.
#include "bindings.hpp"
#include "stridemap/control/bounding_controller.hpp"
#include "stridemap/control/fixed_controls.hpp"

namespace stridemap::bindings {

void init_control(py::module_& m) {
  py::class_<StridePolicy, std::shared_ptr<StridePolicy>>(m, "StridePolicy",
                                                          "Base class of stride policies.")
      .def_property_readonly("name", &StridePolicy::name)
      .def_property_readonly("parameter_names", &StridePolicy::parameter_names)
      .def_property_readonly("parameter_values", &StridePolicy::parameters);

  py::class_<FixedControls, StridePolicy, std::shared_ptr<FixedControls>>(
      m, "FixedControls", "Internal control slots held at constant values.")
      .def(py::init([](std::shared_ptr<const HybridSystem> sys, const std::vector<std::string>& slots,
                       const Vec& values) {
             return std::make_shared<FixedControls>(*sys, slots, values);
           }),
           py::arg("system"), py::arg("slots"), py::arg("values"), py::keep_alive<1, 2>());

  py::class_<BoundingGaitReference>(m, "BoundingGaitReference",
                                    "Nominal values of a bounding gait for the controllers of seed 003.")
      .def(py::init<>())
      .def_readwrite("gamma_a_td", &BoundingGaitReference::gamma_a_td)
      .def_readwrite("gamma_p_td", &BoundingGaitReference::gamma_p_td)
      .def_readwrite("gamma_p_lo", &BoundingGaitReference::gamma_p_lo)
      .def_readwrite("energy", &BoundingGaitReference::energy)
      .def_readwrite("dphi_a", &BoundingGaitReference::dphi_a)
      .def_readwrite("dphi_p", &BoundingGaitReference::dphi_p)
      .def_readwrite("forward_speed", &BoundingGaitReference::forward_speed);

  py::class_<BoundingController, StridePolicy, std::shared_ptr<BoundingController>>(
      m, "BoundingController",
      "Seed 003 controller: (32)-(33) with gain c, energy controller (35) with gain K, velocity "
      "feedback (36) with gain K_vel.")
      .def(py::init([](std::shared_ptr<const Bounding> model, const BoundingGaitReference& g,
                       double c, double K, double K_vel) {
             return std::make_shared<BoundingController>(*model, g, c, K, K_vel);
           }),
           py::arg("model"), py::arg("gait"), py::arg("c"), py::arg("K") = 0.0,
           py::arg("K_vel") = 0.0, py::keep_alive<1, 2>());
}

}  // namespace stridemap::bindings
