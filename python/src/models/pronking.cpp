// Bindings of the pronking model and its pitch controller (seed 000).
#include "bindings.hpp"
#include "stridemap/control/pronk_pitch_control.hpp"
#include "stridemap/models/pronking.hpp"

namespace stridemap::bindings {

namespace {
void check_sizes(const Vec& x, const Vec& p) {
  require_vector("x", x, 8);
  require_vector("p", p, 23);
}
Pronking::Leg parse_leg(const std::string& leg) {
  if (leg == "back") return Pronking::kBack;
  if (leg == "front") return Pronking::kFront;
  throw InvalidArgument("leg", "must be 'back' or 'front', got '" + leg + "'");
}
}  // namespace

void init_pronking(py::module_& m) {
  py::class_<PronkingParameters>(m, "PronkingParameters",
                                 "Physical parameters of the pronking model (seed 000, SI units).")
      .def(py::init<>())
      .def_readwrite("body_mass", &PronkingParameters::body_mass)
      .def_readwrite("body_inertia", &PronkingParameters::body_inertia)
      .def_readwrite("half_hip_spacing", &PronkingParameters::half_hip_spacing)
      .def_readwrite("leg_length", &PronkingParameters::leg_length)
      .def_readwrite("stiffness", &PronkingParameters::stiffness)
      .def_readwrite("damping", &PronkingParameters::damping)
      .def_readwrite("leg_mass", &PronkingParameters::leg_mass)
      .def_readwrite("leg_inertia", &PronkingParameters::leg_inertia)
      .def_readwrite("leg_com", &PronkingParameters::leg_com)
      .def_readwrite("gravity", &PronkingParameters::gravity)
      .def_readwrite("positioning_time", &PronkingParameters::positioning_time);

  py::class_<Pronking, HybridSystem, std::shared_ptr<Pronking>>(
      m, "Pronking",
      "Planar pronking model with leg mass and damping (seed 000). State (x, y, theta, xd, yd, "
      "thetad, clock_back, clock_front); theta > 0 nose up; leg angles from the vertical, toe "
      "ahead positive. Section 'apex': z = (y, theta, xd, thetad, gamma_b_td, gamma_f_td).")
      .def(py::init([](const PronkingParameters& q, bool seed_mass_form) {
             return std::make_shared<Pronking>(q, seed_mass_form);
           }),
           py::arg("parameters"), py::arg("seed_mass_form") = true)
      .def_property_readonly("seed_mass_form", &Pronking::seed_mass_form)
      .def_static("design_inertia", &Pronking::design_inertia, py::arg("stiffness"),
                  py::arg("mass"), py::arg("damping"), py::arg("half_hip_spacing"),
                  "Body inertia of the design rule (seed eqs 25-28), kg m^2.")
      .def_static(
          "angular_momentum",
          [](const Vec& x, const Vec& p) {
            check_sizes(x, p);
            return finite_result(Pronking::angular_momentum(x, p), "x, p", "the angular momentum");
          },
          py::arg("x"), py::arg("p"),
          "Angular momentum of body and legs about the system CoM (seed eq. 4), kg m^2/s.")
      .def_static(
          "angular_momentum_coefficients",
          [](double theta, double gb, double gf, const Vec& p) {
            require_vector("p", p, 23);
            double D1, D2, D3;
            Pronking::angular_momentum_coefficients(theta, gb, gf, p, D1, D2, D3);
            finite_result(Eigen::Vector3d(D1, D2, D3), "theta, gamma_b, gamma_f, p", "(D1, D2, D3)");
            return py::make_tuple(D1, D2, D3);
          },
          py::arg("theta"), py::arg("gamma_b"), py::arg("gamma_f"), py::arg("p"),
          "(D1, D2, D3) of eq. (4).")
      .def_static(
          "air_leg_angle",
          [](const std::string& leg, const Vec& x, const Vec& p) {
            check_sizes(x, p);
            double g, gd;
            Pronking::air_leg_angle(parse_leg(leg), x, p, g, gd);
            finite_result(Eigen::Vector2d(g, gd), "x, p", "the air leg angle and rate");
            return py::make_tuple(g, gd);
          },
          py::arg("leg"), py::arg("x"), py::arg("p"),
          "(gamma, gammad) of a leg on its prescribed air trajectory.")
      .def_static(
          "stance_leg_angle",
          [](const std::string& leg, const Vec& x, const Vec& p) {
            check_sizes(x, p);
            double g, gd;
            Pronking::stance_leg_angle(parse_leg(leg), x, p, g, gd);
            finite_result(Eigen::Vector2d(g, gd), "x, p", "the stance leg angle and rate");
            return py::make_tuple(g, gd);
          },
          py::arg("leg"), py::arg("x"), py::arg("p"),
          "(gamma, gammad) of a leg whose toe is at its toe slot.")
      // Pickling: the parameter struct as floats (parameter_names order) and the mass form.
      .def(py::pickle(
          [](const Pronking& s) { return py::make_tuple(parameters_state(s.parameters()), s.seed_mass_form()); },
          [](const py::tuple& t) {
            const Vec v = pickle_parameters(t, 2, 11, "Pronking");
            const bool seed_mass_form = pickle_item<py::bool_>(t, 1, "a bool (seed_mass_form)", "Pronking");
            return rebuild_from_state("Pronking", [&] {
              return std::make_shared<Pronking>(PronkingParameters::from_vector(v), seed_mass_form);
            });
          }));

  py::class_<PronkControlGains>(m, "PronkControlGains",
                                "Gains and set points of the pronking controller.")
      .def(py::init<>())
      .def_readwrite("forward_speed", &PronkControlGains::forward_speed)
      .def_readwrite("apex_height", &PronkControlGains::apex_height)
      .def_readwrite("speed_gain", &PronkControlGains::speed_gain)
      .def_readwrite("energy_gain", &PronkControlGains::energy_gain)
      .def_readwrite("max_gamma_dif", &PronkControlGains::max_gamma_dif)
      .def_readwrite("seed_law_gain", &PronkControlGains::seed_law_gain)
      .def_readwrite("pitch_gain", &PronkControlGains::pitch_gain)
      .def_readwrite("pitch_rate_gain", &PronkControlGains::pitch_rate_gain);

  py::class_<PronkPitchControl, StridePolicy, std::shared_ptr<PronkPitchControl>>(
      m, "PronkPitchControl",
      "Seed 000 pitch control by gamma_dif (15)-(21) with a speed and height law for gamma_sum "
      "and the stance torque.")
      .def(py::init([](std::shared_ptr<const Pronking> plant, const PronkingParameters& cm,
                       const PronkControlGains& g, bool pitch_control) {
             return std::make_shared<PronkPitchControl>(*plant, cm, g, pitch_control);
           }),
           py::arg("plant"), py::arg("controller_model"), py::arg("gains"),
           py::arg("pitch_control") = true, py::keep_alive<1, 2>())
      .def_property_readonly("pitch_control", &PronkPitchControl::pitch_control)
      .def(
          "touchdown_command",
          [](const PronkPitchControl& c, const Vec& x, const Vec& p) {
            check_sizes(x, p);
            double gb, gf;
            c.touchdown_command(x, p, gb, gf);
            return py::make_tuple(gb, gf);
          },
          py::arg("x"), py::arg("p"), "(gamma_b_td, gamma_f_td) commanded at a liftoff into flight.")
      .def_static(
          "pitch_coefficients",
          [](double theta_td, double thetad_td, double tau_sum, double xd, double gamma_sum,
             double Tst, double I, double d, double k, double b, double L) {
            double a0, a1;
            PronkPitchControl::pitch_coefficients(theta_td, thetad_td, tau_sum, xd, gamma_sum, Tst,
                                                  I, d, k, b, L, a0, a1);
            finite_result(Eigen::Vector2d(a0, a1), "theta_td, thetad_td, tau_sum, forward_speed, gamma_sum",
                          "(a0, a1)");
            return py::make_tuple(a0, a1);
          },
          py::arg("theta_td"), py::arg("thetad_td"), py::arg("tau_sum"), py::arg("forward_speed"),
          py::arg("gamma_sum"), py::arg("stance_time"), py::arg("body_inertia"),
          py::arg("half_hip_spacing"), py::arg("stiffness"), py::arg("damping"),
          py::arg("leg_length"), "(a0, a1) of eq. (17) from the linear pitch dynamics (14).");
}

}  // namespace stridemap::bindings
