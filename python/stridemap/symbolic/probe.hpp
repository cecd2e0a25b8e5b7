#pragma once
/// @file
/// The derivative probes of stridemap.symbolic.check_derivatives: the Jacobians a model
/// gives the core (phases, guards, resets, energy, sections' lifts and projections),
/// for any HybridSystem, bound into every generated module (and into a probe-only
/// module for the other models).
#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <vector>

#include "stridemap/hybrid/hybrid_system.hpp"
#include "stridemap/hybrid/section.hpp"

namespace stridemap::symbolic_probe {

namespace py = pybind11;

inline void check(const HybridSystem& s, int phase_or_guard, int n, const Vec& x, const Vec& p) {
  if (phase_or_guard < 0 || phase_or_guard >= n) throw InvalidArgument("index", "out of range");
  if (x.size() != s.num_states()) throw InvalidArgument("x", "wrong size");
  if (p.size() != s.num_p()) throw InvalidArgument("p", "wrong size");
}

inline void bind(py::module_& m) {
  m.def("_probe_phase_guards", [](const HybridSystem& s, int ph) {
    if (ph < 0 || ph >= s.num_phases()) throw InvalidArgument("phase", "out of range");
    return s.phase(ph).guards();
  });
  m.def("_probe_jacobians", [](const HybridSystem& s, int ph, const Vec& x, const Vec& p) {
    check(s, ph, s.num_phases(), x, p);
    Mat fx(s.num_states(), s.num_states()), fp(s.num_states(), s.num_p());
    s.phase(ph).jacobians(x, p, fx, fp);
    return py::make_tuple(fx, fp);
  });
  m.def("_probe_kernel", [](const HybridSystem& s, int ph, const Vec& x, const Vec& p) -> py::object {
    check(s, ph, s.num_phases(), x, p);
    const auto k = s.phase(ph).field_kernel();
    if (!k) return py::none();
    Vec f(s.num_states());
    k(s.phase(ph), x.data(), p.data(), f.data());
    return py::cast(f);
  });
  m.def("_probe_flow", [](const HybridSystem& s, int ph, double t, const Vec& x0, const Vec& p) -> py::object {
    check(s, ph, s.num_phases(), x0, p);
    const Phase& phase = s.phase(ph);
    if (!phase.has_closed_form()) return py::none();
    Vec x(s.num_states());
    Mat dx0(s.num_states(), s.num_states()), dp(s.num_states(), s.num_p());
    phase.flow(t, x0, p, x);
    phase.flow_jacobians(t, x0, p, dx0, dp);
    return py::make_tuple(x, dx0, dp);
  });
  m.def("_probe_curvature_bound", [](const HybridSystem& s, int ph, int g, const Vec& x0, const Vec& p,
                                     double t_max) {
    check(s, ph, s.num_phases(), x0, p);
    if (g < 0 || g >= s.num_guards()) throw InvalidArgument("guard", "out of range");
    return s.phase(ph).guard_curvature_bound(s.guard(g), x0, p, t_max);
  });
  m.def("_probe_gradient", [](const HybridSystem& s, int g, const Vec& x, const Vec& p) {
    check(s, g, s.num_guards(), x, p);
    Vec hx(s.num_states()), hp(s.num_p());
    s.guard(g).gradient(x, p, hx, hp);
    return py::make_tuple(hx, hp);
  });
  m.def("_probe_rate", [](const HybridSystem& s, int g, const Vec& x, const Vec& p, const Vec& f) {
    check(s, g, s.num_guards(), x, p);
    Vec hx(s.num_states()), hp(s.num_p());
    double h = 0.0, hdot = 0.0;
    s.guard(g).value_and_rate(x, p, f, h, hdot, hx, hp);
    return py::make_tuple(h, hdot);
  });
  m.def("_probe_reset", [](const HybridSystem& s, int g, const Vec& x, const Vec& p) {
    check(s, g, s.num_guards(), x, p);
    Vec xp(s.num_states()), pp(s.num_p());
    s.guard(g).reset(x, p, xp, pp);
    return py::make_tuple(xp, pp);
  });
  m.def("_probe_reset_jacobian", [](const HybridSystem& s, int g, const Vec& x, const Vec& p) {
    check(s, g, s.num_guards(), x, p);
    Mat D(s.num_states() + s.num_p(), s.num_states() + s.num_p());
    s.guard(g).reset_jacobian(x, p, D);
    return D;
  });
  m.def("_probe_target", [](const HybridSystem& s, int g, int from) { return s.guard(g).target_phase(from); });
  m.def("_probe_energy_gradient", [](const HybridSystem& s, int ph, const Vec& x, const Vec& p) {
    check(s, ph, s.num_phases(), x, p);
    Vec ex(s.num_states()), ep(s.num_p());
    s.energy_gradient(ph, x, p, ex, ep);
    return py::make_tuple(ex, ep);
  });
  m.def("_probe_section", [](const Section& c) {
    return py::make_tuple(c.start_phase(), c.end_guard(), c.end_phases());
  });
  m.def("_probe_lift", [](const HybridSystem& s, const Section& c, const Vec& z, const Vec& p) {
    Vec x0(s.num_states()), p0(s.num_p());
    c.lift(z, p, x0, p0);
    return py::make_tuple(x0, p0);
  });
  m.def("_probe_lift_jacobian", [](const HybridSystem& s, const Section& c, const Vec& z, const Vec& p) {
    const int nx = s.num_states(), np = s.num_p(), nz = c.dim();
    Mat xz(nx, nz), xp(nx, np), pz(np, nz), pp(np, np);
    c.lift_jacobian(z, p, xz, xp, pz, pp);
    return py::make_tuple(xz, xp, pz, pp);
  });
  m.def("_probe_project", [](const Section& c, const Vec& x, const Vec& p) {
    Vec z(c.dim());
    c.project(x, p, z);
    return z;
  });
  m.def("_probe_project_jacobian", [](const HybridSystem& s, const Section& c, const Vec& x, const Vec& p) {
    Mat zx(c.dim(), s.num_states()), zp(c.dim(), s.num_p());
    c.project_jacobian(x, p, zx, zp);
    return py::make_tuple(zx, zp);
  });
}

}  // namespace stridemap::symbolic_probe
