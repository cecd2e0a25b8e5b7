"""Stick-figure descriptions of models: what :func:`stridemap.plotting.animate` and
:func:`stridemap.plotting.strobe` draw, stated once per model in its traits
(``ModelTraits(drawing=...)``) and drawn by generic code that knows no model.

A :class:`Drawing` is a plain description, so a hand-written model and a generated
(symbolic) one give it the same way: named points, each a function of the state and
the parameter vector, and what to draw between them.

The state conventions a point function reads
--------------------------------------------
A point function is called as ``f(x, p)`` with

- ``x``: the model's state at one sample, a float array of shape ``(nx,)`` in the
  order of ``model.state_names``, as the simulator held it: ``x[0]``, the horizontal
  position, in the frame of the sample's stride (:attr:`stridemap.Trajectory.x` less
  :meth:`stridemap.Trajectory.x_offsets`);
- ``p``: the model's full parameter vector at that sample, a float array: the physical
  parameters (``model.parameter_names``) followed by the internal slots
  (``model.internal_names``: controls such as touchdown angles, memory such as toe
  positions, in the same frame), as the simulator holds it during the phase the sample
  is in (:meth:`stridemap.Trajectory.parameters`);

and returns the point's coordinates ``(x, y)`` in m in that frame (x forward, y up,
the ground at the height the :class:`Ground` gives); the drawing code shifts every
point by the stride's offset. A point function may be called with any state, so it
reads only the entries it needs. A point whose formula depends
on the phase (a toe is at its memory slot in stance and at the end of the leg held at
its touchdown angle in flight) is a dict ``{phase name: f}`` with an optional
default under the key ``"*"``.
"""
from dataclasses import dataclass, field

import numpy as np

__all__ = ["Drawing", "Ground", "DEFAULT", "rectangle"]

#: The key of a phase-dependent point's formula for the phases it does not name.
DEFAULT = "*"


@dataclass(frozen=True)
class Ground:
    """The ground under a model: piecewise-flat heights (m) ``heights[i]`` for
    ``edges[i-1] <= x < edges[i]`` (one more height than edges, the edges increasing),
    plus ``slope * x`` (a slope of the whole ground, dimensionless rise over run).
    The default is flat ground at height 0."""

    heights: tuple = (0.0,)
    edges: tuple = ()
    slope: float = 0.0

    def __post_init__(self):
        heights = tuple(float(h) for h in np.atleast_1d(np.asarray(self.heights, dtype=float)))
        edges = tuple(float(e) for e in np.atleast_1d(np.asarray(self.edges, dtype=float)))
        if len(heights) != len(edges) + 1:
            raise ValueError(f"heights: expected one more height than edges ({len(edges)} edges), "
                             f"got {len(heights)} heights")
        if not all(np.isfinite(heights)) or not all(np.isfinite(edges)) or not np.isfinite(self.slope):
            raise ValueError(f"heights, edges, slope: expected finite values, got {heights}, {edges}, {self.slope}")
        if any(b <= a for a, b in zip(edges, edges[1:])):
            raise ValueError(f"edges: expected strictly increasing edges, got {edges}")
        object.__setattr__(self, "heights", heights)
        object.__setattr__(self, "edges", edges)
        object.__setattr__(self, "slope", float(self.slope))

    def height(self, x):
        """The ground height (m) at ``x`` (m; a number or an array)."""
        x = np.asarray(x, dtype=float)
        return np.asarray(self.heights)[np.searchsorted(self.edges, x, side="right")] + self.slope * x

    def profile(self, x0, x1):
        """The ground's outline between ``x0`` and ``x1`` (m) as vertex arrays ``(xs, ys)``,
        a vertical drop at every edge inside the interval."""
        inside = [e for e in self.edges if x0 < e < x1]
        xs = [x0]
        for e in inside:
            xs += [e, e]
        xs.append(x1)
        xs = np.asarray(xs, dtype=float)
        ys = np.empty_like(xs)
        ys[0], ys[-1] = self.height(x0), self.height(x1)
        for k, e in enumerate(inside):   # left and right of each edge
            i = self.edges.index(e)
            ys[1 + 2 * k] = self.heights[i] + self.slope * e
            ys[2 + 2 * k] = self.heights[i + 1] + self.slope * e
        return xs, ys


def rectangle(centre, angle, half_length, half_width, prefix="body"):
    """The four corner points ``prefix_1`` ... ``prefix_4`` of a rectangle (a torso) of
    half-length ``half_length`` along the direction ``angle(x, p)`` (rad, counter-clockwise
    from +x) and half-width ``half_width`` (m) about ``centre(x, p)``, as point functions
    for ``Drawing.points``; their names in order are a ``Drawing.body``."""
    def corner(a, b):
        def f(x, p):
            th = angle(x, p)
            e, n = np.array([np.cos(th), np.sin(th)]), np.array([-np.sin(th), np.cos(th)])
            return np.asarray(centre(x, p), dtype=float) + a * half_length * e + b * half_width * n
        return f
    return {f"{prefix}_{i + 1}": corner(a, b) for i, (a, b) in enumerate(((1, 1), (-1, 1), (-1, -1), (1, -1)))}


def _check_formula(name, f):
    if callable(f):
        return f
    if isinstance(f, dict) and f and all(isinstance(k, str) for k in f) and all(callable(v) for v in f.values()):
        return dict(f)
    raise TypeError(f"points[{name!r}]: expected a callable f(x, p) -> (x, y) or a dict of them by phase "
                    f"name (default key {DEFAULT!r}), got {f!r}")


@dataclass(frozen=True)
class Drawing:
    """A model's stick figure (see the module docstring for what the functions read).

    Parameters
    ----------
    points : dict
        ``{name: f}`` with ``f(x, p) -> (x, y)`` (m), or ``{name: {phase: f, "*": f}}``
        for a point whose formula depends on the phase.
    segments : tuple of tuples of str
        Polylines, each a sequence of point names joined by lines (legs, links).
    body : tuple of str
        A closed polygon of point names drawn filled (the torso); empty: none.
    masses : dict
        ``{point name: radius (m)}``: a filled circle at the point (a point mass).
    toes : tuple of str
        The points that are toes (drawn as dots, and what the tests compare).
    ground : Ground
        The ground under the model.
    """

    points: dict
    segments: tuple = ()
    body: tuple = ()
    masses: dict = field(default_factory=dict)
    toes: tuple = ()
    ground: Ground = field(default_factory=Ground)

    def __post_init__(self):
        if not isinstance(self.points, dict) or not self.points:
            raise TypeError(f"points: expected a non-empty dict of point functions, got {self.points!r}")
        object.__setattr__(self, "points", {str(k): _check_formula(k, f) for k, f in self.points.items()})
        segments = tuple(tuple(s) for s in self.segments)
        if any(isinstance(s, str) or len(s) < 2 for s in self.segments):
            raise ValueError(f"segments: expected polylines of at least two point names each, got {self.segments!r}")
        object.__setattr__(self, "segments", segments)
        object.__setattr__(self, "body", tuple(self.body))
        object.__setattr__(self, "toes", tuple(self.toes))
        object.__setattr__(self, "masses", {str(k): float(r) for k, r in dict(self.masses).items()})
        if self.body and len(self.body) < 2:
            raise ValueError(f"body: expected a polygon of at least two point names, got {self.body!r}")
        for what, names in (("segments", [n for s in segments for n in s]), ("body", self.body),
                            ("masses", self.masses), ("toes", self.toes)):
            unknown = [n for n in names if n not in self.points]
            if unknown:
                raise ValueError(f"{what}: unknown point {unknown[0]!r} (points: {', '.join(self.points)})")
        bad = {k: r for k, r in self.masses.items() if not (np.isfinite(r) and r > 0)}
        if bad:
            raise ValueError(f"masses: expected positive radii (m), got {bad}")
        if not isinstance(self.ground, Ground):
            raise TypeError(f"ground: expected a stridemap.maps.drawing.Ground, got {self.ground!r}")

    def point(self, name, x, p, phase):
        """Point ``name`` (a float array ``(x, y)``, m) at the state ``x`` and parameter
        vector ``p`` in the phase named ``phase``."""
        f = self.points[name]
        if isinstance(f, dict):
            f = f.get(phase, f.get(DEFAULT))
            if f is None:
                raise ValueError(f"points[{name!r}]: no formula for the phase {phase!r} and no default "
                                 f"{DEFAULT!r} (phases: {', '.join(self.points[name])})")
        xy = np.asarray(f(x, p), dtype=float)
        if xy.shape != (2,):
            raise ValueError(f"points[{name!r}]: expected (x, y), got an array of shape {xy.shape}")
        return xy

    def pose(self, x, p, phase):
        """Every point at one sample: ``{name: (x, y)}``."""
        x = np.asarray(x, dtype=float)
        p = np.asarray(p, dtype=float)
        return {name: self.point(name, x, p, phase) for name in self.points}
