"""The declarations of a symbolic model (:class:`ModelBuilder`) and their checks.

A builder holds its pieces as SymPy expressions over its own symbols; its
:meth:`~ModelBuilder.definition` is the same model as plain data (names, numbers,
``sympy.srepr`` strings), which is what a model instance pickles and what
:meth:`ModelBuilder.from_definition` reads back.
"""
import json
import math
import re
from pathlib import Path

import sympy as sp
from sympy.core.function import AppliedUndef

from . import build as _build
from . import codegen
from ._cxx import RESERVED, STATUSES, printable
from .errors import ModelError
from ..maps.traits import register
from .model import model_class, model_traits

__all__ = ["ModelBuilder", "STATUSES"]

_HERE = Path(__file__).resolve().parent
#: The generator's own source: a change of the generator is a new cache key.
_GENERATOR = "\n".join((_HERE / f).read_text() for f in (
    "builder.py", "codegen.py", "_cxx.py", "_sections.py", "model.py", "generated_model.hpp", "interval.hpp", "host.cpp", "probe.hpp"))
#: The classes built in this process, by definition key.
_CLASSES = {}


def _rebuild(definition, values):
    """A model instance from its pickle: the class of ``definition`` (built in this process,
    loaded from the cache, or compiled), with the parameter ``values``."""
    cls = _class_of(definition)
    return cls(*values)


def _class_of(definition, verbose=False):
    text = json.dumps(definition["model"], sort_keys=True)
    key = _build.definition_key(text, _GENERATOR)
    cls = _CLASSES.get(key)
    if cls is None:
        b = ModelBuilder.from_definition(definition["model"], definition.get("traits"))
        cls = b._build(key, definition, verbose)
    return cls

_ALIASES = {"fall": "fell"}
_IDENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")



def _status(piece, status):
    s = _ALIASES.get(status, status)
    if s not in STATUSES:
        raise ModelError(f"{piece}: unknown status {status!r} (known: {', '.join(STATUSES)})")
    return s


def _name(piece, name):
    if not isinstance(name, str) or not name:
        raise ModelError(f"{piece}: expected a non-empty name, got {name!r}")
    return name


def _range_ok(rng, v):
    if rng is None:
        return True
    if rng == "positive":
        return v > 0
    if rng == "nonnegative":
        return v >= 0
    lo, hi = rng
    return (lo is None or v > lo) and (hi is None or v < hi)


def _range(piece, rng):
    if rng is None or rng in ("positive", "nonnegative"):
        return rng
    try:
        lo, hi = rng
        lo = None if lo is None else float(lo)
        hi = None if hi is None else float(hi)
    except (TypeError, ValueError):
        raise ModelError(f"{piece}: range must be 'positive', 'nonnegative' or (lo, hi), got {rng!r}") from None
    return (lo, hi)


class ModelBuilder:
    """A symbolic hybrid model, declared piece by piece (see :mod:`stridemap.symbolic`)."""

    def __init__(self, name, doc=""):
        if not isinstance(name, str) or not _IDENT.match(name) or name in RESERVED or name.startswith("Phase") \
                or name.startswith("Guard") or name.startswith("Section"):
            raise ModelError(f"name: expected a C++ identifier for the class name (not a keyword, nor Phase*, "
                             f"Guard*, Section*), got {name!r}")
        self.name = name
        self.doc = str(doc)
        self._states = []        # (symbol, unit)
        self._params = []        # (symbol, default, unit, range)
        self._internal = []      # (symbol, default)
        self._phases = []        # dict(name, kind, field | q, qd, M, forces, timeout)
        self._guards = []        # dict(name, phases, expr, to, direction, reset, status)
        self._sections = []      # dict(name, after, coordinates, lift, when, domain)
        self._energy = None      # expr or {phase: expr}
        self._traits = {}

    # -- symbols ---------------------------------------------------------------------------
    def _symbols(self):
        return {s.name: s for s, *_ in self._states + self._params + self._internal}

    def _new_symbol(self, piece, name):
        _name(piece, name)
        if not _IDENT.match(name):
            raise ModelError(f"{piece}: {name!r} is not an identifier")
        if name in self._symbols():
            raise ModelError(f"{piece}: the name {name!r} is already declared")
        return sp.Symbol(name, real=True)

    def states(self, *specs):
        """Declares states, ``"name"`` or ``(name, unit)``; returns their symbols."""
        out = []
        for spec in specs:
            name, unit = (spec, "") if isinstance(spec, str) else (tuple(spec) + ("",))[:2]
            s = self._new_symbol("states", name)
            self._states.append((s, str(unit)))
            out.append(s)
        return tuple(out)

    def parameters(self, *specs):
        """Declares physical parameters, ``(name, default[, unit[, range]])``; returns their
        symbols."""
        out = []
        for spec in specs:
            if isinstance(spec, str) or len(spec) < 2:
                raise ModelError(f"parameters: expected (name, default[, unit[, range]]), got {spec!r}")
            spec = tuple(spec)
            name, default, unit, rng = spec + ("", None)[len(spec) - 2:] if len(spec) < 4 else spec[:4]
            s = self._new_symbol("parameters", name)
            try:
                v = float(sp.N(default))
            except (TypeError, ValueError):
                raise ModelError(f"parameter '{name}': the default must be a number, got {default!r}") from None
            rng = _range(f"parameter '{name}'", rng)
            if not math.isfinite(v) or not _range_ok(rng, v):
                raise ModelError(f"parameter '{name}': the default {v!r} is not finite or not in its range {rng!r}")
            self._params.append((s, v, str(unit), rng))
            out.append(s)
        return tuple(out)

    def internal(self, *specs):
        """Declares internal slots, ``"name"`` or ``(name, default)``; returns their symbols."""
        out = []
        for spec in specs:
            name, default = (spec, 0.0) if isinstance(spec, str) else (tuple(spec) + (0.0,))[:2]
            s = self._new_symbol("internal", name)
            self._internal.append((s, float(sp.N(default))))
            out.append(s)
        return tuple(out)

    # -- expressions -------------------------------------------------------------------------
    def _expr(self, piece, e, extra=None):
        """``e`` as a SymPy expression over the builder's symbols (a symbol of the same name
        made elsewhere is taken for the builder's); ModelError naming ``piece`` for an
        unknown symbol or function."""
        try:
            e = sp.sympify(e)
        except (sp.SympifyError, TypeError) as err:
            raise ModelError(f"{piece}: not an expression: {e!r} ({err})") from None
        if not isinstance(e, sp.Expr):
            raise ModelError(f"{piece}: expected a scalar expression, got {type(e).__name__} {e!r}")
        known = self._symbols()
        if extra:
            known.update({s.name: s for s in extra})
        unknown = sorted(s.name for s in e.free_symbols if s.name not in known)
        if unknown:
            raise ModelError(f"{piece}: unknown symbol{'s' if len(unknown) > 1 else ''} "
                             f"{', '.join(unknown)} in {e} (declared: {', '.join(known)})")
        undef = sorted(str(f.func) for f in e.atoms(AppliedUndef))
        if undef:
            raise ModelError(f"{piece}: unknown function {', '.join(undef)} in {e}")
        e = e.xreplace({s: known[s.name] for s in e.free_symbols if known[s.name] is not s})
        try:
            printable(e)
        except Exception as err:  # sympy's PrintMethodNotImplementedError and kin
            raise ModelError(f"{piece}: {e} has no C++ form ({str(err).splitlines()[0]})") from None
        return e

    def _state_or_slot(self, piece, key, allow_params=False):
        name = key if isinstance(key, str) else getattr(key, "name", None)
        states = [s.name for s, _ in self._states]
        slots = [s.name for s, _ in self._internal]
        if name in states or name in slots:
            return name
        if name in [s.name for s, *_ in self._params]:
            raise ModelError(f"{piece}: '{name}' is a physical parameter, not a state or an internal slot")
        raise ModelError(f"{piece}: '{key}' is not a state or an internal slot "
                         f"(states: {', '.join(states)}; internal: {', '.join(slots) or 'none'})")

    # -- phases --------------------------------------------------------------------------------
    def _check_new(self, kind, items, name):
        _name(kind, name)
        if any(i["name"] == name for i in items):
            raise ModelError(f"{kind} '{name}': declared twice")

    def phase(self, name, field, *, timeout="section_not_reached"):
        """A phase ``dx/dt = field`` (a dict ``{state: expr}`` naming every state)."""
        self._check_new("phase", self._phases, name)
        piece = f"phase '{name}'"
        if not isinstance(field, dict):
            raise ModelError(f"{piece}: the field must be a dict {{state: dx/dt}}, got {type(field).__name__}")
        states = [s.name for s, _ in self._states]
        f = {}
        for k, e in field.items():
            kn = k if isinstance(k, str) else getattr(k, "name", None)
            if kn not in states:
                raise ModelError(f"{piece}: '{k}' is not a state (states: {', '.join(states)})")
            f[kn] = self._expr(f"{piece}, d{kn}/dt", e)
        missing = [s for s in states if s not in f]
        if missing:
            raise ModelError(f"{piece}: the field gives no rate for {', '.join(missing)}")
        self._phases.append(dict(name=name, kind="field", field=[f[s] for s in states],
                                 timeout=_status(piece, timeout)))

    def mechanical_phase(self, name, q, qd, M, forces, *, timeout="section_not_reached"):
        """A mechanical phase: the states are the positions ``q`` and their rates ``qd``
        (every state once), ``M(q, p) qdd = forces(q, qd, p)``, ``M`` symmetric positive
        definite, solved in the generated code."""
        self._check_new("phase", self._phases, name)
        piece = f"phase '{name}'"
        names = [self._state_or_slot(piece, s) for s in list(q) + list(qd)]
        states = [s.name for s, _ in self._states]
        if sorted(names) != sorted(states) or len(q) != len(qd):
            raise ModelError(f"{piece}: q and qd must together name every state once, and be of one size "
                             f"(states: {', '.join(states)}; got q = {list(q)}, qd = {list(qd)})")
        nq = len(q)
        M = sp.Matrix(M)
        F = sp.Matrix(forces)
        if M.shape != (nq, nq) or F.shape not in ((nq, 1), (1, nq)):
            raise ModelError(f"{piece}: M must be {nq}x{nq} and forces of size {nq}, got {M.shape} and {F.shape}")
        self._phases.append(dict(
            name=name, kind="mechanical", q=names[:nq], qd=names[nq:], timeout=_status(piece, timeout),
            M=[self._expr(f"{piece}, M[{i}, {j}]", M[i, j]) for i in range(nq) for j in range(nq)],
            forces=[self._expr(f"{piece}, forces[{i}]", F[i]) for i in range(nq)]))

    # -- guards --------------------------------------------------------------------------------
    def _guard(self, name, phase, expr, direction, to, reset, status):
        self._check_new("guard", self._guards, name)
        piece = f"guard '{name}'"
        phases = [phase] if isinstance(phase, str) else list(phase or [])
        if direction not in (-1, 0, 1):
            raise ModelError(f"{piece}: direction must be -1, 0 or +1, got {direction!r}")
        r = {}
        if reset is not None:
            states = [s.name for s, _ in self._states]
            if isinstance(reset, dict):
                items = reset.items()
            else:
                try:
                    reset = list(reset)
                except TypeError:
                    raise ModelError(f"{piece}: the reset must be a dict {{state: expr}} or a list of "
                                     f"{len(states)} expressions, got {type(reset).__name__}") from None
                if len(reset) != len(states):
                    raise ModelError(f"{piece}: the reset has {len(reset)} entries, the model has {len(states)} "
                                     f"states ({', '.join(states)})")
                items = zip(states, reset)
            for k, e in items:
                kn = self._state_or_slot(f"{piece}, reset", k)
                r[kn] = self._expr(f"{piece}, reset of {kn}", e)
        if to is not None and not isinstance(to, (str, dict)):
            raise ModelError(f"{piece}: 'to' must be a phase name, a dict {{from: to}} or None, got {to!r}")
        self._guards.append(dict(name=name, phases=phases, expr=self._expr(piece, expr), direction=int(direction),
                                 to=to, reset=r, status=status))

    def guard(self, name, *, phase, expr, to=None, direction=-1, reset=None):
        """A transition guard (see :mod:`stridemap.symbolic`)."""
        self._guard(name, phase, expr, direction, to, reset, None)

    def failure(self, name, *, phase, expr, direction=-1, status="fell"):
        """A failure guard ending the stride with ``status``."""
        self._guard(name, phase, expr, direction, None, None, _status(f"failure '{name}'", status))

    # -- sections, energy, traits ----------------------------------------------------------------
    def section(self, name, *, after, coordinates, lift, when=None, domain=()):
        """A section just after the guard ``after`` (see :mod:`stridemap.symbolic`)."""
        self._check_new("section", self._sections, name)
        piece = f"section '{name}'"
        coords = []
        for c in coordinates:
            if isinstance(c, sp.Symbol):
                coords.append((c.name, self._expr(f"{piece}, coordinate {c.name}", c)))
            else:
                try:
                    cn, ce = c
                except (TypeError, ValueError):
                    raise ModelError(f"{piece}: a coordinate is a state symbol or a (name, expr) pair, got {c!r}") \
                        from None
                coords.append((_name(piece, cn), self._expr(f"{piece}, coordinate {cn}", ce)))
        if not coords:
            raise ModelError(f"{piece}: no coordinates")
        zsyms = [sp.Symbol(cn, real=True) for cn, _ in coords]
        if not isinstance(lift, dict):
            raise ModelError(f"{piece}: the lift must be a dict {{state: expr of the coordinates}}")
        lf = {}
        for k, e in lift.items():
            kn = self._state_or_slot(f"{piece}, lift", k)
            lf[kn] = self._expr(f"{piece}, lift of {kn}", e, extra=zsyms)
        cnames = {cn for cn, _ in coords}
        clash = sorted(cn for cn in cnames if cn in {q.name for q, *_ in self._params + self._internal})
        if clash:
            raise ModelError(f"{piece}: the coordinate name {clash[0]!r} is a parameter's or internal slot's")
        states = {q.name for q, _ in self._states}
        for kn, e in list(lf.items()) + [("domain", d) for d in domain]:
            bad = sorted(q.name for q in sp.sympify(e).free_symbols if q.name in states and q.name not in cnames)
            if bad:
                raise ModelError(f"{piece}: the lift of {kn} uses the state {bad[0]}, which is not a coordinate "
                                 f"(a lift is a function of the coordinates {', '.join(sorted(cnames))} "
                                 f"and the parameters)")
        missing = [s.name for s, _ in self._states if s.name not in lf]
        if missing:
            raise ModelError(f"{piece} cannot be lifted: the lift gives no value for {', '.join(missing)}")
        self._sections.append(dict(
            name=name, after=after, coordinates=coords, lift=lf,
            when=None if when is None else self._expr(f"{piece}, when", when),
            domain=[self._expr(f"{piece}, domain", d, extra=zsyms) for d in domain]))

    def energy(self, expr):
        """The model's energy: one expression, or a dict ``{phase: expr}``."""
        if isinstance(expr, dict):
            self._energy = {str(k): self._expr(f"energy of phase '{k}'", e) for k, e in expr.items()}
        else:
            self._energy = self._expr("energy", expr)

    def traits(self, **fields):
        """The model's traits, fields of :class:`stridemap.maps.traits.ModelTraits`."""
        self._traits = dict(fields)

    # -- the whole model ---------------------------------------------------------------------------
    def check(self):
        """Checks what needs the whole model; raises :class:`ModelError` naming the piece."""
        if not self._states:
            raise ModelError(f"{self.name}: no states declared")
        if not self._phases:
            raise ModelError(f"{self.name}: no phases declared")
        phases = [p["name"] for p in self._phases]
        for g in self._guards:
            piece = f"{'failure' if g['status'] else 'guard'} '{g['name']}'"
            if not g["phases"]:
                raise ModelError(f"{piece}: no phase watches it (give phase=...)")
            for ph in g["phases"]:
                if ph not in phases:
                    raise ModelError(f"{piece}: no phase '{ph}' watches it: '{ph}' is not a phase of the model "
                                     f"(phases: {', '.join(phases)})")
            targets = g["to"].values() if isinstance(g["to"], dict) else [g["to"]]
            for t in targets:
                if t is not None and t not in phases:
                    raise ModelError(f"{piece}: the target phase '{t}' does not exist (phases: {', '.join(phases)})")
            if isinstance(g["to"], dict):
                for f in g["to"]:
                    if f not in g["phases"]:
                        raise ModelError(f"{piece}: 'to' names the phase '{f}', which does not watch it")
        guards = {g["name"]: g for g in self._guards}
        for s in self._sections:
            piece = f"section '{s['name']}'"
            g = guards.get(s["after"])
            if g is None or g["status"]:
                raise ModelError(f"{piece}: 'after' must name a transition guard, got {s['after']!r} "
                                 f"(guards: {', '.join(n for n, x in guards.items() if not x['status'])})")
        for s in self._sections:
            self._check_lift(s)
        if isinstance(self._energy, dict):
            for ph in self._energy:
                if ph not in phases:
                    raise ModelError(f"energy: '{ph}' is not a phase of the model (phases: {', '.join(phases)})")

    def build(self, *, verbose=False):
        """Generates, compiles (or loads from the cache) and returns the model class; its
        traits are registered (a later build of the same model registers its own)."""
        self.check()
        definition = dict(model=self.definition(), traits=dict(self._traits))
        text = json.dumps(definition["model"], sort_keys=True)
        key = _build.definition_key(text, _GENERATOR)
        cls = _CLASSES.get(key)
        if cls is not None:
            cls.definition = definition
            traits = model_traits(self)
            if traits is not None:
                register(cls, traits)
            return cls
        return self._build(key, definition, verbose)

    def _build(self, key, definition, verbose):
        self.check()
        tag = f"{self.name.lower()}_{key[:16]}"
        factory = f"stridemap_make_{tag}"
        def sources():
            try:
                return codegen.generate(self, f"stridemap::generated::{tag}", factory)
            except Exception as err:
                if type(err).__name__ != "PrintMethodNotImplementedError":
                    raise
                raise ModelError(f"{self.name}: a derivative has no C++ form ({str(err).splitlines()[0]})") from None

        host, lib = _build.load_or_build(key, tag, sources, verbose)
        cls = model_class(self, host, lib, factory, definition, _rebuild)
        _CLASSES[key] = cls
        return cls

    def _check_lift(self, s):
        """The coordinates of the lifted state are z (at a sample z and the defaults)."""
        vals = {q: sp.Float(v) for q, v, *_ in self._params} | {q: sp.Float(v) for q, v in self._internal}
        zs = {sp.Symbol(cn, real=True): sp.Float(0.7 + 0.1 * k) for k, (cn, _) in enumerate(s["coordinates"])}
        sym = self._symbols()
        lifted = {sym[k]: e.xreplace(zs).xreplace(vals) for k, e in s["lift"].items()}
        at = {**vals, **lifted}
        for (cn, e), zk in zip(s["coordinates"], zs.values()):
            v = sp.N(e.xreplace(at))
            if v.is_real and v.is_finite and abs(float(v) - float(zk)) > 1e-9 * (1 + abs(float(zk))):
                raise ModelError(f"section '{s['name']}': the coordinates of the lifted state are not z: coordinate "
                                 f"{cn} = {e} is {float(v):.6g} at the lift of z = "
                                 f"{[float(x) for x in zs.values()]} (default parameters)")

    def target(self, guard, phase):
        """The phase a guard enters when it fires from ``phase``."""
        if guard["status"]:
            return None
        to = guard["to"]
        if isinstance(to, dict):
            return to.get(phase, phase)
        return phase if to is None else to

    # -- plain data ------------------------------------------------------------------------------
    def definition(self):
        """The model as plain data (srepr strings): what a model instance pickles."""
        sr = sp.srepr
        return dict(
            name=self.name, doc=self.doc,
            states=[(s.name, u) for s, u in self._states],
            parameters=[(s.name, v, u, r) for s, v, u, r in self._params],
            internal=[(s.name, v) for s, v in self._internal],
            phases=[{k: ([sr(e) for e in v] if k in ("field", "M", "forces") else v) for k, v in p.items()}
                    for p in self._phases],
            guards=[dict(g, expr=sr(g["expr"]), reset={k: sr(e) for k, e in g["reset"].items()})
                    for g in self._guards],
            sections=[dict(s, coordinates=[(n, sr(e)) for n, e in s["coordinates"]],
                           lift={k: sr(e) for k, e in s["lift"].items()},
                           when=None if s["when"] is None else sr(s["when"]), domain=[sr(e) for e in s["domain"]])
                      for s in self._sections],
            energy=None if self._energy is None else (
                {k: sr(e) for k, e in self._energy.items()} if isinstance(self._energy, dict) else sr(self._energy)),
        )

    @classmethod
    def from_definition(cls, d, traits=None):
        """The builder of a :meth:`definition` (and its traits)."""
        ns = {k: getattr(sp, k) for k in dir(sp) if not k.startswith("_")}

        def ex(s):
            return eval(s, ns)  # srepr strings written by definition()

        b = cls(d["name"], d.get("doc", ""))
        b.states(*[tuple(s) for s in d["states"]])
        b.parameters(*[tuple(p) for p in d["parameters"]])
        b.internal(*[tuple(i) for i in d["internal"]])
        st = b._symbols()
        for p in d["phases"]:
            if p["kind"] == "field":
                b.phase(p["name"], {st[s]: ex(e) for s, e in zip([n for n, _ in d["states"]], p["field"])},
                        timeout=p["timeout"])
            else:
                nq = len(p["q"])
                M = sp.Matrix(nq, nq, [ex(e) for e in p["M"]])
                b.mechanical_phase(p["name"], [st[n] for n in p["q"]], [st[n] for n in p["qd"]], M,
                                   [ex(e) for e in p["forces"]], timeout=p["timeout"])
        for g in d["guards"]:
            if g["status"]:
                b.failure(g["name"], phase=g["phases"], expr=ex(g["expr"]), direction=g["direction"],
                          status=g["status"])
            else:
                b.guard(g["name"], phase=g["phases"], expr=ex(g["expr"]), to=g["to"], direction=g["direction"],
                        reset={st[k]: ex(e) for k, e in g["reset"].items()} or None)
        for s in d["sections"]:
            coords = [(n, ex(e)) for n, e in s["coordinates"]]
            b.section(s["name"], after=s["after"], coordinates=coords,
                      lift={st[k]: ex(e) for k, e in s["lift"].items()},
                      when=None if s["when"] is None else ex(s["when"]), domain=[ex(e) for e in s["domain"]])
        e = d.get("energy")
        if e is not None:
            b.energy({k: ex(v) for k, v in e.items()} if isinstance(e, dict) else ex(e))
        if traits:
            b.traits(**traits)
        return b
