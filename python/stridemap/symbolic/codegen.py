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

from ._cxx import _block, _doc, _jac_block, _Model, _status, _vec

__all__ = ["generate"]


def _field_phase(m, ph, idx):
    cls = f"Phase{idx}"
    f = [m.e(e) for e in ph["field"]]
    nq = 0
    for k in range(m.nx // 2, 0, -1):
        if all(f[i] == m.x[k + i] for i in range(k)):
            nq = k
            break
    body = _block([(f"f[{i}]", fi) for i, fi in enumerate(f)])
    jac = _block(_jac_block(None, "fx", f, m.x, True) + _jac_block(None, "fp", f, m.p, True))
    eqs = "\n".join(f"///   d{s.name}/dt = {e}" for s, e in zip(m.sx, ph["field"]))
    return f"""
/// Phase '{ph['name']}':
{eqs}
class {cls} final : public Phase {{
 public:
  explicit {cls}(std::vector<int> guards) : Phase("{ph['name']}", std::move(guards), StrideStatus::{_status(ph['timeout'])}) {{
    set_field_kernel(&kernel);
  }}
  static void field(const double* x, const double* p, double* f) {{
    (void)x, (void)p;
{body}
  }}
  static void kernel(const Phase&, const double* x, const double* p, double* f) {{ field(x, p, f); }}
  void vector_field(const CRef& x, const CRef& p, VRef f) const override {{ field(x.data(), p.data(), f.data()); }}
  void jacobians(const CRef& x, const CRef& p, MRef fx, MRef fp) const override {{
    (void)x, (void)p;
    set_zero(fx);
    set_zero(fp);
{jac}
  }}
  int kinematic_rows() const override {{ return {nq}; }}
}};
"""


def _mechanical_phase(m, ph, idx):
    cls = f"Phase{idx}"
    nq = len(ph["q"])
    iq = [m.state_index[n] for n in ph["q"]]
    iv = [m.state_index[n] for n in ph["qd"]]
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
  static void field(const double* x, const double* p, double* f) {{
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
  int kinematic_rows() const override {{ return {kr}; }}
}};
"""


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
    resets = "\n".join(f"///   {k}+ = {e}" for k, e in g["reset"].items())
    return f"""
/// {'Failure' if g['status'] else 'Guard'} '{g['name']}' (watched in {', '.join(g['phases'])}): h = {g['expr']}
{resets}
class {cls} final : public Guard {{
 public:
  {cls}() : Guard("{g['name']}", CrossingDirection::{direction}, StrideStatus::{status}) {{}}
  double value(const CRef& xr, const CRef& pr) const override {{
    const double* x = xr.data();
    const double* p = pr.data();
    (void)x, (void)p;
    double h;
{_block([("h", h)])}
    return h;
  }}
  void gradient(const CRef& xr, const CRef& pr, VRef hx, VRef hp) const override {{
    const double* x = xr.data();
    const double* p = pr.data();
    (void)x, (void)p;
    hx.setZero();
    hp.setZero();
{grad}
  }}
  void value_and_rate(const CRef& xr, const CRef& pr, const CRef& fr, double& h, double& hdot, VRef,
                      VRef) const override {{
    const double* x = xr.data();
    const double* p = pr.data();
    const double* f = fr.data();
    (void)x, (void)p, (void)f;
{_block([("h", h), ("hdot", rate)])}
  }}
  int target_phase(int from) const override {{
    switch (from) {{
{chr(10).join(cases)}
      default: return -1;
    }}
  }}
  bool is_marker() const override {{ return {'true' if marker else 'false'}; }}{reset}
}};
"""


def _section(m, s, idx):
    b = m.b
    cls = f"Section{idx}"
    g = next(x for x in b._guards if x["name"] == s["after"])
    ends = [m.phases.index(ph) for ph in g["phases"]]
    start = m.phases.index(b.target(g, g["phases"][0]))
    nz = len(s["coordinates"])
    z = _vec("z", nz)
    zmap = {sp.Symbol(cn, real=True): z[k] for k, (cn, _) in enumerate(s["coordinates"])}
    x0 = [m.e(s["lift"][sx.name], zmap) for sx in m.sx]
    p0 = list(m.p)
    for k, e in s["lift"].items():
        if k in m.p_index:
            p0[m.p_index[k]] = m.e(e, zmap)
    xp, pp = m.reset_full(g)
    after = dict(zip(m.x, xp)) | dict(zip(m.p, pp))
    zc = [m.e(e).xreplace(after) for _, e in s["coordinates"]]
    changed_p = [j for j in range(m.np) if p0[j] != m.p[j]]
    lift = _block([(f"x0[{i}]", e) for i, e in enumerate(x0)] + [(f"p0[{j}]", p0[j]) for j in changed_p])
    lj = (_jac_block(None, "xz", x0, z, True) + _jac_block(None, "xp", x0, m.p, True) +
          [(f"pz({j}, {k})", d) for j in changed_p for k, zk in enumerate(z) if (d := sp.diff(p0[j], zk)) != 0] +
          [(f"pp({j}, {c})", d) for j in changed_p for c, pc in enumerate(m.p) if (d := sp.diff(p0[j], pc)) != 0])
    pp_rows = "\n".join(f"    pp({j}, {j}) = 0.0;" for j in changed_p)
    checks = []
    for k, d in enumerate(s["domain"]):
        checks.append(f"""    {{
      double v;
{_block([("v", m.e(d, zmap))], "      ")}
      if (!(v > 0.0))
        StrideError::raise(StrideStatus::kInvalidState, "section '{s['name']}': z is outside the domain "
                           "({str(d).replace(chr(34), "'")} > 0)", "{m.phases[start]}", 0.0, Vec(zr));
    }}""")
    accepts = ""
    if s["when"] is not None:
        accepts = f"""
  bool accepts(const CRef& xr, const CRef& pr) const override {{
    const double* x = xr.data();
    const double* p = pr.data();
    (void)x, (void)p;
    double w;
{_block([("w", m.e(s['when']))])}
    return w > 0.0;
  }}"""
    names = ", ".join(f'"{cn}"' for cn, _ in s["coordinates"])
    coords = ", ".join(f"{cn} = {e}" for cn, e in s["coordinates"])
    return f"""
/// Section '{s['name']}': just after guard '{s['after']}', z = ({coords}); lift:
{chr(10).join(f'///   {k} = {e}' for k, e in s['lift'].items())}
class {cls} final : public Section {{
 public:
  {cls}() : Section("{s['name']}", {{{names}}}, {start}, {m.guards.index(s['after'])}, {{{', '.join(map(str, ends))}}}) {{}}{accepts}
  void lift(const CRef& zr, const CRef& pr, VRef x0, VRef p0) const override {{
    const double* z = zr.data();
    const double* p = pr.data();
    (void)z, (void)p;
{chr(10).join(checks)}
    p0 = pr;
{lift}
    if (!x0.allFinite() || !p0.allFinite())
      StrideError::raise(StrideStatus::kInvalidState, "section '{s['name']}': the lift of z is not finite",
                         "{m.phases[start]}", 0.0, Vec(zr));
  }}
  void lift_jacobian(const CRef& zr, const CRef& pr, MRef xz, MRef xp, MRef pz, MRef pp) const override {{
    const double* z = zr.data();
    const double* p = pr.data();
    (void)z, (void)p;
    set_zero(xz);
    set_zero(xp);
    set_zero(pz);
    pp.setIdentity();
{pp_rows}
{_block(lj)}
  }}
  // The stride ends before the reset of '{s['after']}': z = coordinates(reset(x, p)).
  void project(const CRef& xr, const CRef& pr, VRef zo) const override {{
    const double* x = xr.data();
    const double* p = pr.data();
    (void)x, (void)p;
{_block([(f"zo[{k}]", e) for k, e in enumerate(zc)])}
  }}
  void project_jacobian(const CRef& xr, const CRef& pr, MRef zx, MRef zp) const override {{
    const double* x = xr.data();
    const double* p = pr.data();
    (void)x, (void)p;
    set_zero(zx);
    set_zero(zp);
{_block(_jac_block(None, "zx", zc, m.x, True) + _jac_block(None, "zp", zc, m.p, True))}
  }}
}};
"""


def _energy(m):
    b = m.b
    if b._energy is None:
        return "", ""
    per = b._energy if isinstance(b._energy, dict) else {ph: b._energy for ph in m.phases}
    val, grad = [], []
    for ph, e in per.items():
        E = m.e(e)
        val.append(f"""      case {m.phases.index(ph)}: {{
        double e;
{_block([("e", E)], "        ")}
        return e;
      }}""")
        grad.append(f"""      case {m.phases.index(ph)}: {{
{_block([(f"ex[{i}]", d) for i, v in enumerate(m.x) if (d := sp.diff(E, v)) != 0] +
        [(f"ep[{j}]", d) for j, v in enumerate(m.p) if (d := sp.diff(E, v)) != 0], "        ")}
        return;
      }}""")
    decl = """  double energy(int phase, const CRef& x, const CRef& p) const override;
  void energy_gradient(int phase, const CRef& x, const CRef& p, VRef ex, VRef ep) const override;
"""
    nan = "std::numeric_limits<double>::quiet_NaN()"
    defn = f"""
double {b.name}::energy(int phase, const CRef& xr, const CRef& pr) const {{
  const double* x = xr.data();
  const double* p = pr.data();
  (void)x, (void)p;
  switch (phase) {{
{chr(10).join(val)}
    default: return {nan};
  }}
}}

void {b.name}::energy_gradient(int phase, const CRef& xr, const CRef& pr, VRef ex, VRef ep) const {{
  const double* x = xr.data();
  const double* p = pr.data();
  (void)x, (void)p;
  ex.setZero();
  ep.setZero();
  switch (phase) {{
{chr(10).join(grad)}
    default:
      ex.setConstant({nan});
      ep.setConstant({nan});
  }}
}}
"""
    return decl, defn


def _check_parameters(m):
    lines = []
    for j, (s, v, u, rng) in enumerate(m.b._params):
        cond, why = "std::isfinite(v[%d])" % j, "must be finite"
        if rng == "positive":
            cond += f" && v[{j}] > 0.0"
            why = "must be finite and > 0"
        elif rng == "nonnegative":
            cond += f" && v[{j}] >= 0.0"
            why = "must be finite and >= 0"
        elif rng is not None:
            lo, hi = rng
            if lo is not None:
                cond += f" && v[{j}] > {lo!r}"
            if hi is not None:
                cond += f" && v[{j}] < {hi!r}"
            why = f"must be finite and in ({'-inf' if lo is None else lo!r}, {'inf' if hi is None else hi!r})"
        lines.append(f'  if (!({cond})) throw InvalidArgument("{s.name}", "{why}, got " + format_value(v[{j}]));')
    return "\n".join(lines)


def generate(builder, namespace, factory):
    """The generated sources ``{file name: text}`` of a checked builder."""
    b = builder
    m = _Model(b)
    name = b.name
    pieces = []
    for i, ph in enumerate(b._phases):
        pieces.append(_field_phase(m, ph, i) if ph["kind"] == "field" else _mechanical_phase(m, ph, i))
    for i, g in enumerate(b._guards):
        pieces.append(_guard(m, g, i))
    for i, s in enumerate(b._sections):
        pieces.append(_section(m, s, i))
    edecl, edef = _energy(m)
    states = "\n".join(f"///  - x[{i}] {s.name} ({u or 'no unit'})" for i, (s, u) in enumerate(b._states))
    params = "\n".join(f"///  - p[{j}] {s.name} = {v!r} {u}" + (f", range {r}" if r else "")
                       for j, (s, v, u, r) in enumerate(b._params))
    slots = "\n".join(f"///  - p[{m.nphys + k}] {s.name} (internal, default {v!r})"
                      for k, (s, v) in enumerate(b._internal))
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
#include <string>
#include <vector>

#include <Eigen/Cholesky>

#include "stridemap/core/errors.hpp"

namespace {namespace} {{

namespace {{
{''.join(pieces)}
}}  // namespace

{name}::{name}({args}) {{
  set_states({{{names(s.name for s, _ in b._states)}}});
  set_parameters({{{names(s.name for s, *_ in b._params)}}}, values, {{{names(u for _, _, u, _ in b._params)}}});
  Vec d({m.nint});
{'  d << ' + ', '.join(repr(v) for _, v in b._internal) + ';' if m.nint else ''}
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
    return {f"{name}.hpp": hpp, f"{name}.cpp": cpp + factory, "generated_model.hpp": support_header("generated_model.hpp")}


def support_header(name):
    """The text of one of the package's C++ files (generated_model.hpp, probe.hpp, host.cpp)."""
    return (Path(__file__).resolve().parent / name).read_text()
