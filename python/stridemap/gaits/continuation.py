"""Families of passive gaits by pseudo-arclength continuation.

Passive bounding gaits of the model of seed 003 (Table I) form a three-parameter
family: forward speed (or energy) and the two touchdown angles. Every member found
by this library is G-symmetric (seed 003, eq. 16) to integration accuracy, i.e. its
posterior touchdown angle equals minus the anterior liftoff angle (25) and vice versa;
the symmetry residual is recorded at every point so this stays a measured fact.
:func:`continue_family` traces a one-parameter slice of the family of any model with
traits (:mod:`stridemap.maps.traits`): vary ``"speed"``, ``"energy"``, one of the model's
gait parameters (``model.traits.gait_parameters``: ``"touchdown_anterior"``,
``"touchdown_posterior"`` for the bounding model) or a physical parameter of the
model (``"stiffness"``, ...), holding the others.

Method (Keller's pseudo-arclength continuation, :mod:`stridemap.gaits.arclength`).
Unknowns ``u = (z, a)``: the section state and the free parameter, if any.
Equations: the fixed-point residual ``P(z, a) - z``, the gait parameters that are
section coordinates held, and the forward speed held when a gait parameter or a
model parameter varies. The map conserves energy, so one component of the residual
is redundant: on the curve the Jacobian has one rank fewer than unknowns. Its
tangent is the null vector of the exact Jacobian (variational equations of the
core, ``dP/dz`` and ``dP/dalpha``); each step predicts along the tangent and
corrects by Gauss-Newton on the equations plus the arclength condition, so the
curve is followed through folds.

Along the curve the linear stability of every gait is the spectrum of the passive
map ``dP/dz``. Some of its eigenvalues are structural, the traits'
``trivial_eigenvalues``: for the bounding model 1 (energy conservation; the family
itself) and 0 (the section is a level set of the touchdown guard); the others
decide stability. Folds are sign changes of d(parameter)/ds, and a stability change
is a change in the number of non-trivial eigenvalues outside the unit circle,
classified by the eigenvalue closest to the circle: "real +1", "real -1" or
"complex pair".
"""
from dataclasses import dataclass, field

import numpy as np

from .. import _core
from .._util import validate as check
from .._util.progress import check_progress, progress as progress_bar
from . import arclength as _arclength
from .gait import Gait, _describe, passive_map
from ..maps.stability import remove_trivial
from ..maps.traits import traits_of

__all__ = ["Family", "continue_family", "nontrivial_eigenvalues", "stability_changes"]

def nontrivial_eigenvalues(eigenvalues, trivial):
    """The eigenvalues left after removing, for each value in ``trivial``, the one
    closest to it (a model's are in its traits, ``trivial_eigenvalues[section]``; for a
    passive bounding gait at anterior touchdown: 1 from energy, 0 from the section).
    No default: which eigenvalues are trivial depends on the model and the section."""
    return remove_trivial(eigenvalues, trivial)


def _outside(w, tol=1e-9):
    return int(np.sum(np.abs(w) > 1.0 + tol))


def _match(a, b):
    """Pairs the eigenvalues of two nearby spectra (greedy nearest neighbours)."""
    b = list(b)
    pairs = []
    for x in sorted(a, key=lambda w: -abs(w)):
        j = int(np.argmin([abs(x - y) for y in b]))
        pairs.append((x, b.pop(j)))
    return pairs


def _crossing_kind(x):
    if abs(x.imag) > 1e-7:
        return "complex pair"
    return "real +1" if x.real > 0 else "real -1"


def stability_changes(eigenvalues, values, tol=1e-9):
    """Stability changes along a list of non-trivial spectra (one per point).

    Returns dicts ``kind`` ("real +1", "real -1", "complex pair"), ``index`` (the
    change lies between points index and index + 1), ``outside`` (number of
    eigenvalues outside the unit circle before and after), ``parameter`` (linear
    interpolation of the crossing) and ``eigenvalues`` (the crossing eigenvalue on
    both sides). Eigenvalues are paired between neighbouring points by proximity;
    the kind is read from the pair whose modulus crosses 1.
    """
    out = []
    for i in range(len(eigenvalues) - 1):
        a, b = np.asarray(eigenvalues[i]), np.asarray(eigenvalues[i + 1])
        na, nb = _outside(a, tol), _outside(b, tol)
        if na == nb:
            continue
        crossing = [(x, y) for x, y in _match(a, b) if (abs(x) > 1 + tol) != (abs(y) > 1 + tol)]
        x, y = min(crossing, key=lambda p: abs(abs(p[0]) - 1) + abs(abs(p[1]) - 1))
        ra, rb = abs(x) - 1.0, abs(y) - 1.0
        s = ra / (ra - rb) if ra != rb else 0.5
        kind = _crossing_kind(x if abs(abs(x) - 1) < abs(abs(y) - 1) else y)
        out.append(dict(kind=kind, index=i, outside=(na, nb), eigenvalues=(complex(x), complex(y)),
                        parameter=float(values[i] + s * (values[i + 1] - values[i]))))
    return out


@dataclass
class Family:
    """A traced one-parameter family of passive gaits (arrays indexed by point)."""

    parameter: str                 #: the continuation parameter
    values: np.ndarray             #: its value at each point
    gaits: list                    #: a :class:`~stridemap.Gait` per point
    z: np.ndarray                  #: fixed points, (N, dim)
    touchdown: np.ndarray          #: (N, 2) anterior, posterior touchdown angles, rad
    liftoff: np.ndarray            #: (N, 2) liftoff angles, rad
    speed: np.ndarray              #: forward speed at anterior touchdown, m/s
    energy: np.ndarray             #: total energy, J
    period: np.ndarray             #: stride period, s
    eigenvalues: np.ndarray        #: (N, dim) of dP/dz, by decreasing modulus
    nontrivial: np.ndarray         #: (N, 3) without the structural 1 and 0
    spectral_radius: np.ndarray    #: of the non-trivial eigenvalues
    abs_det: np.ndarray            #: |det dP/dz|
    symmetry_residual: np.ndarray  #: max |G z_plo - z| (eq. 16)
    residual: np.ndarray           #: max |P(z) - z|
    arclength: np.ndarray          #: scaled arclength s
    slope: np.ndarray              #: d(parameter)/ds along the tangent
    folds: list = field(default_factory=list)              #: dicts index, parameter
    stability_changes: list = field(default_factory=list)  #: see :func:`stability_changes`
    stop_reason: str = ""
    #: the gait class of each point (:mod:`stridemap.gaits.gait_class`)
    gait_classes: list = field(default_factory=list)
    #: where the class changes (a phase appears or vanishes, e.g. the flight between the
    #: stances shrinks to nothing and a double stance opens): dicts index (between points
    #: index and index + 1), before, after
    class_changes: list = field(default_factory=list)

    def __len__(self):
        return len(self.gaits)

    def __repr__(self):
        return (f"Family({self.parameter}: {len(self)} gaits, {self.values.min():.4g} .. "
                f"{self.values.max():.4g}, {len(self.folds)} folds, "
                f"{len(self.stability_changes)} stability changes, {len(self.class_changes)} gait-class changes; "
                f"stop: {self.stop_reason})")


class _Problem:
    """The equations of the slice (:class:`stridemap.gaits.arclength.GaitEquations`) and the
    value of the continuation parameter."""

    def __init__(self, gait, parameter, options):
        model = gait.model
        tr = traits_of(model)
        if gait.return_map.section_name != tr.default_section:
            raise ValueError(f"continue_family: the gait must be on the {tr.default_section!r} section")
        self.model, self.traits, self.options = model, tr, options
        self.P = passive_map(model, gait.touchdown, tr.default_section, **options)
        names, coords = self.P.alpha_names, self.P.coordinates
        known = ["speed", "xd", "energy", *tr.gait_parameters, *model.parameter_names]
        check.choice("parameter", parameter, known)
        if parameter == "xd":
            parameter = "speed"
        self.parameter = parameter
        self.alpha0 = self.P.alpha
        n = self.P.dim
        self.free = [names.index(parameter)] if parameter in names and parameter not in coords else []
        self.speed0 = float(gait.forward_speed)
        fixed = {coords.index(name): (float(value), np.zeros(len(self.free)))
                 for name, value in zip(tr.gait_parameters, gait.touchdown) if name in coords and name != parameter}
        speed = None if parameter in ("speed", "energy") else (self.speed0, np.zeros(len(self.free)))
        D = np.zeros((len(self.alpha0), len(self.free)))
        scale = np.ones(n + len(self.free))
        for j, k in enumerate(self.free):
            D[k, j] = 1.0
            if names[k] not in tr.gait_parameters:
                scale[n + j] = abs(self.alpha0[k])
        base = self.alpha0.copy()
        base[self.free] = 0.0  # the free parameters are the unknowns w themselves
        self.eq = _arclength.GaitEquations(self.P, tr, alpha0=base, D=D, speed=speed,
                                           coordinates=fixed, scale=scale)
        self.n, self.scale = n + len(self.free), scale
        self._coordinate = coords.index(parameter) if parameter in coords else None

    def alpha(self, u):
        return self.eq.alpha(u)

    def energy_gradient(self, z, alpha):
        """dE/dz at a section state, by central differences of the (closed-form)
        energy of the lifted state (the slope of the energy parameter)."""
        P = self._map_at(alpha)
        n = len(z)
        g = np.zeros(n)
        for i in range(n):
            h = 1e-6 * max(1.0, abs(z[i]))
            e = np.zeros(n)
            e[i] = h
            g[i] = (P.energy(z + e) - P.energy(z - e)) / (2 * h)
        return g

    def _map_at(self, alpha):
        if np.array_equal(alpha, self.alpha0):
            return self.P
        nphys = len(self.model.parameter_names)
        phys = dict(zip(self.model.parameter_names, alpha[:nphys]))
        if np.array_equal(alpha[:nphys], self.alpha0[:nphys]):
            m = self.model
        elif hasattr(self.model, "with_parameters"):
            m = self.model.with_parameters(**phys)
        else:
            m = type(self.model)(**phys)
        names = self.P.alpha_names
        td = [alpha[names.index(nm)] if nm in names else np.nan for nm in self.traits.gait_parameters]
        return passive_map(m, td, self.traits.default_section, **self.options)

    def value(self, u):
        z = u[:self.P.dim]
        if self.parameter == "speed":
            return self.eq.forward_speed(z)
        if self.parameter == "energy":
            return float(self._map_at(self.alpha(u)).energy(z))
        if self._coordinate is not None:
            return float(z[self._coordinate])
        return float(u[self.P.dim])

    def value_gradient(self, u):
        n = self.P.dim
        g = np.zeros(self.n)
        if self.parameter == "speed":
            g[:n] = self.eq.speed_gradient(u[:n])
        elif self.parameter == "energy":
            g[:n] = self.energy_gradient(u[:n], self.alpha(u))
        elif self._coordinate is not None:
            g[self._coordinate] = 1.0
        else:
            g[n] = 1.0
        return g

    def describe(self, u, residual):
        P = self._map_at(self.alpha(u))
        return _describe(P, u[:self.P.dim], residual)


def continue_family(gait, parameter, *, span=None, step=0.01, max_step=0.05, min_step=1e-5,
                    max_points=200, direction=1, tol=1e-10, max_corrector=8, rtol=1e-12,
                    atol=1e-12, progress=None, **options):
    """Traces the family of passive gaits through ``gait`` in ``parameter``.

    ``parameter``: ``"speed"`` (gait parameters held), ``"energy"`` (same slice,
    parametrised by the total energy), one of ``gait.model.traits.gait_parameters``
    (e.g. ``"touchdown_posterior"``) or a model parameter such as ``"stiffness"``
    (speed and the other gait parameters held). ``span=(lo, hi)`` stops the trace when the parameter
    leaves the interval; ``direction=+1/-1`` chooses the initial sense of the
    parameter. ``step``/``max_step``/``min_step`` are scaled arclengths (angles in
    rad, speed in m/s, model parameters relative to their value). Every point is
    corrected to ``max |P(z) - z| <= tol``; the map integrates at ``rtol``/``atol``
    (1e-12 by default: the attainable residual of a conservative map is bounded by
    its energy drift, ~rtol per stride). Returns a :class:`Family`.

    Parameters
    ----------
    gait : Gait
        The gait the family passes through.
    parameter : str
        The continuation parameter (above).
    span : tuple of float, optional
        ``(lo, hi)`` in the parameter's units (rad, m/s, J or the model parameter's).
    step, max_step, min_step : float
        Initial, largest and smallest scaled arclength step.
    max_points : int
        Most points of the family.
    direction : {1, -1}
        Initial sense of the parameter.
    tol : float
        Corrector tolerance, max-norm of P(z) - z in section units.
    max_corrector : int
        Newton steps of the corrector per point.
    rtol, atol : float
        Integration tolerances of the map.
    **options
        Further options of :class:`~stridemap.ReturnMap`.
    progress : bool or None, optional
        A bar of the family's points (the start and every continuation step taken, out
        of ``max_points``); None shows it in a terminal or a notebook only
        (docs/progress.md).

    Returns
    -------
    Family
        The points (states, parameter values, eigenvalues), the folds and the stability
        changes.

    Raises
    ------
    TypeError, ValueError
        A bad argument, naming it.
    ConvergenceError
        The corrector fails at the first point.

    Examples
    --------
    >>> import warnings, stridemap as sm
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore", sm.MultipleGaitsWarning)
    ...     g = sm.find_gait(sm.models.Bounding(), forward_speed=1.2, touchdown=(0.20, 0.26))
    >>> fam = sm.continue_family(g, "touchdown_posterior", max_points=5)
    >>> len(fam.values) <= 5
    True
    """
    if not isinstance(gait, Gait):
        raise TypeError(f"gait: expected a stridemap Gait, got {type(gait).__name__}")
    check.choice("direction", direction, (1, -1))
    step, max_step, min_step = (check.positive(n, v) for n, v in
                                (("step", step), ("max_step", max_step), ("min_step", min_step)))
    if not min_step <= step <= max_step:
        raise ValueError(f"step: expected min_step <= step <= max_step, got {min_step:g}, {step:g}, {max_step:g}")
    tol = check.positive("tol", tol)
    max_points = check.count("max_points", max_points, minimum=2)
    max_corrector = check.count("max_corrector", max_corrector)
    if span is not None:
        lo, hi = check.vector("span", span, 2)
        if not lo < hi:
            raise ValueError(f"span: expected (lo, hi) with lo < hi, got {span!r}")
    progress = check_progress(progress)
    options = dict(options, rtol=rtol, atol=atol)
    pb = _Problem(gait, parameter, options)
    u = np.concatenate([gait.z, [pb.alpha0[k] for k in pb.free]])
    # Refine the start to the tolerance of the family.
    u, r, J, _ = _arclength.correct(pb.eq, u, None, None, tol, max_corrector)
    if u is None:
        raise _core.ConvergenceError(f"continue_family: the start gait is not a fixed point to tol={tol}")
    t = _arclength.tangent(J, pb.scale)
    if (pb.value_gradient(u) * pb.scale) @ t * direction < 0:
        t = -t
    points = [(u, r, t, 0.0)]
    h, s, reason = float(step), 0.0, "max_points reached"
    with progress_bar(progress, total=max_points, desc=f"continue_family ({parameter})", unit="point") as bar:
        bar.update(1)
        while len(points) < max_points:
            u0, _, t0, _ = points[-1]
            u_pred = u0 + h * pb.scale * t0
            u1, r1, J1, iterations = _arclength.correct(pb.eq, u_pred, t0, u_pred, tol, max_corrector)
            if u1 is None:
                h /= 2.0
                if h < min_step:
                    reason = f"corrector failed at the minimum step ({r1})"
                    break
                continue
            t1 = _arclength.tangent(J1, pb.scale, t0)
            s += h
            lam = pb.value(u1)
            if span is not None and not (lo <= lam <= hi):
                reason = f"parameter left span at {lam:.6g}"
                break
            points.append((u1, r1, t1, s))
            bar.update(1)
            bar.set_postfix_str(f"{parameter} = {lam:.4g}")
            h = min(1.5 * h, max_step) if iterations <= 3 else h
    return _assemble(pb, points, reason)


def _assemble(pb, points, reason):
    gaits, vals, slopes, ss = [], [], [], []
    for u, r, t, s in points:
        gaits.append(pb.describe(u, r))
        vals.append(pb.value(u))
        slopes.append(float((pb.value_gradient(u) * pb.scale) @ t))
        ss.append(s)
    vals = np.array(vals)
    nontriv = np.array([g.nontrivial_eigenvalues for g in gaits])
    slopes = np.array(slopes)
    folds = []
    for i in range(len(points) - 1):
        if slopes[i] * slopes[i + 1] < 0:
            # quadratic through the three nearest points in s locates the extremum
            j = min(max(i, 1), len(points) - 2)
            sj = np.array(ss[j - 1:j + 2])
            vj = vals[j - 1:j + 2]
            c2, c1, c0 = np.polyfit(sj - sj[1], vj, 2)
            s_star = -c1 / (2 * c2) if c2 != 0 else 0.0
            folds.append(dict(index=i, parameter=float(c0 + c1 * s_star + c2 * s_star ** 2)))
    fam = Family(
        parameter=pb.parameter, values=vals, gaits=gaits, z=np.array([g.z for g in gaits]),
        touchdown=np.array([g.touchdown for g in gaits]), liftoff=np.array([g.liftoff for g in gaits]),
        speed=np.array([g.forward_speed for g in gaits]), energy=np.array([g.energy for g in gaits]),
        period=np.array([g.period for g in gaits]),
        eigenvalues=np.array([g.eigenvalues for g in gaits]), nontrivial=nontriv,
        spectral_radius=np.array([np.max(np.abs(w)) for w in nontriv]),
        abs_det=np.array([g.abs_det for g in gaits]),
        symmetry_residual=np.array([g.symmetry_residual for g in gaits]),
        residual=np.array([g.residual for g in gaits]), arclength=np.array(ss), slope=slopes,
        folds=folds, stability_changes=stability_changes(list(nontriv), vals), stop_reason=reason,
        gait_classes=[g.gait_class for g in gaits],
        class_changes=[dict(index=i, before=a.gait_class, after=b.gait_class)
                       for i, (a, b) in enumerate(zip(gaits, gaits[1:])) if a.gait_class != b.gait_class])
    return fam
