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

from . import _core
from . import _validate as valid
from .continuation import nontrivial_eigenvalues
from .gait import Gait
from .policies import BoundingController
from .return_map import ReturnMap

__all__ = ["RootLocus", "root_locus", "closed_loop_map", "closed_loop_jacobian",
           "perturb_at_energy", "iterate"]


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
