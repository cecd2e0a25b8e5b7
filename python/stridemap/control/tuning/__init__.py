"""Controller tuning over NLopt, on the exact return maps.

:func:`tune` minimises a scalar objective of a few free parameters within bounds with one
NLopt algorithm, run by the C++ core (``_core.minimize``), and returns a
:class:`TuneResult` with the parameters, the objective history and NLopt's return code.

Ready objectives:

- :class:`SpectralRadius`: the closed-loop spectral radius at a gait (its non-trivial
  eigenvalues), as a function of named policy parameters of a :class:`~stridemap.ReturnMap`.
  It is smooth where the dominant eigenvalue is simple, and has a gradient
  (:meth:`SpectralRadius.value_and_gradient`) by the eigenvalue perturbation formula
  d|lambda| = Re(conj(lambda) w^H dA v) / (|lambda| w^H v), with dA/dx_k from central
  differences of the exact Jacobians A = DP (the Jacobians themselves come from the
  variational equations and saltation matrices).
- :func:`worst_case`: the largest of several objectives (a robust spectral radius over
  gaits, speeds or model perturbations). It is not smooth: use a derivative-free
  algorithm, or :func:`minimax`.
- :func:`minimax`: the same robust problem, min_x max_k f_k(x), in its smooth epigraph form
  min_{x,t} t subject to f_k(x) - t <= 0, so that gradient-based algorithms (``LD_SLSQP``,
  ``LD_MMA``) solve it with the exact gradients of each f_k (a :class:`SpectralRadius`'s
  eigenvalue perturbation formula), where a derivative-free method stalls on the kink of
  the max.
- Any Python callable ``f(x) -> float`` (a simulated scenario's peak pitch, say) with a
  derivative-free algorithm.

Robust objectives (a controller tuned on its training cases alone can be brittle off them):

- :class:`Scenarios`: ``x -> aggregate_s f(x, s)`` over a training set of scenarios (starts,
  model errors, ... : any labels that ``f`` understands), with the worst case (``"max"``),
  a quantile or the mean as the aggregate, and a held-out set that the tuner never sees:
  :func:`tune` evaluates it at the result and reports it apart (``TuneResult.training``,
  ``TuneResult.held_out``, each a :class:`ScenarioReport`).
- :func:`trajectory_peak`: the largest value of a state (pitch, say) or of any function of
  the dense trajectory over some strides, sampled every ``dense_dt`` and at every event,
  as well as at the sections: the peak between two apexes, which the apex value misses.
- :class:`BasinFraction`: the basin-size objective, ``x -> 1 - (the sampled fraction of
  perturbed starts that converge)`` for the closed loop of a stride controller built from
  x, iterated in batch (:func:`stridemap.basin.iterate`). The perturbations are drawn once
  (a fixed seed), so the objective is a deterministic function of x.

Algorithms are NLopt's names: derivative-free ``"LN_BOBYQA"`` (default), ``"LN_COBYLA"``,
``"LN_NELDERMEAD"``, ``"LN_SBPLX"``, global ``"GN_DIRECT_L"``, ``"GN_CRS2_LM"``,
``"GN_ISRES"``; with gradients ``"LD_MMA"``, ``"LD_SLSQP"``, ``"LD_LBFGS"``, ... An ``LD_``
algorithm needs ``gradient=``.

Failed strides: a :class:`~stridemap.StrideError` (or a fixed point's
:class:`~stridemap.ConvergenceError`) raised by the objective at a trial point makes that
point infeasible, not a crash. :func:`tune` evaluates ``x0`` first (the reference of the
failed points; algorithms that start elsewhere, such as DIRECT, then take one evaluation
more, which is not in ``history``). A failed trial point gets ``penalty`` when one is set
(it must be worse than the objective at x0), and otherwise the worst value seen so far
plus its magnitude plus 1 (so it is never preferred), with a zero gradient; the count is
``TuneResult.failures``. A failure at ``x0`` itself raises a ``ValueError`` naming x0
(without a penalty there is nothing to compare it with). Every other exception stops
NLopt and is re-raised as it was.

An objective must return a finite real number (with ``gradient=True``, a pair
``(value, gradient)`` with ``len(x)`` finite gradient entries): anything else (an array,
None, a string, a complex number, NaN) is an error in the objective, named as such.
``x0`` must lie within the bounds (it is not moved into them).

NLopt's return codes (``TuneResult.code``): 1 success, 2 stopval reached, 3 ftol reached,
4 xtol reached, 5 maximum evaluations reached, 6 maximum time reached, -4 roundoff limited
(the best point is still returned). Codes -1 (failure) and -3 (out of memory) raise
:class:`~stridemap.ConvergenceError`; -2 (invalid arguments) a ``ValueError``; an exception
raised by the objective stops NLopt and is re-raised as it was.
"""
from .optimizer import TuneResult, algorithms, minimax, tune
from .objectives import SpectralRadius, worst_case
from .robust import BasinFraction, ScenarioReport, Scenarios, trajectory_peak

__all__ = ["tune", "minimax", "TuneResult", "SpectralRadius", "worst_case", "algorithms", "Scenarios",
           "ScenarioReport", "trajectory_peak", "BasinFraction"]
