"""Symbolic user models: a hybrid model written in SymPy, compiled to the native core.

A model is declared with a :class:`ModelBuilder` (states, parameters, internal slots,
phases, guards with their resets, failure guards, sections, traits); :meth:`ModelBuilder.build`
generates a C++ ``HybridSystem`` subclass with every Jacobian the core needs (by
``sympy.diff``, common subexpressions eliminated), compiles it into a shared library
against the installed headers and core library (``stridemap.cmake_dir()``), caches it,
registers the traits and returns an ordinary model class: ``ReturnMap``, ``fixed_point``,
``find_gait(s)``, ``StrideLqr``, ``tune``, the basin estimates and ``sweep`` (on Dask
workers too) use it as they use the built-in models. The rimless wheel (McGeer 1990; Tedrake, *Underactuated
Robotics*): a point mass at the hub of spokes of length ``l``, ``2 alpha`` apart, rolling
down a slope ``gamma``; ``theta`` is the stance spoke's angle from the vertical, positive
downhill, ``omega`` its rate; the next spoke lands at ``theta = gamma + alpha`` and the
new stance spoke starts at ``gamma - alpha``; the wheel fails when it stalls (``omega``
falls through 0)::

    import sympy as sp
    import stridemap as sm
    from stridemap import symbolic as sy

    m = sy.ModelBuilder("RimlessWheel")
    th, w = m.states(("theta", "rad"), ("omega", "rad/s"))
    l, alpha, gamma, g = m.parameters(("l", 1.0, "m", "positive"), ("alpha", sp.pi / 8, "rad", (0, sp.pi / 2)),
                                      ("gamma", 0.08, "rad"), ("g", 9.81, "m/s^2", "positive"))
    m.phase("roll", {th: w, w: g / l * sp.sin(th)})
    m.guard("collision", phase="roll", to="roll", expr=th - (gamma + alpha), direction=+1,
            reset={th: th - 2 * alpha, w: sp.cos(2 * alpha) * w})
    m.failure("stalled", phase="roll", expr=w, direction=-1, status="fell")
    m.section("collision", after="collision", coordinates=[w], lift={th: gamma - alpha, w: w})
    m.energy(l**2 * w**2 / 2 + g * l * sp.cos(th))          # per unit mass
    m.traits(forward_speed="omega", nominal_phases=[("roll",)], trivial_eigenvalues=(),
             seeds=[sm.maps.traits.Seed(1.0954, (), (1.0954,), (1.0, 0.3927, 0.08, 9.81))])
    RimlessWheel = m.build()
    model = RimlessWheel()            # the defaults; RimlessWheel(gamma=0.1) overrides
    P = sm.ReturnMap(model)           # the default section: the first declared
    sm.fixed_point(P, [1.0])

The declarations (each raises :class:`ModelError` naming the piece at once, or at
``build()`` for what needs the whole model):

- ``states(*specs)``: ``"name"`` or ``(name, unit)``; returns their ``sympy.Symbol`` s, the
  state vector in declaration order.
- ``parameters(*specs)``: ``(name, default[, unit[, range]])``; ``range`` is ``"positive"``
  (> 0), ``"nonnegative"`` (>= 0) or ``(lo, hi)`` (``lo < v < hi``, either ``None``:
  unbounded), checked by the model's ``check_parameters`` (a ``ValueError`` naming the
  parameter, also at construction). Every value must be finite.
- ``internal(*specs)``: ``"name"`` or ``(name, default)``: slots of the parameter vector
  written by resets, lifts and stride policies (toe positions, clocks; a slot named
  ``touchdown_*`` is set by :class:`stridemap.policies.FixedTouchdown`).
- ``phase(name, field, *, timeout="section_not_reached")``: ``field`` a dict
  ``{state: dx/dt}`` naming every state; ``timeout`` the status of a phase that lasts
  over ``max_phase_time`` (a name of :data:`stridemap.STATUS`).
- ``mechanical_phase(name, q, qd, M, forces, *, timeout=...)``: the states are the
  positions ``q`` and their rates ``qd`` (every state once), ``M(q, p) qdd = forces(q, qd, p)``,
  ``M`` symmetric positive definite; the generated code solves the linear system (LDLT)
  and differentiates its solution, ``qdd_x = M^-1 (forces - M qdd)_x`` at fixed ``qdd``.
- ``guard(name, *, phase, expr, to=None, direction=-1, reset=None)``: the event
  ``expr = 0`` watched in ``phase`` (a name or a list of names, the priority the order of
  declaration), firing when ``expr`` decreases through 0 (``direction=-1``), increases
  (``+1``) or either (``0``); ``to`` the phase entered (a name, a dict ``{from: to}``, or
  ``None``: the phase it fires in); ``reset`` a dict ``{state or internal slot: expr}`` of
  the entries that change, every expression evaluated at the state before the event.
  A guard with no reset that stays in its phase is a marker (an apex).
- ``failure(name, *, phase, expr, direction=-1, status="fell")``: a guard that ends the
  stride with that status (``FallError``, ...).
- ``section(name, *, after, coordinates, lift, when=None, domain=())``: the state just
  after the guard ``after`` fires (after its reset): a stride starts in its target phase
  (from the first phase watching it) and ends at its next firing, before its reset (the
  projection is the coordinates of the reset state). ``coordinates`` are state symbols or ``(name, expr)``
  pairs; ``lift`` a dict giving every state (and any internal slot) from the coordinate
  symbols (a state symbol, or ``sympy.Symbol(name)`` for a pair) and the parameters;
  ``when`` an expression that must be > 0 for a firing to end the stride (a hopper's
  "after a stance"); ``domain`` expressions of z that must be > 0 for the lift
  (otherwise ``InvalidStateError`` naming the expression). ``build()`` checks that the
  coordinates of the lifted state are z (at a sample z and the default parameters).
- ``energy(expr)`` or ``energy({phase: expr})``: the model's energy (with its gradient).
- ``traits(**fields)``: the fields of :class:`stridemap.maps.traits.ModelTraits`; by
  default ``default_section`` is the first section, ``forward_speed`` its first
  coordinate, ``gait_parameters=()`` and ``policy`` a :class:`~stridemap.policies.FixedTouchdown`
  of the gait parameters when they are ``touchdown_*`` slots (else no policy). ``seeds``
  take :class:`~stridemap.maps.traits.Seed` s or ``(speed, gait_parameters, z, parameters)``.
- ``build(*, verbose=False)``: the model class, a subclass of ``GeneratedModel`` (a
  ``stridemap.models.HybridSystem``). Its constructor takes the parameters by name or
  position (the declared defaults); its instances pickle as their definition and parameter
  values (a Dask worker rebuilds the class from its cache, or compiles it once; the
  traits' callables must pickle: module-level functions, or any callable under
  cloudpickle, which Dask uses). A second ``build()`` of an unchanged definition in one
  process returns the same class, its traits replaced by the new builder's.
  ``cls.source_dir`` is the directory of the generated C++ (``<name>.hpp``,
  ``<name>.cpp``), laid out as the hand-written hopper of docs/adding_a_model.md, and of
  its shared library ``cls.library``. One pybind11 module, compiled once per toolchain and
  cached like the models, binds ``GeneratedModel`` (its constructor loads a model's
  library and calls its factory) and the probes of :func:`check_derivatives`: a model's
  build compiles its own code only, no pybind11.

The cache: ``$STRIDEMAP_CACHE_DIR``, else ``$XDG_CACHE_HOME/stridemap``, else
``~/.cache/stridemap`` (:func:`cache_dir`); one directory per key, the hash of the
generated source, the compiler (its path and ``--version``), the flags, the stridemap and
pybind11 versions and the Python ABI. A later process loads the compiled library without
generating or compiling (a definition's key is remembered beside it, with the compiler it
was built by); an edited expression is a new key. Concurrent builds of one key are safe (a lock file; the build moved into place by
an atomic rename). The compiler is ``$CXX`` or ``c++``/``g++``/``clang++`` on the
``PATH`` (``$CXXFLAGS`` is added to its flags); without one,
:class:`CompilerNotFoundError` says what to install
(``scripts/setup.sh``, or ``apt-get install g++ cmake``). A failed compile raises
:class:`CompileError` with the compiler's first error and the generated file.
``STRIDEMAP_SYMBOLIC_NO_COMPILE=1`` makes any compile a :class:`CompileError` (a
deployment that must load from its cache).

:func:`check_derivatives` compares a model's Jacobians with central differences (vector
fields, guard gradients, resets, energy, lifts and projections, and the return map's
``DP`` and ``dP/dalpha``): the derivative factory of docs/adding_a_model.md, for any
model, generated or not.
"""
try:
    import sympy as _sympy  # noqa: F401
except ImportError:  # pragma: no cover - the extra is not installed
    raise ImportError("stridemap.symbolic needs SymPy and pybind11's headers: pip install 'stridemap[symbolic]'") \
        from None

from .errors import CompileError, CompilerNotFoundError, DerivativeError, ModelError
from .build import cache_dir
from .builder import STATUSES, ModelBuilder
from .check import check_derivatives
from .drawing import Drawing

__all__ = ["ModelBuilder", "ModelError", "CompileError", "CompilerNotFoundError", "DerivativeError",
           "cache_dir", "check_derivatives", "STATUSES", "Drawing"]
