"""C++ generation: a ``HybridSystem`` subclass with its Phase, Guard and Section classes,
laid out as the hand-written test hopper (``<name>.hpp``, ``<name>.cpp``), compiled to a
plain shared library whose C factory the package's one pybind11 module (``host.cpp``,
compiled once per toolchain) calls: a model's build compiles no pybind11 code.

Every derivative is ``sympy.diff`` of the declared expressions; each function's outputs
share their common subexpressions (``sympy.cse``). In the generated code the state is
``x[i]``, the parameter vector (physical, then internal) ``p[j]``, a section state
``z[k]``, a vector field value ``f[i]`` and a mechanical phase's accelerations ``a[i]``.
"""
from pathlib import Path

import sympy as sp

from ._cxx import _block, _c, _doc, _jac_block, _Model, _status, _vec
from ._sections import _check_parameters, _energy, _section

__all__ = ["generate"]


class _NotEnclosed(Exception):
    """An expression outside what the interval printer encloses."""


def _interval(e, tau):
    """C++ of an interval enclosure (interval.hpp) of ``e`` over tau in T = [0, t_max]:
    the tau-free parts as points, sums, products, positive integer powers, sin and cos of
    intervals (finite on any finite horizon: exp of time would overflow over a long
    max_phase_time); raises _NotEnclosed otherwise."""
    if not e.has(tau):
        return f"Iv({_c(e)})"
    if e == tau:
        return "T"
    if e.is_Add or e.is_Mul:
        op = " + " if e.is_Add else " * "
        return "(" + op.join(_interval(a, tau) for a in e.args) + ")"
    if e.is_Pow and e.exp.is_Integer and int(e.exp) >= 1:
        return f"ipow({_interval(e.base, tau)}, {int(e.exp)})"
    for fn, name in ((sp.sin, "isin"), (sp.cos, "icos")):
        if isinstance(e, fn):
            return f"{name}({_interval(e.args[0], tau)})"
    raise _NotEnclosed(e)


def _closed_form(m, ph, f, nq):
    """The closed-form flow of a field phase of constant accelerations, or None.

    A field (qdot, a) with the positions q = x[:nq] first, their rates x[nq:] next and
    accelerations a free of the state (a ballistic flight: a = (0, -g, 0)) flows as
    q(t) = q0 + qdot0 t + a t^2 / 2, qdot(t) = qdot0 + a t. The guard search of a
    closed-form phase needs a bound of |h''| along the flow over [0, t_max] for each guard
    it watches: h''(tau) is differentiated symbolically along the flow and enclosed by
    interval arithmetic over tau in [0, t_max] (interval.hpp). A guard outside what the
    enclosure handles (a quotient, root, exponential or non-smooth function of time) keeps
    the phase integrated numerically. Returns (the flow's and flow Jacobians' C++, the bound's C++)."""
    if nq == 0 or 2 * nq != m.nx:
        return None
    a = f[nq:]
    if any(ai.has(*m.x) for ai in a):
        return None
    tau = sp.Symbol("tau_", real=True)
    along = {m.x[i]: m.x[i] + m.x[nq + i] * tau + a[i] * tau ** 2 / 2 for i in range(nq)}
    along |= {m.x[nq + i]: m.x[nq + i] + a[i] * tau for i in range(nq)}
    cases = []
    for gi, g in enumerate(m.b._guards):
        if ph["name"] not in g["phases"]:
            continue
        h2 = sp.diff(m.e(g["expr"]).xreplace(along), tau, 2)
        try:
            enclosure = _interval(h2, tau)
        except _NotEnclosed:
            return None
        cases.append(f"""    if (typeid(g) == typeid(Guard{gi})) {{
      // h'' = {h2}
      M = interval_bound({enclosure});
    }} else""")
    flow = "\n".join(f"    x[{i}] = x0[{i}] + t * x0[{nq + i}] + (0.5 * t * t) * a{i};\n"
                     f"    x[{nq + i}] = x0[{nq + i}] + t * a{i};" for i in range(nq))
    acc = _block([(f"const double a{i}", ai) for i, ai in enumerate(a)])
    da = [(r, c, d) for r, ai in enumerate(a) for c, pc in enumerate(m.p) if (d := sp.diff(ai, pc)) != 0]
    dp = "\n".join(f"    dp({r}, {c}) = (0.5 * t * t) * da_{r}_{c};\n    dp({nq + r}, {c}) = t * da_{r}_{c};"
                    for r, c, _ in da)
    da_block = _block([(f"const double da_{r}_{c}", d) for r, c, d in da])
    code = f"""
  bool has_closed_form() const override {{ return true; }}
  void flow(double t, const CRef& x0r, const CRef& pr, VRef xr) const override {{
    const double* x0 = x0r.data();
    const double* p = pr.data();
    double* x = xr.data();
    (void)p;
{acc}
{flow}
  }}
  void flow_jacobians(double t, const CRef&, const CRef& pr, MRef dx0, MRef dp) const override {{
    const double* p = pr.data();
    (void)p;
    dx0.setIdentity();
    dx0.topRightCorner({nq}, {nq}).diagonal().setConstant(t);
    dp.setZero();
{da_block}
{dp}
  }}
  /// A bound of |h''| along the flow over [0, t_max], for each guard of the phase.
  double guard_curvature_bound(const Guard& g, const CRef& xr, const CRef& pr, double t_max) const override {{
    const double* x = xr.data();
    const double* p = pr.data();
    (void)x, (void)p;
    const Iv T(0.0, t_max);
    double M;
{chr(10).join(cases)} {{
      throw std::logic_error("phase '{ph['name']}' does not watch guard '" + g.name() + "'");
    }}
    if (!std::isfinite(M))
      throw stridemap::StrideError(stridemap::StrideStatus::kIntegratorFailure,
                                   "the curvature bound of guard '" + g.name() + "' along the closed-form flow is not finite",
                                   "{ph['name']}", 0.0, stridemap::Vec(xr));
    return M;
  }}"""
    return code


def _positions_only(m, nq, exprs, rates):
    """Phase::forces_depend_on_positions_only() where ``exprs`` (the accelerations) are free of the rates."""
    free = nq > 0 and 2 * nq == m.nx and all(sp.diff(e, r) == 0 for e in exprs for r in rates)
    return "\n  bool forces_depend_on_positions_only() const override { return true; }" if free else ""


def _field_phase(m, ph, idx):
    cls = f"Phase{idx}"
    f = [m.e(e) for e in ph["field"]]
    nq = 0
    for k in range(m.nx // 2, 0, -1):
        if all(f[i] == m.x[k + i] for i in range(k)):
            nq = k
            break
    closed = _closed_form(m, ph, f, nq) or ""
    closed += _positions_only(m, nq, f[nq:], m.x[nq:])
    body = _block([(f"f[{i}]", fi) for i, fi in enumerate(f)])
    fx, fp = _jac_block(None, "fx", f, m.x, True), _jac_block(None, "fp", f, m.p, True)
    jac = _block(fx + fp)
    # the columns of df/dp the variational equations ask for (those of the varying parameters)
    cols = _block(fx + [(f"if (want[{lhs.split(', ')[1][:-1]}]) {lhs}", e) for lhs, e in fp])
    eqs = "\n".join(f"///   d{s.name}/dt = {e}" for s, e in zip(m.sx, ph["field"]))
    return f"""
/// Phase '{ph['name']}':
{eqs}
class {cls} final : public Phase {{
 public:
  explicit {cls}(std::vector<int> guards) : Phase("{ph['name']}", std::move(guards), StrideStatus::{_status(ph['timeout'])}) {{
    set_field_kernel(&kernel);
  }}
  STRIDEMAP_MULTIVERSION static void field(const double* x, const double* p, double* f) {{
    (void)x, (void)p;
{body}
  }}
  static void kernel(const Phase&, const double* x, const double* p, double* f) {{ field(x, p, f); }}
  void vector_field(const CRef& x, const CRef& p, VRef f) const override {{ field(x.data(), p.data(), f.data()); }}
  STRIDEMAP_MULTIVERSION static void all_jacobians(const CRef& x, const CRef& p, MRef fx, MRef fp) {{
    (void)x, (void)p;
    set_zero(fx);
    set_zero(fp);
{jac}
  }}
  void jacobians(const CRef& x, const CRef& p, MRef fx, MRef fp) const override {{ all_jacobians(x, p, fx, fp); }}
  STRIDEMAP_MULTIVERSION static void column_jacobians(const CRef& x, const CRef& p, const std::vector<int>& columns,
                                                      MRef fx, MRef fp) {{
    (void)x, (void)p;
    bool want[{max(m.np, 1)}] = {{}};
    for (int c : columns) {{
      want[c] = true;
      fp.col(c).setZero();
    }}
    set_zero(fx);
{cols}
  }}
  void jacobians_for_columns(const CRef& x, const CRef& p, const std::vector<int>& columns, MRef fx,
                             MRef fp) const override {{
    column_jacobians(x, p, columns, fx, fp);
  }}
  int kinematic_rows() const override {{ return {nq}; }}{closed}
}};
"""


def _mechanical_phase(m, ph, idx):
    cls = f"Phase{idx}"
    nq = len(ph["q"])
    iq, iv = [m.state_index[n] for n in ph["q"]], [m.state_index[n] for n in ph["qd"]]
    Mx = [m.e(e) for e in ph["M"]]
    F = [m.e(e) for e in ph["forces"]]
    a = _vec("a", nq)
    R = [F[i] - sum(Mx[i * nq + j] * a[j] for j in range(nq)) for i in range(nq)]
    mf = _block([(f"M({i}, {j})", Mx[i * nq + j]) for i in range(nq) for j in range(nq)] +
                [(f"F({i})", F[i]) for i in range(nq)])
    rx = _block(_jac_block(None, "Rx", R, m.x, True) + _jac_block(None, "Rp", R, m.p, True))
    kin = "\n".join(f"    f[{iq[i]}] = x[{iv[i]}];" for i in range(nq))
    kinx = "\n".join(f"    fx({iq[i]}, {iv[i]}) = 1.0;" for i in range(nq))
    acc = "\n".join(f"    f[{iv[i]}] = a[{i}];" for i in range(nq))
    accx = "\n".join(f"    fx.row({iv[i]}) = X.row({i}).head({m.nx});\n    fp.row({iv[i]}) = X.row({i}).tail({m.np});"
                     for i in range(nq))
    kr = nq if iq == list(range(nq)) and iv == list(range(nq, 2 * nq)) else 0
    positions_only = _positions_only(m, kr, F + Mx, [m.x[v] for v in iv])
    return f"""
/// Phase '{ph['name']}' (mechanical): M(q) qdd = forces, q = ({', '.join(ph['q'])}), qd = ({', '.join(ph['qd'])}):
{_doc('M = ' + str(sp.Matrix(nq, nq, ph['M']).tolist()))}
{_doc('forces = ' + str(ph['forces']))}
class {cls} final : public Phase {{
 public:
  using MatQ = Eigen::Matrix<double, {nq}, {nq}>;
  using VecQ = Eigen::Matrix<double, {nq}, 1>;
  explicit {cls}(std::vector<int> guards) : Phase("{ph['name']}", std::move(guards), StrideStatus::{_status(ph['timeout'])}) {{
    set_field_kernel(&kernel);
  }}
  static void system(const double* x, const double* p, MatQ& M, VecQ& F) {{
    (void)x, (void)p;
{mf}
  }}
  STRIDEMAP_MULTIVERSION static void field(const double* x, const double* p, double* f) {{
    MatQ M;
    VecQ F;
    system(x, p, M, F);
    const VecQ a = M.ldlt().solve(F);
{kin}
{acc}
  }}
  static void kernel(const Phase&, const double* x, const double* p, double* f) {{ field(x, p, f); }}
  void vector_field(const CRef& x, const CRef& p, VRef f) const override {{ field(x.data(), p.data(), f.data()); }}
  void jacobians(const CRef& xr, const CRef& pr, MRef fx, MRef fp) const override {{
    const double* x = xr.data();
    const double* p = pr.data();
    MatQ M;
    VecQ F;
    system(x, p, M, F);
    const Eigen::LDLT<MatQ> ldlt(M);
    const VecQ a = ldlt.solve(F);
    // R(x, p, a) = forces - M a = 0: da/d(x, p) = M^-1 dR/d(x, p) at fixed a.
    Eigen::Matrix<double, {nq}, {m.nx + m.np}> Rxp = Eigen::Matrix<double, {nq}, {m.nx + m.np}>::Zero();
    auto Rx = Rxp.leftCols({m.nx});
    auto Rp = Rxp.rightCols({m.np});
    (void)Rx, (void)Rp;
{rx}
    const Eigen::Matrix<double, {nq}, {m.nx + m.np}> X = ldlt.solve(Rxp);
    set_zero(fx);
    set_zero(fp);
{kinx}
{accx}
  }}
  int kinematic_rows() const override {{ return {kr}; }}{positions_only}
}};
"""


def _trig_form(m, h, rate):
    """The trigonometric form of a guard whose value and rate take sin and cos of one state
    angle x[k] only (a pitch; parameters' too): trig_state() = k and value_and_rate_trig(), which the
    simulator calls with one sincos of x[k] shared by the phase's guards (as the
    hand-written models' guards); "" for any other guard."""
    trig = h.atoms(sp.sin, sp.cos) | rate.atoms(sp.sin, sp.cos)
    args = {t.args[0] for t in trig if t.args[0].has(*m.x)}   # trigonometry of parameters stays inside
    if len(args) != 1 or (a := args.pop()) not in m.x:
        return ""
    sn, cs = sp.Symbol("sn_", real=True), sp.Symbol("cs_", real=True)
    swap = {sp.sin(a): sn, sp.cos(a): cs}
    body = _block([("h", h.xreplace(swap)), ("hdot", rate.xreplace(swap))])
    return f"""
  int trig_state() const override {{ return {m.x.index(a)}; }}
  STRIDEMAP_MULTIVERSION static void h_rate_trig(const double* x, const double* p, const double* f, double sn_,
                                                 double cs_, double& h, double& hdot) {{
    (void)x, (void)p, (void)f, (void)sn_, (void)cs_;
{body}
  }}
  void value_and_rate_trig(const CRef& xr, const CRef& pr, const CRef& fr, double sn_, double cs_, double& h,
                           double& hdot) const override {{
    h_rate_trig(xr.data(), pr.data(), fr.data(), sn_, cs_, h, hdot);
  }}"""


def _guard(m, g, idx):
    b = m.b
    cls = f"Guard{idx}"
    h = m.e(g["expr"])
    f = _vec("f", m.nx)
    rate = sum(sp.diff(h, xi) * fi for xi, fi in zip(m.x, f))
    direction = {-1: "kDecreasing", 0: "kEither", 1: "kIncreasing"}[g["direction"]]
    status = _status(g["status"]) if g["status"] else "kOk"
    grad = _block([(f"hx[{i}]", d) for i, xi in enumerate(m.x) if (d := sp.diff(h, xi)) != 0] +
                  [(f"hp[{j}]", d) for j, pj in enumerate(m.p) if (d := sp.diff(h, pj)) != 0])
    cases = []
    for ph in g["phases"]:
        t = b.target(g, ph)
        cases.append(f"      case {m.phases.index(ph)}: return {-1 if t is None else m.phases.index(t)};")
    marker = (not g["status"] and not g["reset"] and all(b.target(g, ph) == ph for ph in g["phases"]))
    reset = ""
    if g["reset"]:
        xp, pp = m.reset_full(g)
        changed = [(f"xp[{i}]", e) for i, e in enumerate(xp) if e != m.x[i]] + \
                  [(f"pp[{j}]", e) for j, e in enumerate(pp) if e != m.p[j]]
        tmp = [(f"const double r{k}", e) for k, (_, e) in enumerate(changed)]
        body = _block(tmp)
        assign = "\n".join(f"    {lhs} = r{k};" for k, (lhs, _) in enumerate(changed))
        rows = [(i, e) for i, e in enumerate(xp) if e != m.x[i]] + \
               [(m.nx + j, e) for j, e in enumerate(pp) if e != m.p[j]]
        jac = []
        for r, e in rows:
            for c, v in enumerate(m.x + m.p):
                d = sp.diff(e, v)
                if d != 0:
                    jac.append((f"D({r}, {c})", d))
        zero_rows = "\n".join(f"    D.row({r}).setZero();" for r, _ in rows)
        reset = f"""
  void reset(const CRef& xr, const CRef& pr, VRef xp, VRef pp) const override {{
    const double* x = xr.data();
    const double* p = pr.data();
    (void)x, (void)p;
{body}
    xp = xr;
    pp = pr;
{assign}
  }}
  void reset_jacobian(const CRef& xr, const CRef& pr, MRef D) const override {{
    const double* x = xr.data();
    const double* p = pr.data();
    (void)x, (void)p;
    D.setIdentity();
{zero_rows}
{_block(jac)}
  }}"""
    trig = _trig_form(m, h, rate)
    resets = "\n".join(f"///   {k}+ = {e}" for k, e in g["reset"].items())
    return f"""
/// {'Failure' if g['status'] else 'Guard'} '{g['name']}' (watched in {', '.join(g['phases'])}): h = {g['expr']}
{resets}
class {cls} final : public Guard {{
 public:
  {cls}() : Guard("{g['name']}", CrossingDirection::{direction}, StrideStatus::{status}) {{}}
  STRIDEMAP_MULTIVERSION static double h_value(const double* x, const double* p) {{
    (void)x, (void)p;
    double h;
{_block([("h", h)])}
    return h;
  }}
  double value(const CRef& xr, const CRef& pr) const override {{ return h_value(xr.data(), pr.data()); }}
  void gradient(const CRef& xr, const CRef& pr, VRef hx, VRef hp) const override {{
    const double* x = xr.data();
    const double* p = pr.data();
    (void)x, (void)p;
    hx.setZero();
    hp.setZero();
{grad}
  }}
  STRIDEMAP_MULTIVERSION static void h_rate(const double* x, const double* p, const double* f, double& h,
                                            double& hdot) {{
    (void)x, (void)p, (void)f;
{_block([("h", h), ("hdot", rate)])}
  }}
  void value_and_rate(const CRef& xr, const CRef& pr, const CRef& fr, double& h, double& hdot, VRef,
                      VRef) const override {{
    h_rate(xr.data(), pr.data(), fr.data(), h, hdot);
  }}{trig}
  int target_phase(int from) const override {{
    switch (from) {{
{chr(10).join(cases)}
      default: return -1;
    }}
  }}
  bool is_marker() const override {{ return {'true' if marker else 'false'}; }}{reset}
}};
"""


def generate(builder, namespace, factory):
    """The generated sources ``{file name: text}`` of a checked builder."""
    b = builder
    m = _Model(b)
    name = b.name
    pieces = []
    for i, g in enumerate(b._guards):     # first: a closed-form phase's bounds name them
        pieces.append(_guard(m, g, i))
    for i, ph in enumerate(b._phases):
        pieces.append(_field_phase(m, ph, i) if ph["kind"] == "field" else _mechanical_phase(m, ph, i))
    for i, s in enumerate(b._sections):
        pieces.append(_section(m, s, i))
    edecl, edef = _energy(m)
    states = "\n".join(f"///  - x[{i}] {s.name} ({u or 'no unit'})" for i, (s, u) in enumerate(b._states))
    params = "\n".join(f"///  - p[{j}] {s.name} = {v!r} {u}" + (f", range {r}" if r else "")
                       for j, (s, v, u, r) in enumerate(b._params))
    slots = "\n".join(f"///  - p[{m.nphys + k}] {s.name} (internal, default {v!r})"
                      for k, (s, v) in enumerate(b._internal))
    summary = []
    for ph in b._phases:
        if ph["kind"] == "field":
            summary.append(f"///  - phase {ph['name']}: " + "; ".join(f"d{q.name}/dt = {e}"
                                                                       for q, e in zip(m.sx, ph["field"])))
        else:
            summary.append(f"///  - phase {ph['name']}: M(q) qdd = forces, q = ({', '.join(ph['q'])})")
    for g in b._guards:
        what = f"failure ({g['status']})" if g["status"] else "guard"
        reset = "; reset " + ", ".join(f"{k}+ = {e}" for k, e in g["reset"].items()) if g["reset"] else ""
        summary.append(f"///  - {what} {g['name']} in {', '.join(g['phases'])}: h = {g['expr']} "
                       f"(fires {dict([(-1, 'decreasing'), (0, 'either way'), (1, 'increasing')])[g['direction']]})"
                       f"{reset}")
    for sec in b._sections:
        summary.append(f"///  - section {sec['name']} after {sec['after']}: z = ("
                       + ", ".join(cn for cn, _ in sec["coordinates"]) + ")")
    slots += "\n///\n/// Phases, guards and sections:\n" + "\n".join(summary) if summary else ""
    args = "const Vec& values"
    hpp = f"""#pragma once
/// @file
/// {name}: a stridemap model generated from its symbolic definition (stridemap.symbolic).
{_doc(b.doc) if b.doc else '///'}
///
/// State and parameters (SI units):
{states}
{params}
{slots}
#include <memory>
#include <string>

#include "generated_model.hpp"
#include "stridemap/hybrid/section.hpp"

namespace {namespace} {{

class {name} final : public symbolic::GeneratedModel {{
 public:
  /// The physical parameters, in the order above.
  explicit {name}({args});
  std::string name() const override {{ return "{name}"; }}
  void check_parameters(const CRef& parameters) const override;
{edecl}}};

}}  // namespace {namespace}
"""
    guard_lists = []
    for ph in m.phases:
        idx = [i for i, g in enumerate(b._guards) if ph in g["phases"]]
        guard_lists.append(idx)
    names = lambda xs: ", ".join(f'"{x}"' for x in xs)  # noqa: E731
    cpp = f"""#include "{name}.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <typeinfo>
#include <vector>

#include <Eigen/Cholesky>

#include "interval.hpp"
#include "stridemap/core/errors.hpp"
#include "stridemap/core/multiversion.hpp"
#include "stridemap/core/sincos.hpp"

namespace {namespace} {{

namespace {{
using stridemap::symbolic::Iv;
using stridemap::symbolic::icos;
using stridemap::symbolic::interval_bound;
using stridemap::symbolic::ipow;
using stridemap::symbolic::isin;
{''.join(pieces)}
}}  // namespace

{name}::{name}({args}) {{
  set_states({{{names(s.name for s, _ in b._states)}}});
  set_parameters({{{names(s.name for s, *_ in b._params)}}}, values, {{{names(u for _, _, u, _ in b._params)}}});
  Vec d({m.nint});{chr(10) + '  d << ' + ', '.join(repr(v) for _, v in b._internal) + ';' if m.nint else ''}
  set_internal({{{names(s.name for s, _ in b._internal)}}}, d);
  check_parameters(parameters());
{chr(10).join(f'  add_guard(std::make_unique<Guard{i}>());' for i in range(len(b._guards)))}
{chr(10).join(f'  add_phase(std::make_unique<Phase{i}>(std::vector<int>{{{", ".join(map(str, gl))}}}));' for i, gl in enumerate(guard_lists))}
{chr(10).join(f'  add_section(std::make_shared<Section{i}>());' for i in range(len(b._sections)))}
}}

void {name}::check_parameters(const CRef& v) const {{
  if (v.size() != {m.nphys}) throw InvalidArgument("parameters", "expected {m.nphys} values, got " + std::to_string(v.size()));
{_check_parameters(m)}
}}
{edef}
}}  // namespace {namespace}
"""
    factory = f"""
// The factory the host module (stridemap.symbolic's pybind11 module) calls through dlsym:
// a new model from its {m.nphys} parameter values.
extern "C" __attribute__((visibility("default"))) stridemap::symbolic::GeneratedModel* {factory}(
    const double* v, int n) {{
  if (n != {m.nphys}) throw stridemap::InvalidArgument("parameters", "expected {m.nphys} values, got " + std::to_string(n));
  (void)v;
  return new {namespace}::{name}(Eigen::Map<const stridemap::Vec>(v, n));
}}
"""
    return {f"{name}.hpp": hpp, f"{name}.cpp": cpp + factory, "generated_model.hpp": support_header("generated_model.hpp"),
            "interval.hpp": support_header("interval.hpp")}


def support_header(name):
    """The text of one of the package's C++ files (generated_model.hpp, interval.hpp, probe.hpp, host.cpp)."""
    return (Path(__file__).resolve().parent / name).read_text()
