"""Basins of attraction of closed-loop return maps (the method of seed 002, section 3.4).

Two estimates of the basin of attraction (BoA) of a stabilised fixed point z* of a
closed-loop return map F(z) = P(z, alpha(z)):

- :func:`sos_estimate`: a sum-of-squares (SOS) certificate (3.22) on the second-order
  Taylor model (:func:`taylor_model`) ``f(dx) = A dx + 1/2 H[dx, dx]``: a quadratic
  Lyapunov function ``V(dx) = dx' S dx`` and the largest ``rho`` such that
  ``{V <= rho}`` lies in ``{V(f(dx)) - V(dx) <= -eps |dx|^2}``, certified by a SOS
  multiplier ``s(dx) = dx' M dx``:
  ``-(V(f(dx)) - V(dx) + eps |dx|^2) - s(dx) (rho - V(dx))`` is SOS.
  Alternating rho-steps (bisection on rho, V fixed) and V-steps (s and rho fixed, V
  re-optimised) as in section 3.4. cvxpy with Clarabel (or SCS). Optional quadratic
  domain constraints (:class:`QuadraticConstraint`) must hold on the whole set (for the
  Minitaur, :func:`stridemap.studies.minitaur.touchdown_clearance`: a stride that starts
  with the anterior hip below its touchdown height falls, which the smooth Taylor model
  cannot see).
- :func:`sampling_estimate`: the true closed-loop map iterated in the core's parallel
  batch from many initial states; the converged set and the largest sublevel set of V
  inside it. This is the ground truth the SOS set is held to.

Deltas ``dx = z - z*`` are in the section coordinates of the map; ``|dx|`` is the
Euclidean norm in those units, as in (3.22).

Then :func:`transition_matrix`: which fixed point lies in which other's estimated basin.
The closed loop is a :class:`stridemap.maps.ClosedLoop` (or any stride controller with a
linear law: ``P``, ``z_star``, ``K``, ``columns``, ``r``).

The Minitaur thesis' controllers, Table 4.4, Appendix B and the simulated transitions are
the study :mod:`stridemap.studies.minitaur`; their old names here still work, with a
``DeprecationWarning``.

Quick start::

    import stridemap as sm
    from stridemap import basin
    from stridemap.studies import minitaur
    C = minitaur.table_controller(2.25)         # DLQR (alpha_3) at the Table 4.2 gait
    T = basin.taylor_model(C)                   # A, H, with the FD step verified
    est = basin.sos_estimate(T)                 # V = dx' S dx <= rho, as in the thesis
    smp = basin.sampling_estimate(C, est.S, 8 * est.rho, samples=200)
"""
from ..._util.deprecation import moved
from ...maps.closed_loop import ClosedLoop
from .taylor import TaylorModel, taylor_model
from .constraints import QuadraticConstraint, quadratic_constraint
from .sampling import SamplingEstimate, iterate, sample_ellipsoid, sampling_estimate
from .sos import SosEstimate, sos_estimate
from .transitions import plot_transition_matrix, transition_matrix

__all__ = [
    "ClosedLoop", "TaylorModel", "taylor_model", "SosEstimate", "sos_estimate",
    "QuadraticConstraint", "quadratic_constraint", "SamplingEstimate", "sampling_estimate",
    "sample_ellipsoid", "transition_matrix", "plot_transition_matrix", "iterate",
]

#: The names of the Minitaur study that lived here before the package had rooms.
__getattr__ = moved("stridemap.basin", {name: "stridemap.studies.minitaur:" + name for name in (
    "touchdown_clearance", "TransitionResult", "transition_simulation", "simulated_transition_matrix",
    "table_controller", "minitaur_estimate", "TABLE_4_2_SPEEDS", "APPENDIX_B", "appendix_b_quadratic",
    "TABLE_4_4")})
