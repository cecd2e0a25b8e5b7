// Bindings of the Minitaur model (seed 002): five-bar leg kinematics, terrain,
// the model and the virtual pivot point policy.
#include "bindings.hpp"
#include "stridemap/control/virtual_pivot.hpp"
#include "stridemap/models/five_bar_leg.hpp"
#include "stridemap/models/minitaur.hpp"
#include "stridemap/models/terrain.hpp"

namespace stridemap::bindings {

namespace {
Minitaur::Leg parse_leg(const std::string& leg) {
  if (leg == "anterior") return Minitaur::kAnterior;
  if (leg == "posterior") return Minitaur::kPosterior;
  throw InvalidArgument("leg", "must be 'anterior' or 'posterior', got '" + leg + "'");
}
}  // namespace

void init_minitaur(py::module_& m) {
  py::class_<FiveBarLeg>(m, "FiveBarLeg",
                         "Minitaur's five-bar leg (seed 002, Appendix A re-derived): motor angles "
                         "(q1, q2) <-> virtual leg (length l_v, angle phi = theta_v - q3).")
      .def(py::init([](double upper, double lower, double foot) {
             FiveBarLeg l{upper, lower, foot};
             l.validate();
             return l;
           }),
           py::arg("upper") = 0.1, py::arg("lower") = 0.2, py::arg("foot") = 0.025)
      .def_readonly("upper", &FiveBarLeg::upper)
      .def_readonly("lower", &FiveBarLeg::lower)
      .def_readonly("foot", &FiveBarLeg::foot)
      .def_property_readonly("min_length", &FiveBarLeg::min_length)
      .def_property_readonly("max_length", &FiveBarLeg::max_length)
      .def(
          "forward",
          [](const FiveBarLeg& l, double q1, double q2) {
            const VirtualLeg v = l.forward(q1, q2);
            return py::make_tuple(v.length, v.angle);
          },
          py::arg("q1"), py::arg("q2"),
          "(l_v, phi) of the motor angles (2.1); theta_v = q3 + phi.")
      .def("jacobian", &FiveBarLeg::jacobian, py::arg("q1"), py::arg("q2"),
           "d(l_v, theta_v)/d(q1, q2, q3), 2x3 (the leg's block of J(q), (2.1)).")
      .def("inverse", &FiveBarLeg::inverse, py::arg("length"), py::arg("angle"),
           "Motor angles (q1, q2) of the virtual leg (length, phi).")
      .def("motor_torques", &FiveBarLeg::motor_torques, py::arg("q1"), py::arg("q2"),
           py::arg("axial_force"), py::arg("leg_torque"),
           "tau = J^T F (2.2) for F = (axial force N, torque about theta_v N m).")
      // Pickling: the three lengths as a tuple of floats.
      .def(py::pickle([](const FiveBarLeg& l) { return py::make_tuple(py::make_tuple(l.upper, l.lower, l.foot)); },
                      [](const py::tuple& t) {
                        const Vec v = pickle_parameters(t, 1, 3, "FiveBarLeg");
                        return rebuild_from_state("FiveBarLeg", [&] {
                          FiveBarLeg l{v[0], v[1], v[2]};
                          l.validate();
                          return l;
                        });
                      }));

  py::class_<Terrain>(m, "Terrain", "Piecewise-flat ground height h(x).")
      .def(py::init<>())
      .def(py::init<std::vector<double>, std::vector<double>>(), py::arg("edges"), py::arg("heights"))
      .def_static("flat", &Terrain::flat)
      .def_static("step", &Terrain::step, py::arg("at"), py::arg("depth"),
                  "A step down of depth (m) at x = at (m).")
      .def("height", &Terrain::height, py::arg("x"))
      .def_property_readonly("edges", &Terrain::edges)
      .def_property_readonly("heights", &Terrain::heights)
      // Pickling: the edges and the heights, each a list of floats.
      .def(py::pickle([](const Terrain& g) { return py::make_tuple(g.edges(), g.heights()); },
                      [](const py::tuple& t) {
                        if (t.size() != 2) invalid_pickle_state("Terrain", "expected 2 entries, got " + std::to_string(t.size()));
                        const auto floats = [&](std::size_t i) {
                          const py::handle h = t[i];
                          if (!py::isinstance<py::list>(h) && !py::isinstance<py::tuple>(h))
                            invalid_pickle_state("Terrain", "entry " + std::to_string(i) + " must be a list of floats");
                          const py::sequence seq = py::reinterpret_borrow<py::sequence>(h);
                          return pickle_parameters(py::make_tuple(seq), 1, static_cast<Eigen::Index>(seq.size()), "Terrain");
                        };
                        const Vec edges = floats(0), heights = floats(1);
                        return rebuild_from_state("Terrain", [&] {
                          return Terrain(std::vector<double>(edges.data(), edges.data() + edges.size()),
                                         std::vector<double>(heights.data(), heights.data() + heights.size()));
                        });
                      }));

  py::class_<Minitaur, HybridSystem, std::shared_ptr<Minitaur>>(
      m, "Minitaur",
      "Sagittal Minitaur bounding with massless virtual spring legs on five-bar linkages (seed 002). "
      "State (x, y, theta, xd, yd, thetad); leg angles of the toe-to-hip vector from +x (pi/2 "
      "vertical). Section 'posterior_liftoff': z = (q1p, q2p, q3, dq1p, dq2p, dq3).")
      .def(py::init([](double mass, double inertia, double hip_spacing, double gravity,
                       double start_x, const FiveBarLeg& leg, const Terrain& terrain) {
             MinitaurParameters q;
             q.mass = mass;
             q.inertia = inertia;
             q.hip_spacing = hip_spacing;
             q.gravity = gravity;
             q.start_x = start_x;
             return std::make_shared<Minitaur>(q, leg, terrain);
           }),
           py::arg("mass") = 2.3, py::arg("inertia") = 0.027232, py::arg("hip_spacing") = 0.4344,
           py::arg("gravity") = 9.8, py::arg("start_x") = 0.0, py::arg("leg") = FiveBarLeg(),
           py::arg("terrain") = Terrain())
      .def_property_readonly("leg", &Minitaur::leg)
      .def_property_readonly("terrain", &Minitaur::terrain)
      .def(
          "torso_state",
          [](const Minitaur& mi, const Vec& z, const Vec& toe, double hip_spacing) {
            require_vector("z", z, 6);
            require_vector("toe", toe, 2);
            return finite_result(Vec(mi.torso_state(z, Eigen::Vector2d(toe[0], toe[1]), hip_spacing)), "z, toe, hip_spacing",
                                 "the torso state");
          },
          py::arg("z"), py::arg("toe"), py::arg("hip_spacing"),
          "Torso state (x, y, theta, xd, yd, thetad) of z with the posterior toe at toe.")
      .def(
          "section_state",
          [](const Minitaur& mi, const Vec& x, const Vec& toe, double hip_spacing) {
            require_vector("x", x, 6);
            require_vector("toe", toe, 2);
            return finite_result(Vec(mi.section_state(x, Eigen::Vector2d(toe[0], toe[1]), hip_spacing)), "x, toe, hip_spacing",
                                 "the section state");
          },
          py::arg("x"), py::arg("toe"), py::arg("hip_spacing"),
          "Thesis coordinates z of the torso state x with the posterior toe at toe.")
      .def(
          "leg_load",
          [](const Minitaur& mi, const std::string& leg, const Vec& x, const Vec& p, bool thrust) {
            require_vector("x", x, 6);
            require_vector("p", p, Minitaur::kNumP);
            const LegLoad r = mi.leg_load(parse_leg(leg), x, p, thrust);
            Vec all(10);
            all << r.q1, r.q2, r.dq1, r.dq2, r.tau1, r.tau2, r.grf_x, r.grf_y, r.length, r.angle;
            finite_result(all, "x, p", "the leg load");
            py::dict d;
            d["q1"] = r.q1;
            d["q2"] = r.q2;
            d["dq1"] = r.dq1;
            d["dq2"] = r.dq2;
            d["tau1"] = r.tau1;
            d["tau2"] = r.tau2;
            d["grf_x"] = r.grf_x;
            d["grf_y"] = r.grf_y;
            d["length"] = r.length;
            d["angle"] = r.angle;
            return d;
          },
          py::arg("leg"), py::arg("x"), py::arg("p"), py::arg("thrust") = false,
          "Motor angles/speeds/torques (tau = J^T F, (2.2)) and the ground reaction force of a "
          "stance leg at (x, p).")
      .def_static(
          "leg_angle",
          [](const std::string& leg, const Vec& x, const Vec& p) {
            require_vector("x", x, 6);
            require_vector("p", p, Minitaur::kNumP);
            Vec gx(6), gp(Minitaur::kNumP);
            return finite_result(Minitaur::leg_angle(parse_leg(leg), x, p, gx, gp), "x, p", "the leg angle");
          },
          py::arg("leg"), py::arg("x"), py::arg("p"),
          "Angle of the toe-to-hip vector of a leg whose toe is at p's toe slots, rad.")
      // Pickling: the parameter struct as floats (parameter_names order), the leg and the terrain.
      .def(py::pickle(
          [](const Minitaur& mi) { return py::make_tuple(parameters_state(mi.parameters()), mi.leg(), mi.terrain()); },
          [](const py::tuple& t) {
            const Vec v = pickle_parameters(t, 3, 5, "Minitaur");
            const FiveBarLeg leg = pickle_item<FiveBarLeg>(t, 1, "a FiveBarLeg", "Minitaur");
            const Terrain terrain = pickle_item<Terrain>(t, 2, "a Terrain", "Minitaur");
            return rebuild_from_state("Minitaur", [&] {
              return std::make_shared<Minitaur>(MinitaurParameters::from_vector(v), leg, terrain);
            });
          }));

  py::class_<VirtualPivot, StridePolicy, std::shared_ptr<VirtualPivot>>(
      m, "VirtualPivot",
      "Virtual pivot point policy (seed 002, (3.11)-(3.13), (4.7)-(4.8)); theta = k_p, k_a, d_p, "
      "d_a, l_p, theta_td_p [, l_a, theta_td_a when not symmetric] [, p_p, p_a with thrust].")
      .def(py::init([](std::shared_ptr<const Minitaur> model, const Vec& values, bool symmetric,
                       bool thrust) {
             return std::make_shared<VirtualPivot>(*model, values, symmetric, thrust);
           }),
           py::arg("model"), py::arg("values"), py::arg("symmetric") = true,
           py::arg("thrust") = false, py::keep_alive<1, 2>())
      .def_property_readonly("symmetric", &VirtualPivot::symmetric)
      .def_property_readonly("thrust", &VirtualPivot::thrust);
}

}  // namespace stridemap::bindings
