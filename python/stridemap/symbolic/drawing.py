"""A generated model's stick figure, given as expressions of its symbols.

``ModelBuilder.traits(drawing=stridemap.symbolic.Drawing(...))`` takes the points of the
figure as SymPy expressions of the builder's states, parameters and internal slots (the same symbols as
its phases); at ``build()`` each becomes a point function ``f(x, p) -> (x, y)`` of a
:class:`stridemap.maps.drawing.Drawing` (``x`` the state, ``p`` the full parameter vector:
the parameters, then the internal slots, in their order of declaration), so
:func:`stridemap.plotting.animate` and :func:`~stridemap.plotting.strobe` draw a generated
model as they draw a hand-written one. A point function holds its expressions as text
(``sympy.srepr``) and is compiled by ``sympy.lambdify`` when first called, so a model's
traits pickle.
"""
import numpy as np
import sympy as sp

from ..maps.drawing import DEFAULT, Ground
from ..maps.drawing import Drawing as _Drawing
from .errors import ModelError

__all__ = ["Drawing"]


class Drawing:
    """A stick figure in expressions: :class:`stridemap.maps.drawing.Drawing` with SymPy
    expressions of the model's symbols for its point functions (see the module docstring).

    Parameters
    ----------
    points : dict
        ``{name: (x_expr, y_expr)}`` (m, x forward, y up), or ``{name: {phase: (x_expr,
        y_expr), "*": (...)}}`` for a point whose formula depends on the phase.
    segments, body, masses, toes, ground
        As for :class:`stridemap.maps.drawing.Drawing` (point names, radii in m, a
        :class:`~stridemap.maps.drawing.Ground`).
    """

    def __init__(self, points, segments=(), body=(), masses=None, toes=(), ground=None):
        if not isinstance(points, dict) or not points:
            raise TypeError(f"points: expected a non-empty dict {{name: (x_expr, y_expr)}}, got {points!r}")
        self.points = dict(points)
        self.segments, self.body, self.toes = tuple(segments), tuple(body), tuple(toes)
        self.masses = dict(masses or {})
        self.ground = Ground() if ground is None else ground


class _Point:
    """``f(x, p) -> (x, y)`` from two expressions held as text (picklable)."""

    def __init__(self, xy, states, params):
        self.text = tuple(sp.srepr(e) for e in xy)
        self.states, self.params = tuple(states), tuple(params)
        self._f = None

    def __getstate__(self):
        return dict(text=self.text, states=self.states, params=self.params)

    def __setstate__(self, d):
        self.text, self.states, self.params, self._f = tuple(d["text"]), tuple(d["states"]), tuple(d["params"]), None

    def __call__(self, x, p):
        x, p = np.asarray(x, dtype=float), np.asarray(p, dtype=float)
        nx, npar = len(self.states), len(self.params)
        if x.shape[0] < nx or p.shape[0] < npar:
            raise ValueError(f"drawing: expected a state of {nx} and a parameter vector of {npar} entries, "
                             f"got {x.shape[0]} and {p.shape[0]}")
        if self._f is None:
            # the expressions' symbols by name, in the order of the state and of p
            names = list(self.states) + list(self.params)
            symbols = [sp.Symbol(n) for n in names]
            exprs = [sp.sympify(t) for t in self.text]
            exprs = [e.xreplace({s: sp.Symbol(s.name) for s in e.free_symbols}) for e in exprs]
            self._f = sp.lambdify(symbols, exprs, modules="numpy")
        return np.array([float(v) for v in self._f(*x[:nx], *p[:npar])])


def to_drawing(builder, figure):
    """The :class:`~stridemap.maps.drawing.Drawing` of ``figure`` for ``builder``'s
    symbols; :class:`~stridemap.symbolic.ModelError` naming a point with an unknown
    symbol or a malformed formula."""
    if isinstance(figure, _Drawing) or callable(figure) or figure is None:
        return figure
    if not isinstance(figure, Drawing):
        raise ModelError(f"traits: drawing must be a stridemap.symbolic.Drawing, a stridemap.maps.drawing.Drawing "
                         f"or None, "
                         f"got {figure!r}")
    states = [s.name for s, _ in builder._states]
    params = [s.name for s, *_ in builder._params] + [s.name for s, _ in builder._internal]
    phases = [p["name"] for p in builder._phases]

    def point(name, xy):
        if not (isinstance(xy, (tuple, list)) and len(xy) == 2):
            raise ModelError(f"drawing point '{name}': expected (x_expr, y_expr), got {xy!r}")
        return _Point([builder._expr(f"drawing point '{name}'", e) for e in xy], states, params)

    points = {}
    for name, f in figure.points.items():
        if isinstance(f, dict):
            unknown = [k for k in f if k != DEFAULT and k not in phases]
            if unknown:
                raise ModelError(f"drawing point '{name}': '{unknown[0]}' is not a phase (phases: "
                                 f"{', '.join(phases)}; default key {DEFAULT!r})")
            points[name] = {k: point(name, v) for k, v in f.items()}
        else:
            points[name] = point(name, f)
    return _Drawing(points=points, segments=figure.segments, body=figure.body, masses=figure.masses,
                   toes=figure.toes, ground=figure.ground)
