"""C++ generation, continued: a section's lift and projection (with their Jacobians), the
energy and its gradient, and the check of the physical parameters."""
import sympy as sp

from ._cxx import _block, _jac_block, _vec

__all__ = []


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
