"""Closed loops of the seed-003 controllers: root locus (Fig 6), energy-preserving
perturbations and their discrete evolution (Fig 5), disturbance responses (Fig 7).

Root locus of the symmetric touchdown policy (eqs 32-33).

At a symmetric gait the closed-loop stride under (32)-(33) is the gait's own stride
for every gain c (the correction c (gamma_p_lo_bar - gamma_p_lo) vanishes on it), so
only the linearisation depends on c, and it does so affinely: a perturbation
reaches the anterior touchdown angle through d gamma_a = -c d gamma_p_lo at the
posterior liftoff, and everything after that event is linear in it. Hence

    DP(c) = DP(0) + c (DP(1) - DP(0)),

two exact Jacobians from the core give the whole locus (``check=True`` verifies the
affinity against a third, direct evaluation). Two eigenvalues stay at 1 for every c:
energy is conserved, and the symmetric gaits of the same energy form a family (its
tangent is a fixed direction). The other three, ``nontrivial``, decide stability
within the energy level.
"""
from dataclasses import dataclass

import numpy as np

from ... import _core
from ..._util import validate as valid
from ...gaits.continuation import nontrivial_eigenvalues
from ...gaits.gait import Gait
from ...gaits.search import find_gait
from ...policies import BoundingController
from ...maps.return_map import ReturnMap
from ...control.stride_lqr import StrideLqr
from ...control.tuning import BasinFraction, Scenarios, tune

__all__ = ["RootLocus", "root_locus", "closed_loop_map", "closed_loop_jacobian",
           "perturb_at_energy", "iterate", "GAMMA_A_020_REQUESTS", "gamma_a_020_gaits", "StrideLqrDesign",
           "basin_objective", "ROBUST_NAMES", "ROBUST_INPUTS", "ROBUST_START", "ROBUST_X", "ROBUST_BOUNDS",
           "robust_designs", "tune_basin"]


@dataclass
class RootLocus:
    """Eigenvalues of the closed-loop linearisation over the gains ``c``."""

    gait: Gait
    c: np.ndarray              #: gains
    eigenvalues: np.ndarray    #: (n, 5), by decreasing modulus
    nontrivial: np.ndarray     #: (n, 3): without the two structural unit eigenvalues
    spectral_radius: np.ndarray  #: of the non-trivial eigenvalues, per c
    abs_det: np.ndarray        #: |det DP(c)| (eq. 34 predicts |c|)
    affinity_error: float = float("nan")  #: max |DP(c*) - (DP(0) + c* M)| if checked

    def stabilising(self, margin=1e-8):
        """The gains whose non-trivial eigenvalues all lie inside the unit circle, by at
        least ``margin``. The default is above the eigenvalues' computational error (about
        1e-10 at rtol = 1e-12), so that a marginal gain is not counted by rounding: at
        |c| = 1, |det DP| = 1 (eq. 34) forces a spectral radius of at least 1, and the
        computed one comes out 1 -+ 1e-11."""
        margin = valid.nonnegative("margin", margin)
        return self.c[self.spectral_radius < 1.0 - margin]

    def best(self):
        """(c, spectral radius) minimising the non-trivial spectral radius."""
        i = int(np.argmin(self.spectral_radius))
        return float(self.c[i]), float(self.spectral_radius[i])


def closed_loop_map(gait, c, K=0.0, K_vel=0.0, **options):
    """The anterior-touchdown return map under the seed-003 controller about ``gait``:
    (32)-(33) with gain ``c``, the energy controller (35) with ``K`` and the velocity
    feedback (36) with ``K_vel`` (as printed in the seed: gamma_p = -gamma_a_lo +
    K_vel (xd_bar - xd))."""
    policy = BoundingController(gait, c, K, K_vel)
    return ReturnMap(gait.model, policy, "anterior_touchdown", **options)


def _return_map(return_map):
    if not isinstance(return_map, ReturnMap):
        raise TypeError(f"return_map: expected a stridemap ReturnMap, got {type(return_map).__name__}")
    return return_map


def closed_loop_jacobian(gait, c, K=0.0, K_vel=0.0, **options):
    """Exact DP at ``gait`` under the seed-003 controller (32)-(33), (35), (36)."""
    return closed_loop_map(gait, c, K, K_vel, **options).jacobian(gait.z)[1]


def perturb_at_energy(return_map, z, dz, adjust="xd"):
    """``z + dz`` with the coordinate ``adjust`` then re-solved so that the total
    energy equals that of ``z`` (an energy-preserving perturbation, Fig 5). For
    ``adjust`` in {"xd", "yd", "thetad"} the energy is quadratic in it and the root
    of the same sign as in z is taken."""
    _return_map(return_map)
    z = valid.vector("z", z, return_map.dim)
    z1 = z + valid.vector("dz", dz, return_map.dim)
    coords = return_map.coordinates
    valid.choice("adjust", adjust, [c for c in ("xd", "yd", "thetad") if c in coords])
    i = coords.index(adjust)
    E0 = return_map.energy(z)
    # E(v) = a v^2 + b with a from two evaluations
    z1[i] = 0.0
    b = return_map.energy(z1)
    z1[i] = 1.0
    a = return_map.energy(z1) - b
    if (E0 - b) / a < 0:
        raise ValueError("dz: the perturbation raises the energy above the gait's at any value of " + adjust)
    z1[i] = np.sign(z[i] if z[i] != 0 else 1.0) * np.sqrt((E0 - b) / a)
    return z1


def iterate(return_map, z0, strides):
    """The discrete evolution z_0, z_1 = P(z_0), ... over ``strides`` strides. Stops
    early at a failed stride; returns ``(Z, error)`` with Z of shape (n + 1, dim) and the
    failure (a :class:`~stridemap.StrideError`) or None."""
    _return_map(return_map)
    Z = [valid.vector("z0", z0, return_map.dim)]
    for _ in range(valid.count("strides", strides, minimum=0)):
        try:
            Z.append(return_map(Z[-1]))
        except _core.StrideError as err:
            return np.array(Z), err
    return np.array(Z), None


def root_locus(gait, c=None, *, check=True, rtol=1e-11, atol=1e-11, **options):
    """Eigenvalues of DP(c) for the gains ``c`` (default 301 values in [-1.5, 1.5]).

    Returns a :class:`RootLocus`; ``nontrivial`` drops, per c, the two eigenvalues
    closest to 1 (energy and the family of symmetric gaits).
    """
    if not isinstance(gait, Gait) or not isinstance(gait.model, _core.Bounding):
        raise TypeError(f"gait: expected a Gait of sm.models.Bounding, got {gait!r}")
    c = np.linspace(-1.5, 1.5, 301) if c is None else valid.array("c", np.atleast_1d(c) if np.ndim(c) == 0 else c,
                                                                  ndim=1)
    if len(c) == 0:
        raise ValueError("c: expected at least one gain")
    check = valid.flag("check", check)
    opts = dict(options, rtol=rtol, atol=atol)
    A0 = closed_loop_jacobian(gait, 0.0, **opts)
    M = closed_loop_jacobian(gait, 1.0, **opts) - A0
    err = float("nan")
    if check:
        cs = 0.37
        err = float(np.max(np.abs(closed_loop_jacobian(gait, cs, **opts) - (A0 + cs * M))))
    ev = []
    for ci in c:
        w = np.linalg.eigvals(A0 + ci * M)
        ev.append(w[np.argsort(-np.abs(w), kind="stable")])
    ev = np.array(ev)
    nt = np.array([nontrivial_eigenvalues(w, trivial=(1.0, 1.0)) for w in ev])
    return RootLocus(gait=gait, c=c, eigenvalues=ev, nontrivial=nt,
                     spectral_radius=np.max(np.abs(nt), axis=1),
                     abs_det=np.abs(np.array([np.linalg.det(A0 + ci * M) for ci in c])),
                     affinity_error=err)


# --- the stride LQR over (32)-(36) at the gamma_a = 0.20 gaits (notebook 07) ----------------------

#: The gamma_a = 0.20 passive gaits of seed 003 at 1.0-1.3 m/s that no gain c of (32)-(33)
#: stabilises (notebook 01): (forward speed in m/s, posterior touchdown angle in rad, solved for).
GAMMA_A_020_REQUESTS = ((1.0, 0.20631700925641652), (1.1, 0.23488617850156576),
                        (1.2, 0.26002687687946846), (1.3, 0.2796448023480489))


def gamma_a_020_gaits(model=None):
    """The four gaits of :data:`GAMMA_A_020_REQUESTS` (``find_gait`` on ``model``, default
    ``sm.models.Bounding()``)."""
    if model is None:
        model = _core.Bounding()
    if not isinstance(model, _core.Bounding):
        raise TypeError(f"model: expected a sm.models.Bounding, got {type(model).__name__}")
    return [find_gait(model, forward_speed=v, touchdown=(0.20, gp)) for v, gp in GAMMA_A_020_REQUESTS]


class StrideLqrDesign:
    """The stride LQR of notebook 07 over (32)-(36) at a bounding ``gait``, as a function of
    a parameter vector x over ``names``:

    - ``"K"``, ``"K_vel"``: the gains of (35) and (36); ``"c"``: the gain of (32)-(33);
    - ``"log10_q_<coordinate>"`` (coordinates y, theta, xd, yd, thetad): log10 of the LQR
      state weights (Q diagonal, default 1); ``"log10_r"``: log10 of the input weight (R =
      10**x I, default I).

    The other names keep ``fixed`` (default: c = 0.5, K = 0.05, K_vel = -0.05, the weights
    1: notebook 07's untuned controller). ``inputs`` are the policy parameters the LQR sets
    (default the nominal anterior touchdown angle ``gamma_a_td_bar``).
    :meth:`controller` raises ConvergenceError when (A, B) is not stabilisable.
    """

    #: The names a design may tune, and their defaults.
    DEFAULTS = {"c": 0.5, "K": 0.05, "K_vel": -0.05, "log10_q_y": 0.0, "log10_q_theta": 0.0, "log10_q_xd": 0.0,
                "log10_q_yd": 0.0, "log10_q_thetad": 0.0, "log10_r": 0.0}

    def __init__(self, gait, names=("K", "K_vel"), *, inputs=("gamma_a_td_bar",), fixed=None):
        if not isinstance(gait, Gait) or not isinstance(gait.model, _core.Bounding):
            raise TypeError(f"gait: expected a Gait of sm.models.Bounding, got {gait!r}")
        self.gait = gait
        if isinstance(names, str):
            names = (names,)
        self.names = tuple(valid.choice("names", n, tuple(self.DEFAULTS)) for n in names)
        if len(set(self.names)) != len(self.names):
            raise ValueError(f"names: expected distinct names, got {list(self.names)}")
        if isinstance(inputs, str):
            raise TypeError(f"inputs: expected a list of parameter names, got {inputs!r}")
        self.inputs = list(inputs)
        fixed = {} if fixed is None else dict(fixed)
        for k in fixed:
            valid.choice("fixed", k, tuple(self.DEFAULTS))
        self.fixed = {**self.DEFAULTS, **{k: valid.finite(k, v) for k, v in fixed.items()}}

    def values(self, x):
        """``{name: value}`` of every parameter at x."""
        x = valid.vector("x", x, len(self.names))
        return {**self.fixed, **dict(zip(self.names, (float(v) for v in x)))}

    def controller(self, x):
        """The :class:`~stridemap.StrideLqr` of x at the gait."""
        v = self.values(x)
        P = ReturnMap(self.gait.model, BoundingController(self.gait, v["c"], v["K"], v["K_vel"]))
        q = 10.0 ** np.array([v["log10_q_" + c] for c in ("y", "theta", "xd", "yd", "thetad")])
        return StrideLqr(P, self.gait.z, inputs=self.inputs, Q=np.diag(q),
                         R=10.0 ** v["log10_r"] * np.eye(len(self.inputs)))


def basin_objective(designs, scale=1e-3, *, samples=200, distribution="box", radius_bound=0.8,
                    radius_weight=10.0, held_out_samples=None, held_out_seed=1, seed=0, max_strides=200,
                    threads=None):
    """The basin-size objective of the Scout II demonstration: a
    :class:`~stridemap.tuning.Scenarios` over the designs (one per gait, :class:`StrideLqrDesign`)
    whose value for a design is ``1 - (fraction of the sampled starts z* + scale u that
    converge)`` (:class:`~stridemap.tuning.BasinFraction`, ``samples`` draws of u from
    ``seed``) plus ``radius_weight`` times the closed loop's spectral radius above
    ``radius_bound``; the aggregate is the worst design. The held-out set is the same
    designs with ``held_out_samples`` (default ``samples``) other draws (``held_out_seed``).
    A design without a stabilising LQR fails (an infeasible point of ``sm.tune``). The
    details of each scenario hold the fraction and the radius."""
    designs = list(designs)
    if not designs or not all(isinstance(d, StrideLqrDesign) for d in designs):
        raise TypeError("designs: expected a list of closed_loop.StrideLqrDesign")
    radius_bound = valid.positive("radius_bound", radius_bound)
    radius_weight = valid.nonnegative("radius_weight", radius_weight)
    held_out_samples = samples if held_out_samples is None else held_out_samples
    train = [BasinFraction(d.controller, scale, samples=samples, distribution=distribution, seed=seed,
                           max_strides=max_strides, threads=threads) for d in designs]
    held = [BasinFraction(d.controller, scale, samples=held_out_samples, distribution=distribution,
                          seed=held_out_seed, max_strides=max_strides, threads=threads) for d in designs]

    def f(x, scenario):
        which, i = scenario
        b = (train if which == "training" else held)[i]
        frac = b.fraction(x)
        rho = designs[i].controller(x).spectral_radius
        return (1.0 - frac) + radius_weight * max(0.0, rho - radius_bound), dict(fraction=frac, radius=rho)
    return Scenarios(f, [("training", i) for i in range(len(designs))],
                     held_out=[("held_out", i) for i in range(len(designs))])


#: The robust stride LQR of the Scout II demonstration (docs/tuning.md): the names of x ...
ROBUST_NAMES = ("c", "K", "K_vel", "log10_q_y", "log10_q_theta", "log10_q_xd", "log10_q_yd", "log10_q_thetad",
                "log10_r")
#: ... its inputs: the nominal anterior touchdown angle, and the nominal speed of (36) and the
#: nominal energy of (35), which act within the stride (the posterior touchdown angle and the
#: stance torques) ...
ROBUST_INPUTS = ("gamma_a_td_bar", "xd_bar", "energy_bar")
#: ... where :func:`tune_basin` starts: (c, K, K_vel) = (0.5, 0.45, -0.588) and the weights of
#: a first BOBYQA stage on the inputs (gamma_a_td_bar, xd_bar) (the worst peak transient gain
#: max_k |A^k|, then the basin at 1e-3) ...
ROBUST_START = (0.5, 0.45, -0.5875893338457017, 0.40276044660526783, 2.142900990662247, 0.47227716194940034,
                0.015752648159268152, 0.5984736239173455, -1.5194607304735654)
#: ... and the tuned x: ``tune_basin()`` (BOBYQA, code 4 after 101 evaluations): the worst
#: of the four gaits' sampled fractions of box perturbations of 2e-3 that converge, 0.775.
ROBUST_X = (0.4689084277813714, 0.454548363273693, -0.577084253287502, 0.3896408680591182, 1.946728105889575,
            0.4710764863162067, 1.0456692792005204, 0.6442705685108879, -1.3057135572390097)


def robust_designs(gaits=None):
    """The :class:`StrideLqrDesign` of the robust demonstration at each gait (default
    :func:`gamma_a_020_gaits`)."""
    gaits = gamma_a_020_gaits() if gaits is None else list(gaits)
    return [StrideLqrDesign(g, ROBUST_NAMES, inputs=ROBUST_INPUTS) for g in gaits]


#: The box of :func:`tune_basin`: c, K (in [0, 0.5]), K_vel, and the log10 weights.
ROBUST_BOUNDS = ((-1.5, 1.5), (0.0, 0.5), (-1.0, 0.0)) + ((-3.0, 3.0),) * 6


def tune_basin(designs=None, *, x0=ROBUST_START, scale=2e-3, samples=200, max_evaluations=150, **kwargs):
    """Tunes the robust stride LQR for the basin: BOBYQA on :func:`basin_objective` (box
    perturbations of ``scale``, larger than the claim's 1e-3 so that the sampled fraction
    still varies) from ``x0`` within :data:`ROBUST_BOUNDS`. Returns the TuneResult (its
    ``held_out``: 1000 other draws per gait)."""
    designs = robust_designs() if designs is None else designs
    obj = basin_objective(designs, scale, samples=samples, held_out_samples=1000, **kwargs)
    return tune(obj, x0, ROBUST_BOUNDS, max_evaluations=max_evaluations,
                initial_step=[0.1, 0.05, 0.1] + [0.5] * 6)
