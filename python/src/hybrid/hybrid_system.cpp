// Bindings of the hybrid layer: systems, sections, options, simulation.
#include <optional>

#include "bindings.hpp"
#include "core/interrupt.hpp"
#include "stridemap/hybrid/hybrid_system.hpp"
#include "stridemap/hybrid/section.hpp"

namespace stridemap::bindings {

void init_hybrid(py::module_& m) {
  py::enum_<IntegratorKind>(m, "IntegratorKind")
      .value("cvodes", IntegratorKind::kCvodes)
      .value("arkode", IntegratorKind::kArkode)
      .value("dop853", IntegratorKind::kDop853);

  py::enum_<FailureCheck>(m, "FailureCheck", "How a ReturnMap confirms a failed stride.")
      .value("none", FailureCheck::kNone)
      .value("tighter", FailureCheck::kTighter)
      .value("other_backend", FailureCheck::kOtherBackend);

  py::class_<SimulationOptions>(m, "SimulationOptions", "Options of a hybrid simulation.")
      .def(py::init<>())
      .def_readwrite("integrator", &SimulationOptions::integrator)
      .def_readwrite("rtol", &SimulationOptions::rtol)
      .def_readwrite("atol", &SimulationOptions::atol)
      .def_readwrite("max_phase_time", &SimulationOptions::max_phase_time)
      .def_readwrite("max_steps", &SimulationOptions::max_steps)
      .def_readwrite("max_step", &SimulationOptions::max_step)
      .def_readwrite("max_events", &SimulationOptions::max_events)
      .def_readwrite("guard_tol", &SimulationOptions::guard_tol)
      .def_readwrite("dense_dt", &SimulationOptions::dense_dt)
      .def_readwrite("max_samples", &SimulationOptions::max_samples)
      .def_readwrite("sensitivity_error_control", &SimulationOptions::sensitivity_error_control)
      .def_readwrite("confirm_failures", &SimulationOptions::confirm_failures)
      .def("validate", &SimulationOptions::validate);

  // Before HybridSystem, whose section() returns one (the signature names the class).
  py::class_<Section, std::shared_ptr<Section>>(m, "Section", "A Poincare section.")
      .def_property_readonly("name", &Section::name)
      .def_property_readonly("coordinates", &Section::coordinates)
      .def_property_readonly("dim", &Section::dim);

  py::class_<HybridSystem, std::shared_ptr<HybridSystem>>(m, "HybridSystem",
                                                          "Base class of all models.")
      .def_property_readonly("name", &HybridSystem::name)
      .def(
          "section",
          [](const HybridSystem& s, const std::optional<std::string>& name) {
            const auto names = s.section_names();
            if (!name && names.empty()) throw InvalidArgument("section", s.name() + " declares no section");
            return s.section(name ? *name : names.front());
          },
          py::arg("name") = py::none(),
          "The section the model declares under this name (default: the first declared).")
      .def("section_names", &HybridSystem::section_names, "The names of the sections the model declares.")
      .def_property_readonly("state_names", &HybridSystem::state_names)
      .def_property_readonly("parameter_names", &HybridSystem::parameter_names)
      .def(
          "parameter_units",
          [](const HybridSystem& s) {
            py::dict d;
            for (std::size_t i = 0; i < s.parameter_names().size(); ++i)
              d[py::str(s.parameter_names()[i])] = s.parameter_units()[i];
            return d;
          },
          "The SI unit of each physical parameter, {name: unit} in the order of parameter_names "
          "('' where the model gives none).")
      .def_property_readonly("internal_names", &HybridSystem::internal_names)
      .def_property_readonly("parameter_values", &HybridSystem::parameters)
      .def_property_readonly("phase_names",
                             [](const HybridSystem& s) {
                               std::vector<std::string> v;
                               for (int i = 0; i < s.num_phases(); ++i) v.push_back(s.phase(i).name());
                               return v;
                             })
      .def_property_readonly("guard_names",
                             [](const HybridSystem& s) {
                               std::vector<std::string> v;
                               for (int i = 0; i < s.num_guards(); ++i) v.push_back(s.guard(i).name());
                               return v;
                             })
      .def("initial_p", &HybridSystem::initial_p)
      .def("phase_index", &HybridSystem::phase_index, py::arg("name"))
      .def("guard_index", &HybridSystem::guard_index, py::arg("name"))
      .def("internal_index", &HybridSystem::internal_index, py::arg("name"))
      .def("energy",
           [](const HybridSystem& s, int phase, const Vec& x, const Vec& p) {
             require_index("phase", phase, s.num_phases());
             require_vector("x", x, s.num_states());
             require_vector("p", p, s.num_p());
             return finite_result(s.energy(phase, x, p), "x, p", "the energy");
           },
           py::arg("phase"), py::arg("x"), py::arg("p"), "Total mechanical energy, J.")
      .def("vector_field",
           [](const HybridSystem& s, int phase, const Vec& x, const Vec& p) {
             require_index("phase", phase, s.num_phases());
             require_vector("x", x, s.num_states());
             require_vector("p", p, s.num_p());
             Vec f(s.num_states());
             s.phase(phase).vector_field(x, p, f);
             return finite_result(f, "x, p", "the vector field");
           },
           py::arg("phase"), py::arg("x"), py::arg("p"))
      .def("guard_value",
           [](const HybridSystem& s, int guard, const Vec& x, const Vec& p) {
             require_index("guard", guard, s.num_guards());
             require_vector("x", x, s.num_states());
             require_vector("p", p, s.num_p());
             return finite_result(s.guard(guard).value(x, p), "x, p", "the guard value");
           },
           py::arg("guard"), py::arg("x"), py::arg("p"));

  py::class_<EventRecord>(m, "EventRecord", "One event of a simulation.")
      .def_readonly("guard", &EventRecord::guard)
      .def_readonly("from_phase", &EventRecord::from_phase)
      .def_readonly("to_phase", &EventRecord::to_phase)
      .def_readonly("t", &EventRecord::t)
      .def_readonly("x", &EventRecord::x)
      .def_readonly("p", &EventRecord::p)
      .def_readonly("S", &EventRecord::S)
      .def_readonly("dt", &EventRecord::dt);

  py::class_<SimulationResult>(m, "SimulationResult")
      .def_readonly("reached_section", &SimulationResult::reached_section)
      .def_readonly("t", &SimulationResult::t)
      .def_readonly("phase", &SimulationResult::phase)
      .def_readonly("x", &SimulationResult::x)
      .def_readonly("q", &SimulationResult::q)
      .def_readonly("S", &SimulationResult::S)
      .def_readonly("dt", &SimulationResult::dt)
      .def_readonly("phases", &SimulationResult::phases)
      .def_readonly("events", &SimulationResult::events);

  m.def(
      "simulate",
      [](std::shared_ptr<const HybridSystem> sys, int phase0, const Vec& x0, const Vec& p0,
         double t_final, const SimulationOptions& opt) {
        Trajectory traj;
        const SimulationResult res = interruptible([&](Workspace& ws) {
          return simulate(*sys, nullptr, nullptr, phase0, x0, p0, nullptr, t_final, opt, ws, &traj);
        });
        Mat X(static_cast<Eigen::Index>(traj.x.size()), sys->num_states());
        for (std::size_t i = 0; i < traj.x.size(); ++i) X.row(static_cast<Eigen::Index>(i)) = traj.x[i].transpose();
        return py::make_tuple(res, traj.t, X, traj.phase);
      },
      py::arg("system"), py::arg("phase"), py::arg("x0"), py::arg("p"), py::arg("t_final"),
      py::arg("options") = SimulationOptions(),
      "Simulates a model without policy or section until t_final; returns (result, t, x, phase).");

  m.def(
      "saltation_matrix",
      [](const HybridSystem& s, int guard, int phase, const Vec& x, const Vec& p) {
        require_index("guard", guard, s.num_guards());
        require_index("phase", phase, s.num_phases());
        require_vector("x", x, s.num_states());
        require_vector("p", p, s.num_p());
        return finite_result(saltation_matrix(s, guard, phase, x, p), "x, p", "the saltation matrix");
      },
      py::arg("system"), py::arg("guard"), py::arg("phase"), py::arg("x"), py::arg("p"),
        "Saltation matrix of a guard for the combined variation of [x; p].");
}

}  // namespace stridemap::bindings
