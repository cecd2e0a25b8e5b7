"""Families of passive gaits by pseudo-arclength continuation.

Passive bounding gaits of the model of seed 003 (Table I) form a three-parameter
family: forward speed (or energy) and the two touchdown angles. Every member found
by this library is G-symmetric (seed 003, eq. 16) to integration accuracy, i.e. its
posterior touchdown angle equals minus the anterior liftoff angle (25) and vice versa;
the symmetry residual is recorded at every point so this stays a measured fact.
:func:`continue_family` traces a one-parameter slice of that family: vary one of
``"speed"``, ``"energy"``, ``"touchdown_anterior"``, ``"touchdown_posterior"`` or a
physical parameter of the model (``"stiffness"``, ...), holding the others.

Method (Keller's pseudo-arclength continuation). Unknowns ``u = (z, a)``: the
section state and the free parameter, if any. Equations: the fixed-point
residual ``P(z, a) - z`` projected on the orthogonal complement of the energy
gradient (the map conserves energy, so the residual along the gradient is
redundant; its vanishing follows from the other four components to first order),
and ``xd = const`` when a touchdown angle or a model parameter varies. This gives
one equation fewer than unknowns: a curve. Its tangent is the null vector of the
exact Jacobian (variational equations of the core, ``dP/dz`` and ``dP/dalpha``);
each step predicts along the tangent and corrects by Newton's method on the
equations plus the arclength condition, so the curve is followed through folds.

Along the curve the linear stability of every gait is the spectrum of the passive
map ``dP/dz``. Two of its eigenvalues are structural: 1 (energy conservation; the
family itself) and 0 (the section is a level set of the touchdown guard); the
other three decide stability. Folds are sign changes of d(parameter)/ds, and a
stability change is a change in the number of non-trivial eigenvalues outside the
unit circle, classified by the eigenvalue closest to the circle: "real +1",
"real -1" or "complex pair".
"""
from dataclasses import dataclass, field

import numpy as np

from . import _core
from . import _validate as check
from .gait import Gait, _describe
from .policies import FixedTouchdown
from .return_map import ReturnMap

__all__ = ["Family", "continue_family", "nontrivial_eigenvalues", "stability_changes"]

_ANGLES = ("touchdown_anterior", "touchdown_posterior")


def nontrivial_eigenvalues(eigenvalues, trivial=(1.0, 0.0)):
    """The eigenvalues left after removing, for each value in ``trivial``, the one
    closest to it (for a passive bounding gait: 1 from energy, 0 from the section)."""
    w = list(np.asarray(eigenvalues, dtype=complex))
    for t in trivial:
        if not w:
            break
        w.pop(int(np.argmin([abs(x - t) for x in w])))
    return np.array(w)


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
    z: np.ndarray                  #: fixed points, (N, 5)
    touchdown: np.ndarray          #: (N, 2) anterior, posterior touchdown angles, rad
    liftoff: np.ndarray            #: (N, 2) liftoff angles, rad
    speed: np.ndarray              #: forward speed at anterior touchdown, m/s
    energy: np.ndarray             #: total energy, J
    period: np.ndarray             #: stride period, s
    eigenvalues: np.ndarray        #: (N, 5) of dP/dz, by decreasing modulus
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

    def __len__(self):
        return len(self.gaits)

    def __repr__(self):
        return (f"Family({self.parameter}: {len(self)} gaits, {self.values.min():.4g} .. "
                f"{self.values.max():.4g}, {len(self.folds)} folds, "
                f"{len(self.stability_changes)} stability changes; stop: {self.stop_reason})")


class _Problem:
    """Equations of the slice and their exact Jacobian."""

    def __init__(self, gait, parameter, options):
        model = gait.model
        if not isinstance(model, _core.Bounding):
            raise TypeError("continue_family: the gait must be a gait of sm.models.Bounding")
        if gait.return_map.section_name != "anterior_touchdown":
            raise ValueError("continue_family: the gait must be on the 'anterior_touchdown' section")
        self.model = model
        self.options = options
        ga, gp = (float(a) for a in gait.touchdown)
        self.P = ReturnMap(model, FixedTouchdown(anterior=ga, posterior=gp), "anterior_touchdown",
                           **options)
        names = self.P.alpha_names
        known = ["speed", "xd", "energy", *_ANGLES, *model.parameter_names]
        check.choice("parameter", parameter, known)
        if parameter == "xd":
            parameter = "speed"
        self.parameter = parameter
        self.alpha0 = self.P.alpha
        self.free = [] if parameter in ("speed", "energy") else [names.index(parameter)]
        self.fix_speed = bool(self.free)
        self.speed0 = float(gait.z[2])
        n = 5 + len(self.free)
        self.n = n
        self.scale = np.ones(n)
        for j, k in enumerate(self.free):
            if names[k] not in _ANGLES:
                self.scale[5 + j] = abs(self.alpha0[k])

    def alpha(self, u):
        a = self.alpha0.copy()
        for j, k in enumerate(self.free):
            a[k] = u[5 + j]
        return a

    def energy_gradient(self, z, alpha):
        """dE/dz at a section state, by central differences of the (closed-form)
        energy of the lifted state; used only to choose the projection basis and
        for the slope of the energy parameter."""
        P = self._map_at(alpha)
        g = np.zeros(5)
        for i in range(5):
            h = 1e-6 * max(1.0, abs(z[i]))
            e = np.zeros(5)
            e[i] = h
            g[i] = (P.energy(z + e) - P.energy(z - e)) / (2 * h)
        return g

    def _map_at(self, alpha):
        if np.array_equal(alpha, self.alpha0):
            return self.P
        phys = dict(zip(self.model.parameter_names, alpha[:6]))
        m = type(self.model)(**phys)
        names = self.P.alpha_names
        pol = FixedTouchdown(anterior=alpha[names.index("touchdown_anterior")],
                             posterior=alpha[names.index("touchdown_posterior")])
        return ReturnMap(m, pol, "anterior_touchdown", **self.options)

    def value(self, u):
        if self.parameter == "speed":
            return float(u[2])
        if self.parameter == "energy":
            return float(self._map_at(self.alpha(u)).energy(u[:5]))
        return float(u[5])

    def value_gradient(self, u):
        g = np.zeros(self.n)
        if self.parameter == "speed":
            g[2] = 1.0
        elif self.parameter == "energy":
            g[:5] = self.energy_gradient(u[:5], self.alpha(u))
        else:
            g[5] = 1.0
        return g

    def basis(self, u):
        """Orthonormal basis (5, 4) of the complement of the energy gradient."""
        g = self.energy_gradient(u[:5], self.alpha(u))
        q, _ = np.linalg.qr(np.column_stack([g, np.eye(5)]))
        return q[:, 1:5]

    def residual(self, u, Q):
        """(F, dF/du, P(z) - z) with F = [Q^T (P - z); xd - xd0]."""
        z = u[:5]
        z1, A, B = self.P.parameter_jacobian(z, self.alpha(u))
        r = z1 - z
        rows = [Q.T @ r]
        J = np.zeros((4 + int(self.fix_speed), self.n))
        J[:4, :5] = Q.T @ (A - np.eye(5))
        for j, k in enumerate(self.free):
            J[:4, 5 + j] = Q.T @ B[:, k]
        if self.fix_speed:
            rows.append([z[2] - self.speed0])
            J[4, 2] = 1.0
        return np.concatenate(rows), J, r

    def describe(self, u, residual):
        P = self._map_at(self.alpha(u))
        return _describe(P, u[:5], residual)


def _tangent(J, scale, previous=None):
    """Unit null vector of J (rows < columns) in scaled variables, oriented like
    ``previous``."""
    Js = J * scale
    _, _, vt = np.linalg.svd(Js)
    t = vt[-1]
    if previous is not None and t @ previous < 0:
        t = -t
    return t


def continue_family(gait, parameter, *, span=None, step=0.01, max_step=0.05, min_step=1e-5,
                    max_points=200, direction=1, tol=1e-10, max_corrector=8, rtol=1e-12,
                    atol=1e-12, **options):
    """Traces the family of passive bounding gaits through ``gait`` in ``parameter``.

    ``parameter``: ``"speed"`` (touchdown angles held), ``"energy"`` (same slice,
    parametrised by the total energy), ``"touchdown_anterior"``,
    ``"touchdown_posterior"`` or a model parameter such as ``"stiffness"`` (speed
    and the other angles held). ``span=(lo, hi)`` stops the trace when the parameter
    leaves the interval; ``direction=+1/-1`` chooses the initial sense of the
    parameter. ``step``/``max_step``/``min_step`` are scaled arclengths (angles in
    rad, speed in m/s, model parameters relative to their value). Every point is
    corrected to ``max |P(z) - z| <= tol``; the map integrates at ``rtol``/``atol``
    (1e-12 by default: the attainable residual of a conservative map is bounded by
    its energy drift, ~rtol per stride). Returns a :class:`Family`.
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
    options = dict(options, rtol=rtol, atol=atol)
    pb = _Problem(gait, parameter, options)
    u = np.concatenate([gait.z, [pb.alpha0[k] for k in pb.free]])
    # Refine the start to the tolerance of the family.
    u, r, J, _ = _correct(pb, u, None, None, tol, max_corrector)
    if u is None:
        raise _core.ConvergenceError(f"continue_family: the start gait is not a fixed point to tol={tol}")
    t = _tangent(J, pb.scale)
    if (pb.value_gradient(u) * pb.scale) @ t * direction < 0:
        t = -t
    points = [(u, r, t, 0.0)]
    h, s, reason = float(step), 0.0, "max_points reached"
    while len(points) < max_points:
        u0, _, t0, _ = points[-1]
        u_pred = u0 + h * pb.scale * t0
        u1, r1, J1, iterations = _correct(pb, u_pred, t0, u_pred, tol, max_corrector)
        if u1 is None:
            h /= 2.0
            if h < min_step:
                reason = f"corrector failed at the minimum step ({r1})"
                break
            continue
        t1 = _tangent(J1, pb.scale, t0)
        s += h
        lam = pb.value(u1)
        if span is not None and not (lo <= lam <= hi):
            reason = f"parameter left span at {lam:.6g}"
            break
        points.append((u1, r1, t1, s))
        h = min(1.5 * h, max_step) if iterations <= 3 else h
    return _assemble(pb, points, reason)


def _correct(pb, u, t, u_pred, tol, max_iter):
    """Newton's method on [F(u); t . (u - u_pred)/scale] = 0. Returns (u, max|P(z)-z|, dF/du,
    iterations) or (None, message, None, None)."""
    Q = pb.basis(u)
    for it in range(max_iter + 1):
        try:
            F, J, r = pb.residual(u, Q)
        except (_core.StrideError, ValueError) as err:
            return None, f"stride failed: {err}", None, None
        res = float(np.max(np.abs(r)))
        if not np.all(np.isfinite(F)):
            return None, "non-finite residual", None, None
        if res <= tol and np.max(np.abs(F)) <= tol:
            return u, res, J, it
        if it == max_iter:
            break
        if t is None:
            du = np.linalg.lstsq(J * pb.scale, -F, rcond=None)[0] * pb.scale
        else:
            M = np.vstack([J * pb.scale, t])
            rhs = np.concatenate([-F, [-(t @ ((u - u_pred) / pb.scale))]])
            du = np.linalg.solve(M, rhs) * pb.scale
        u = u + du
        if not (0.0 < u[0] + pb.alpha(u)[2] * np.sin(u[1]) < pb.alpha(u)[3]):
            return None, "left the touchdown section", None, None
    return None, f"no convergence (max |P(z) - z| = {res:.3g})", None, None


def _assemble(pb, points, reason):
    gaits, vals, slopes, ss = [], [], [], []
    for u, r, t, s in points:
        gaits.append(pb.describe(u, r))
        vals.append(pb.value(u))
        slopes.append(float((pb.value_gradient(u) * pb.scale) @ t))
        ss.append(s)
    vals = np.array(vals)
    nontriv = np.array([nontrivial_eigenvalues(g.eigenvalues) for g in gaits])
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
        folds=folds, stability_changes=stability_changes(list(nontriv), vals), stop_reason=reason)
    return fam
