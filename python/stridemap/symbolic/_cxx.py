"""The C++ printing of the generated code: SymPy expressions as C++17 (over the code
symbols ``x[i]``, ``p[j]``, ``z[k]``, ...), blocks of assignments with their common
subexpressions, and the model's pieces over those symbols."""
import sympy as sp
from sympy.printing.cxx import CXX17CodePrinter

__all__ = ["RESERVED", "STATUSES", "printable"]

#: C++ keywords and names of the generated code, which a model's class name must not be.
RESERVED = set("""alignas alignof and and_eq asm auto bitand bitor bool break case catch char char16_t char32_t
class compl const constexpr const_cast continue decltype default delete do double dynamic_cast else enum explicit
export extern false float for friend goto if inline int long mutable namespace new noexcept not not_eq nullptr
operator or or_eq private protected public register reinterpret_cast return short signed sizeof static
static_assert static_cast struct switch template this thread_local throw true try typedef typeid typename union
unsigned using virtual void volatile wchar_t while xor xor_eq HybridSystem Phase Guard Section Vec Mat CRef VRef
MRef GeneratedModel""".split())

#: The statuses a failure guard or a phase timeout may carry: name -> C++ enumerator.
STATUSES = {"fell": "kFell", "no_touchdown": "kNoTouchdown", "no_liftoff": "kNoLiftoff",
            "integrator_failure": "kIntegratorFailure", "invalid_state": "kInvalidState",
            "section_not_reached": "kSectionNotReached", "constraint_violated": "kConstraintViolated"}


class _Printer(CXX17CodePrinter):
    """C++17 with small integer powers as products, square roots as std::sqrt and
    integers as doubles (std::min(1.0, x), not std::min(1, x))."""

    def _print_Integer(self, expr):
        return f"{int(expr)}.0"

    def _print_Pow(self, expr):
        b, e = expr.base, expr.exp
        if e.is_Integer and 1 <= abs(int(e)) <= 4:
            base = self.parenthesize(b, 100)
            prod = "*".join([base] * abs(int(e)))
            return f"({prod})" if e > 0 else f"(1.0/({prod}))"
        if e.is_Rational and e.q == 2 and 3 <= abs(e.p) <= 7:       # b^(n/2) = b^k sqrt(b)
            base = self.parenthesize(b, 100)
            prod = "*".join([base] * (abs(int(e.p)) // 2) + [f"std::sqrt({self._print(b)})"])
            return f"({prod})" if e > 0 else f"(1.0/({prod}))"
        if e == sp.Rational(1, 2):
            return f"std::sqrt({self._print(b)})"
        if e == -sp.Rational(1, 2):
            return f"(1.0/std::sqrt({self._print(b)}))"
        return super()._print_Pow(expr)

    def _print_Piecewise(self, expr):
        out = self._print(expr.args[-1].expr) if expr.args[-1].cond == sp.true else "NAN"
        for e, c in reversed(expr.args[:-1] if expr.args[-1].cond == sp.true else expr.args):
            out = f"(({self._print(c)}) ? ({self._print(e)}) : ({out}))"
        return out


_PR = _Printer()


def _c(e):
    return _PR.doprint(e)


def printable(e):
    """Raises sympy's PrintMethodNotImplementedError if ``e`` has no C++ form."""
    _PR.doprint(e)


def _vec(prefix, n):
    return [sp.Symbol(f"{prefix}[{i}]", real=True) for i in range(n)]


def _block(assignments, indent="    "):
    """C++ statements for ``[(lhs, expr), ...]`` with their common subexpressions first.

    The sine and cosine of one argument are computed together by the core's inline
    ``stridemap::sincos`` (core/sincos.hpp, the hand-written models' own: at most 2 ulp),
    once per argument: each ``sin(a)``/``cos(a)`` is a symbol set by one call, emitted
    just before the first statement that reads it (after the temporaries its argument
    reads)."""
    if not assignments:
        return ""
    exprs = [sp.sympify(e) for _, e in assignments]
    trig = set()
    for e in exprs:
        trig |= e.atoms(sp.sin, sp.cos)
    # arguments without trigonometry of their own (a nested one stays a std:: call)
    args = sorted({f.args[0] for f in trig if not f.args[0].has(sp.sin, sp.cos)}, key=sp.default_sort_key)
    pairs = {a: (sp.Symbol(f"sn{k}"), sp.Symbol(f"cs{k}")) for k, a in enumerate(args)}
    swap = {}
    for a, (sn, cs) in pairs.items():
        swap[sp.sin(a)], swap[sp.cos(a)] = sn, cs
    exprs = [e.xreplace(swap) for e in exprs]
    temps, reduced = sp.cse(list(args) + exprs, symbols=sp.numbered_symbols("t"), optimizations="basic")
    red_args, reduced = reduced[:len(args)], reduced[len(args):]
    which = {sym: k for k, a in enumerate(args) for sym in pairs[a]}
    temp_of = dict(temps)
    lines, done = [], set()

    def need(e):
        for sym in sorted(sp.sympify(e).free_symbols, key=sp.default_sort_key):
            if sym in temp_of:
                emit_temp(sym)
            elif sym in which:
                emit_pair(which[sym])

    def emit_temp(t):
        if t in done:
            return
        done.add(t)
        need(temp_of[t])
        lines.append(f"{indent}const double {t} = {_c(temp_of[t])};")

    def emit_pair(k):
        if ("pair", k) in done:
            return
        done.add(("pair", k))
        need(red_args[k])
        sn, cs = pairs[args[k]]
        lines.append(f"{indent}double {sn}, {cs};")
        lines.append(f"{indent}stridemap::sincos({_c(red_args[k])}, {sn}, {cs});")

    for (lhs, _), e in zip(assignments, reduced):
        need(e)
        lines.append(f"{indent}{lhs} = {_c(e)};")
    return "\n".join(lines)


def _doc(text, prefix="/// "):
    return "\n".join(prefix + line for line in str(text).replace("*/", "* /").splitlines())


class _Model:
    """The builder's pieces over the code symbols x, p, z."""

    def __init__(self, b):
        self.b = b
        self.nx, self.nphys, self.nint = len(b._states), len(b._params), len(b._internal)
        self.np = self.nphys + self.nint
        self.x, self.p = _vec("x", self.nx), _vec("p", self.np)
        self.sx = [s for s, _ in b._states]
        self.sp = [s for s, *_ in b._params] + [s for s, _ in b._internal]
        self.sub = dict(zip(self.sx, self.x)) | dict(zip(self.sp, self.p))
        self.state_index = {s.name: i for i, s in enumerate(self.sx)}
        self.p_index = {s.name: j for j, s in enumerate(self.sp)}
        self.phases = [ph["name"] for ph in b._phases]
        self.guards = [g["name"] for g in b._guards]

    def e(self, expr, extra=None):
        return sp.sympify(expr).xreplace(self.sub | (extra or {}))

    def reset_full(self, g):
        """(x+, p+) of a guard as lists over the code symbols."""
        xp, pp = list(self.x), list(self.p)
        for k, e in g["reset"].items():
            if k in self.state_index:
                xp[self.state_index[k]] = self.e(e)
            else:
                pp[self.p_index[k]] = self.e(e)
        return xp, pp


def _jac_block(M, name, rows, cols, allx):
    """Assignments name(i, j) = d rows_i / d cols_j for the non-zero entries."""
    out = []
    for i, r in enumerate(rows):
        for j, c in enumerate(cols):
            d = sp.diff(r, c)
            if d != 0:
                out.append((f"{name}({i}, {j})", d))
    return out


def _status(name):
    return STATUSES[name]
