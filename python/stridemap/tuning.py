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
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np
from scipy.linalg import solve_discrete_lyapunov

from . import _core
from . import _validate as check
from . import basin
from .gait import fixed_point
from .return_map import ReturnMap

__all__ = ["tune", "minimax", "TuneResult", "SpectralRadius", "worst_case", "algorithms", "Scenarios",
           "ScenarioReport", "trajectory_peak", "BasinFraction"]


@dataclass
class TuneResult:
    """Result of :func:`tune`."""

    x: np.ndarray            #: the best parameters found
    fun: float               #: the objective there
    code: int                #: NLopt's return code (see the module docstring)
    message: str             #: what the code means
    evaluations: int         #: objective evaluations
    history: np.ndarray      #: the objective at every evaluation, in order
    history_x: np.ndarray    #: the parameters of every evaluation, (evaluations, n)
    algorithm: str
    eigenvalues: np.ndarray = None   #: closed-loop eigenvalues at x, for a SpectralRadius objective
    failures: int = 0        #: trial points where a stride failed (made infeasible)
    max_constraint: float = 0.0   #: max_i c_i(x) at x (0 without constraints; <= 0 is feasible)
    values: np.ndarray = None     #: for :func:`minimax`: each f_k at x
    #: for a :class:`Scenarios` objective: its training set at x, scenario by scenario
    training: "ScenarioReport" = None
    #: for a :class:`Scenarios` objective with a held-out set: that set at x (never seen
    #: by the tuner)
    held_out: "ScenarioReport" = None

    @property
    def success(self):
        """Whether NLopt reported success (codes 1-6) rather than roundoff limitation."""
        return self.code > 0


def algorithms():
    """NLopt's algorithm names in this build."""
    return list(_core.minimize_algorithms())


#: The exceptions that make a trial point infeasible (a failed stride, a fixed point not found).
_TRIAL_FAILURES = (_core.StrideError, _core.ConvergenceError)


def _start_and_bounds(x0, bounds):
    """x0 as a vector and bounds as an (n, 2) array, checked; x0 must lie within them."""
    x0 = check.vector("x0", x0)
    n = len(x0)
    if n == 0:
        raise ValueError("x0: expected at least one parameter")
    if isinstance(bounds, (str, bytes, dict)) or bounds is None:
        raise TypeError(f"bounds: expected {n} (lower, upper) pairs of numbers, got {check.show(bounds)}")
    try:
        b = np.array(bounds, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"bounds: expected {n} (lower, upper) pairs of real numbers, got {check.show(bounds)}") from None
    if b.shape != (n, 2):
        raise ValueError(f"bounds: expected one (lower, upper) pair per entry of x0 ({n}), got shape {b.shape}")
    if not np.all(np.isfinite(b)) or not np.all(b[:, 0] < b[:, 1]):
        raise ValueError(f"bounds: each pair must be finite with lower < upper, got {b.tolist()}")
    outside = np.flatnonzero((x0 < b[:, 0]) | (x0 > b[:, 1]))
    if len(outside):
        i = int(outside[0])
        raise ValueError(f"x0: x0[{i}] = {x0[i]:g} lies outside its bounds [{b[i, 0]:g}, {b[i, 1]:g}] "
                         "(a start is not moved into the bounds)")
    return x0, b


def _algorithm(algorithm, name="algorithm"):
    if not isinstance(algorithm, str):
        raise TypeError(f"{name}: expected an NLopt algorithm name, got {check.show(algorithm)}")
    check.choice(name, algorithm, algorithms())


def _real(name, value, x):
    """An objective's value as a finite float: anything else is the objective's error."""
    v = check._scalar(value)
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer, np.floating)):
        kind = "an array" if isinstance(v, np.ndarray) else type(v).__name__
        raise TypeError(f"{name}: expected a real number, got {check.show(value)} ({kind}) at x = {np.asarray(x).tolist()}")
    v = float(v)
    if not np.isfinite(v):
        raise ValueError(f"{name}: returned {v} at x = {np.asarray(x).tolist()} (a non-finite value; a failed stride "
                         "should raise its StrideError, which makes the point infeasible)")
    return v


def _grad(name, value, n, x):
    """A gradient as n finite floats."""
    try:
        g = check.vector(name, value, n)
    except (TypeError, ValueError) as e:
        raise type(e)(f"{e} at x = {np.asarray(x).tolist()}") from None
    return g


def _value_and_gradient(name, out, n, x):
    """(value, gradient) from an objective that returns the pair."""
    if not isinstance(out, (tuple, list)) or len(out) != 2:
        raise TypeError(f"{name}: with gradient=True it must return (value, gradient), got "
                        f"{check.show(out)} at x = {np.asarray(x).tolist()}")
    return _real(name, out[0], x), _grad(f"{name} (its gradient)", out[1], n, x)


def tune(objective, x0, bounds, *, algorithm="LN_BOBYQA", gradient=None, max_evaluations=200,
         xtol=1e-8, ftol=0.0, stopval=None, initial_step=None, local_algorithm=None, progress=False,
         constraints=(), constraint_tol=1e-8, penalty=None):
    """Minimises ``objective(x)`` over ``bounds`` from ``x0`` with an NLopt algorithm.

    ``bounds`` is a sequence of ``(lower, upper)`` pairs, one per parameter (finite,
    lower < upper), and ``x0`` must lie within them. ``gradient`` is ``None``
    (derivative-free), a callable ``g(x)`` returning the gradient, or ``True`` when
    ``objective(x)`` itself returns ``(value, gradient)``. ``xtol`` and ``ftol`` are
    NLopt's relative tolerances on x and f; ``stopval`` stops at the first f <= stopval;
    ``local_algorithm`` is the local optimiser of algorithms that need one
    (``"G_MLSL_LDS"``, ``"AUGLAG"``). ``progress=True`` shows a tqdm bar of the evaluations
    with the best value so far. ``max_evaluations`` is NLopt's maxeval, which some
    algorithms exceed by an evaluation (``LD_LBFGS`` checks it between line searches,
    ``GN_DIRECT_L`` after dividing a box).

    ``constraints`` are callables ``c(x)``, feasible where ``c(x) <= 0`` (to
    ``constraint_tol``); with a gradient-based algorithm each returns ``(value,
    gradient)``. Only NLopt's constrained algorithms take them (``LD_SLSQP``, ``LD_MMA``,
    ``LD_CCSAQ``, ``LN_COBYLA``, ``GN_ISRES``, ``AUGLAG``).

    The objective must return finite real values. A failed stride (``StrideError``) at a
    trial point is infeasible: it gets ``penalty`` (see the module docstring). For a
    :class:`Scenarios` objective the result carries its training and held-out reports at x.
    """
    if not callable(objective):
        raise TypeError(f"objective: expected a callable f(x) -> float, got {check.show(objective)}")
    x0, b = _start_and_bounds(x0, bounds)
    n = len(x0)
    _algorithm(algorithm)
    if local_algorithm is not None:
        _algorithm(local_algorithm, "local_algorithm")
    max_evaluations = check.count("max_evaluations", max_evaluations)
    xtol = check.nonnegative("xtol", xtol)
    ftol = check.nonnegative("ftol", ftol)
    stopval = -np.inf if stopval is None else check.finite("stopval", stopval)
    step = np.zeros(0) if initial_step is None else check.vector("initial_step", initial_step, n)
    if len(step) and not np.all(step > 0):
        raise ValueError(f"initial_step: every entry must be > 0, got {step.tolist()}")
    uses_gradient = _core.minimize_algorithm_uses_gradient(algorithm)
    if uses_gradient and gradient is None:
        raise ValueError(f"gradient: the algorithm {algorithm} uses gradients; give gradient= "
                         "(a callable, or True when the objective returns (value, gradient)), "
                         "or choose a derivative-free algorithm (LN_..., GN_...)")
    if gradient is not None and gradient is not True and not callable(gradient):
        raise TypeError(f"gradient: expected None, True or a callable g(x), got {check.show(gradient)}")
    if isinstance(constraints, (str, bytes)) or callable(constraints):
        raise TypeError(f"constraints: expected a sequence of callables c(x) (<= 0 feasible), "
                        f"got {check.show(constraints)}")
    try:
        constraints = tuple(constraints)
    except TypeError:
        raise TypeError(f"constraints: expected a sequence of callables c(x) (<= 0 feasible), "
                        f"got {check.show(constraints)}") from None
    for c in constraints:
        if not callable(c):
            raise TypeError(f"constraints: expected callables c(x) (<= 0 feasible), got {check.show(c)}")
    constraint_tol = check.positive("constraint_tol", constraint_tol)
    penalty = None if penalty is None else check.finite("penalty", penalty)
    progress = check.flag("progress", progress)

    failures = [0]
    failed_x = []

    def value(x):
        """(value, gradient or None, failure or None) of the objective at x, the outputs checked."""
        try:
            out = objective(x)
        except _TRIAL_FAILURES as e:
            return None, None, e
        if gradient is True:
            v, g = _value_and_gradient("objective", out, n, x)
        else:
            v, g = _real("objective", out, x), None
        return v, g, None

    # x0 first: the reference of the failed points (and its outputs checked before NLopt).
    v0, g0, failed0 = value(x0.copy())
    if failed0 is not None and penalty is None:
        raise ValueError(f"x0: the objective fails at the starting point {x0.tolist()} "
                         f"({type(failed0).__name__}: {failed0}); start from a feasible point") from failed0
    if penalty is not None and failed0 is None and not penalty > v0:
        raise ValueError(f"penalty: must be worse (larger) than the objective at x0, {v0:g}, got {penalty:g} "
                         "(a failed point must never be preferred)")
    cache = {x0.tobytes(): (v0, g0, failed0)}
    worst = [-np.inf if failed0 is not None else v0]

    bar = None
    if progress:
        from tqdm.auto import tqdm
        bar = tqdm(total=max_evaluations, desc=f"tune ({algorithm})", leave=False)
    best = [np.inf]

    def f(x):
        x = np.array(x, float)
        key = x.tobytes()
        v, g, failed = cache.pop(key) if key in cache else value(x)
        if failed is not None:
            failures[0] += 1
            failed_x.append(key)
            v = penalty if penalty is not None else worst[0] + abs(worst[0]) + 1.0
            g = np.zeros(n)
        else:
            worst[0] = max(worst[0], v)
        if uses_gradient:
            if g is None:
                g = _grad("gradient", gradient(x), n, x)
            out = (v, g)
        else:
            out = v
        if bar is not None:
            best[0] = min(best[0], v)
            bar.update(1)
            bar.set_postfix(best=f"{best[0]:.6g}")
        return out

    try:
        r = _core.minimize(f, x0, b[:, 0].copy(), b[:, 1].copy(), uses_gradient, algorithm,
                           local_algorithm or "", max_evaluations, float(xtol), float(ftol), 0.0,
                           float(stopval), step, [_constraint(c, uses_gradient, n) for c in constraints],
                           float(constraint_tol))
    finally:
        if bar is not None:
            bar.close()
    res = TuneResult(x=np.array(r.x), fun=float(r.fun), code=int(r.code), message=r.message,
                     evaluations=int(r.evaluations), history=np.array(r.history_f),
                     history_x=np.array(r.history_x).reshape(-1, n), algorithm=algorithm,
                     failures=failures[0], max_constraint=float(r.max_constraint))
    if not constraints and len(res.history) and np.min(res.history) < res.fun:
        # NLopt's COBYLA may return its last iterate rather than the best point it evaluated;
        # without constraints the best is the lowest value of the history.
        i = int(np.argmin(res.history))
        res.x, res.fun = res.history_x[i].copy(), float(res.history[i])
    if res.x.tobytes() in failed_x:
        if failures[0] >= res.evaluations:
            raise ValueError(f"objective: it failed at every one of the {res.evaluations} trial points "
                             f"(the last: {res.history_x[-1].tolist()}); there is no feasible result")
        raise ValueError(f"penalty: the best point found, {res.x.tolist()}, is a failed one (its penalty "
                         f"{penalty:g} is below every feasible value seen); give a larger penalty")
    owner = objective if isinstance(objective, (SpectralRadius, Scenarios)) else getattr(objective, "__self__", None)
    if isinstance(owner, SpectralRadius):      # the objective or its value_and_gradient
        res.eigenvalues = owner.eigenvalues(res.x)
    if isinstance(owner, Scenarios):
        res.training = owner.report(res.x)
        if owner.held_out:
            res.held_out = owner.report(res.x, "held_out")
    return res


def _constraint(c, uses_gradient, n):
    def wrapped(x):
        x = np.array(x, float)
        out = c(x)
        if uses_gradient:
            return _value_and_gradient("constraints", out, n, x)
        return _real("constraints", out, x)
    return wrapped


def minimax(objectives, x0, bounds, *, algorithm="LD_SLSQP", max_evaluations=200, xtol=1e-8,
            t_bounds=None, constraint_tol=1e-10, progress=False):
    """Minimises ``max_k f_k(x)`` over ``bounds`` in the epigraph form
    ``min_{x,t} t`` subject to ``f_k(x) - t <= 0``: smooth wherever each f_k is, so a
    gradient-based algorithm converges to the minimax point (where the worst objectives
    are equal) instead of stalling on the kink of the max.

    ``objectives`` are :class:`SpectralRadius` objectives (their exact gradients are used)
    or callables: with a gradient-based ``algorithm`` (``LD_SLSQP`` default, ``LD_MMA``,
    ``LD_CCSAQ``) each returns ``(value, gradient)``; with ``LN_COBYLA`` the value.
    Each f_k is evaluated once per trial x (the constraints share the evaluation).
    ``t_bounds`` bounds the epigraph variable t; by default it spans
    ``[min_k f_k(x0) - 10 (1 + |F0|), F0 + 1 + |F0|]`` with ``F0 = max_k f_k(x0)``.
    A failed stride at a trial point makes it infeasible (its f_k are taken as
    ``F0 + 1 + |F0|``, the top of t's range, with zero gradients).

    Returns a :class:`TuneResult`: ``x`` (without t), ``fun`` = max_k f_k(x), ``values``
    (each f_k at x), ``history`` of max_k f_k over the trial points, ``code``, and for
    SpectralRadius objectives the eigenvalues of the worst one at x.
    """
    if callable(objectives) or isinstance(objectives, (str, bytes)) or objectives is None:
        raise TypeError(f"objectives: expected a sequence of objectives, got {check.show(objectives)}")
    try:
        objectives = tuple(objectives)
    except TypeError:
        raise TypeError(f"objectives: expected a sequence of objectives, got {check.show(objectives)}") from None
    if not objectives:
        raise ValueError("objectives: expected at least one")
    for f in objectives:
        if not callable(f):
            raise TypeError(f"objectives: expected SpectralRadius objectives or callables, got {check.show(f)}")
    x0, b = _start_and_bounds(x0, bounds)
    n = len(x0)
    _algorithm(algorithm)
    uses_gradient = _core.minimize_algorithm_uses_gradient(algorithm)
    if not uses_gradient and algorithm not in ("LN_COBYLA", "GN_ISRES"):
        raise ValueError(f"algorithm: minimax needs an algorithm with inequality constraints (LD_SLSQP, LD_MMA, "
                         f"LD_CCSAQ, LN_COBYLA, GN_ISRES), got {algorithm}")
    max_evaluations = check.count("max_evaluations", max_evaluations)
    xtol = check.nonnegative("xtol", xtol)
    constraint_tol = check.positive("constraint_tol", constraint_tol)
    progress = check.flag("progress", progress)
    if t_bounds is not None:
        if isinstance(t_bounds, (str, bytes, dict)) or np.ndim(t_bounds) != 1 or len(t_bounds) != 2:
            raise ValueError(f"t_bounds: expected (lower, upper), got {check.show(t_bounds)}")
        t_lo, t_hi = (check.finite("t_bounds", t) for t in t_bounds)
        if not t_lo < t_hi:
            raise ValueError(f"t_bounds: expected lower < upper, got {check.show(t_bounds)}")
    fns = [f.value_and_gradient if (uses_gradient and isinstance(f, SpectralRadius)) else f
           for f in objectives]
    cache = {"key": None, "out": None}
    trials_x, trials_f = [], []
    top = [None]
    failures = [0]

    def evaluate(x):
        key = np.asarray(x, float).tobytes()
        if cache["key"] != key:
            out = []
            for k, f in enumerate(fns):
                xk = np.array(x, float)
                try:
                    r = f(xk)
                except _TRIAL_FAILURES:
                    if top[0] is None:
                        raise
                    failures[0] += 1
                    out.append((top[0], np.zeros(n)))
                    continue
                name = f"objectives[{k}]"
                if uses_gradient:
                    if not isinstance(r, (tuple, list)) or len(r) != 2:
                        raise TypeError(f"{name}: with the gradient-based algorithm {algorithm} each objective "
                                        f"returns (value, gradient), got {check.show(r)} at x = {xk.tolist()} "
                                        "(use LN_COBYLA for objectives without gradients)")
                    out.append((_real(name, r[0], xk), _grad(f"{name} (its gradient)", r[1], n, xk)))
                else:
                    out.append((_real(name, r, xk), None))
            cache["key"], cache["out"] = key, out
            trials_x.append(np.array(x, float))
            trials_f.append(max(v for v, _ in out))
        return cache["out"]

    try:
        v0 = [v for v, _ in evaluate(x0)]
    except _TRIAL_FAILURES as e:
        raise ValueError(f"x0: an objective fails at the starting point {x0.tolist()} "
                         f"({type(e).__name__}: {e}); start from a feasible point") from e
    F0 = max(v0)
    top[0] = F0 + 1.0 + abs(F0)
    if t_bounds is None:
        t_lo, t_hi = min(v0) - 10.0 * (1.0 + abs(F0)), top[0]
    elif not t_lo <= F0 <= t_hi:
        raise ValueError(f"t_bounds: expected lower <= max_k f_k(x0) = {F0:g} <= upper, got {check.show(t_bounds)}")

    def epigraph(y):
        if uses_gradient:
            g = np.zeros(n + 1)
            g[n] = 1.0
            return float(y[n]), g
        return float(y[n])

    def branch(k):
        def c(y):
            v, g = evaluate(y[:n])[k]
            if uses_gradient:
                return v - y[n], np.append(g, -1.0)
            return v - y[n]
        return c

    r = tune(epigraph, np.append(x0, min(F0, t_hi)), np.vstack([b, [t_lo, t_hi]]), algorithm=algorithm,
             gradient=True if uses_gradient else None, max_evaluations=max_evaluations, xtol=xtol,
             progress=progress, constraints=[branch(k) for k in range(len(fns))],
             constraint_tol=constraint_tol)
    x = r.x[:n]
    vals = np.array([v for v, _ in evaluate(x)])
    res = TuneResult(x=x, fun=float(vals.max()), code=r.code, message=r.message, evaluations=len(trials_f),
                     history=np.array(trials_f), history_x=np.array(trials_x).reshape(-1, n),
                     algorithm=algorithm, failures=failures[0], max_constraint=r.max_constraint, values=vals)
    worst = objectives[int(np.argmax(vals))]
    if isinstance(worst, SpectralRadius):
        res.eigenvalues = worst.eigenvalues(x)
    return res


class SpectralRadius:
    """``x -> max |lambda|`` over the non-trivial eigenvalues of ``DP`` at the gait ``z``
    of the closed-loop map ``P``, with the policy parameters named ``parameters`` set to
    ``x`` (the other entries of ``P.alpha`` as they are).

    ``trivial`` lists the structural eigenvalues to drop (e.g. ``(1.0, 1.0)`` for the
    energy and neighbouring-gait eigenvalues of a bounding gait under (32)-(33)); they
    are matched to the nearest computed eigenvalues. ``z`` must be a fixed point of ``P``
    (``|P(z) - z| <= fixed_point_tol (1 + |z|)`` in the max norm) and stay one for every x
    (feedback that vanishes at the gait, as in (32)-(33)): otherwise the eigenvalues are
    not a stability measure and the call raises ``ValueError`` naming z. With
    ``resolve=True`` the fixed point is instead re-solved at each x (to ``resolve_tol``,
    warm-started from the last one; the fixed point's dependence on x is then not in the gradient, which
    is exact only for ``resolve=False``). A stride that fails, or a fixed point that
    cannot be found, gives ``penalty`` (finite and >= 1: a failed point never looks stable).
    """

    def __init__(self, P, z, parameters, *, trivial=(), resolve=False, penalty=10.0, fd_step=1e-6,
                 fixed_point_tol=1e-6, resolve_tol=1e-8):
        if not isinstance(P, ReturnMap):
            raise TypeError(f"P: expected a stridemap.ReturnMap, got {type(P).__name__}")
        self.P = P
        self.z = check.vector("z", z, P.dim).copy()
        if isinstance(parameters, str):
            parameters = (parameters,)
        if not isinstance(parameters, (tuple, list)):
            raise TypeError(f"parameters: expected policy parameter names, got {check.show(parameters)}")
        parameters = tuple(parameters)
        if not parameters:
            raise ValueError("parameters: expected at least one policy parameter name")
        for p in parameters:
            check.choice("parameters", p, P.alpha_names)
        if len(set(parameters)) != len(parameters):
            raise ValueError(f"parameters: expected distinct names, got {list(parameters)}")
        self.parameters = parameters
        self.index = [P.alpha_names.index(p) for p in parameters]
        if isinstance(trivial, (str, bytes, dict)) or np.ndim(trivial) != 1:
            raise TypeError(f"trivial: expected a sequence of eigenvalues, got {check.show(trivial)}")
        self.trivial = tuple(check.finite("trivial", t) for t in trivial)
        if len(self.trivial) >= P.dim:
            raise ValueError(f"trivial: at most {P.dim - 1} structural eigenvalues, got {len(self.trivial)}")
        self.resolve = check.flag("resolve", resolve)
        self.penalty = check.number("penalty", penalty, minimum=1.0)
        self.fd_step = check.positive("fd_step", fd_step)
        self.fixed_point_tol = check.positive("fixed_point_tol", fixed_point_tol)
        self.resolve_tol = check.positive("resolve_tol", resolve_tol)
        self.alpha0 = np.array(P.alpha, float)
        if not self.resolve:
            try:
                z1 = self.P(self.z)
            except _TRIAL_FAILURES as e:
                raise ValueError(f"z: the stride from z fails ({type(e).__name__}: {e}); give a gait's z") from e
            self._fixed("z", z1, None)

    def _fixed(self, name, z1, x):
        err = float(np.max(np.abs(z1 - self.z)))
        if not err <= self.fixed_point_tol * (1.0 + float(np.max(np.abs(self.z)))):
            at = "" if x is None else f" at x = {np.asarray(x).tolist()}"
            raise ValueError(f"{name}: not a fixed point of P{at}: |P(z) - z| = {err:.3g} > fixed_point_tol = "
                             f"{self.fixed_point_tol:g} (x (1 + |z|)); give a gait's z, or resolve=True when "
                             "the parameters move the gait")

    def alpha(self, x):
        x = check.vector("x", x, len(self.parameters))
        a = self.alpha0.copy()
        a[self.index] = x
        return a

    def _jacobian(self, alpha, x=None, check_fixed=True):
        z = self.z
        if self.resolve:
            fp = fixed_point(self.P, z, alpha=alpha, tol=self.resolve_tol)
            z = self.z = np.array(fp.z)
        s = self.P.evaluate(z, alpha, derivatives="state")
        if check_fixed and not self.resolve:
            self._fixed("z", s.z, x)
        return np.array(s.jacobian)

    def _nontrivial(self, A):
        w, V = np.linalg.eig(A)
        keep = np.ones(len(w), bool)
        for t in self.trivial:
            d = np.where(keep, np.abs(w - t), np.inf)
            keep[int(np.argmin(d))] = False
        return w, V, keep

    def eigenvalues(self, x):
        """The non-trivial closed-loop eigenvalues at x, by decreasing modulus."""
        a = self.alpha(x)
        w, _, keep = self._nontrivial(self._jacobian(a, x))
        w = w[keep]
        return w[np.argsort(-np.abs(w))]

    def __call__(self, x):
        a = self.alpha(x)
        try:
            A = self._jacobian(a, x)
        except _TRIAL_FAILURES:
            return self.penalty
        w, _, keep = self._nontrivial(A)
        return float(np.max(np.abs(w[keep])))

    def value_and_gradient(self, x):
        """(rho, d rho / dx) by the eigenvalue perturbation formula (see the module)."""
        a = self.alpha(x)
        A = self._jacobian(a, x)
        w, V, keep = self._nontrivial(A)
        k = int(np.flatnonzero(keep)[np.argmax(np.abs(w[keep]))])
        lam, v = w[k], V[:, k]
        wl, U = np.linalg.eig(A.T)
        u = U[:, int(np.argmin(np.abs(wl - lam)))]     # left eigenvector: u^T A = lam u^T
        g = np.zeros(len(self.index))
        for j, i in enumerate(self.index):
            h = self.fd_step * max(1.0, abs(a[i]))
            ap, am = a.copy(), a.copy()
            ap[i] += h
            am[i] -= h
            # the stencil's points are not trial points: only the gait at x must be fixed
            dA = (self._jacobian(ap, check_fixed=False) - self._jacobian(am, check_fixed=False)) / (2 * h)
            dlam = (u @ dA @ v) / (u @ v)
            g[j] = float(np.real(np.conj(lam) * dlam) / abs(lam))
        return float(abs(lam)), g


def worst_case(*objectives):
    """``x -> max_k f_k(x)``: the worst of several objectives (derivative-free only)."""
    if not objectives:
        raise ValueError("objectives: expected at least one")
    for f in objectives:
        if not callable(f):
            raise TypeError(f"objectives: expected callables, got {check.show(f)}")

    def f(x):
        return max(_real(f"objectives[{k}]", o(x), x) for k, o in enumerate(objectives))
    return f


# --- robust objectives ------------------------------------------------------------------------

@dataclass
class ScenarioReport:
    """One set of scenarios of a :class:`Scenarios` objective evaluated at ``x``."""

    x: np.ndarray              #: the parameters
    which: str                 #: "training" or "held_out"
    scenarios: list            #: the scenario labels, in order
    values: np.ndarray         #: f(x, s) per scenario (NaN where it failed)
    failed: np.ndarray         #: per scenario: a StrideError or ConvergenceError ended it
    failures: list             #: the failures' messages ("" where none)
    aggregate: float           #: the objective's aggregate over the set (failures scored as in ``Scenarios``)
    details: list = None       #: per scenario, the dict of details ``f`` returned (or None)

    @property
    def worst(self):
        """The largest value over the scenarios that ran (NaN when none did)."""
        ok = ~self.failed
        return float(np.max(self.values[ok])) if ok.any() else float("nan")

    @property
    def fell(self):
        """How many scenarios failed."""
        return int(np.sum(self.failed))

    def within(self, bound):
        """The fraction of the scenarios that ran without a failure and with a value <= bound."""
        return float(np.mean(~self.failed & (np.nan_to_num(self.values, nan=np.inf) <= bound)))

    def quantile(self, q):
        """The q-quantile of the values, failures counted as +inf."""
        q = check.number("q", q, minimum=0.0, maximum=1.0)
        return float(np.quantile(np.where(self.failed, np.inf, self.values), q, method="higher"))

    def table(self):
        """``[(scenario, value or None, failure message)]``."""
        return [(s, None if f else float(v), m) for s, v, f, m in zip(self.scenarios, self.values, self.failed,
                                                                    self.failures)]


_AGGREGATES = ("max", "quantile", "mean")


class Scenarios:
    """A robust objective: ``x -> aggregate_s f(x, s)`` over the ``training`` scenarios.

    ``f(x, scenario) -> float`` evaluates one scenario (the scenarios are any labels ``f``
    understands: (start, model error) pairs, say). ``aggregate``: ``"max"`` (the worst
    case, default), ``"quantile"`` (the ``q``-quantile, numpy's linear interpolation: a
    few worst scenarios may be given up) or ``"mean"``.

    A scenario whose ``f`` raises a :class:`~stridemap.StrideError` or
    :class:`~stridemap.ConvergenceError` has failed. With ``failure_value=None`` (the
    default) one failed training scenario fails the whole point: the error is raised
    again, and :func:`tune` makes the point infeasible. With a number, a failed scenario
    scores it (choose it above every value a scenario that runs can have).

    ``held_out`` scenarios are never evaluated by the objective itself: :meth:`report`
    evaluates them at a given x, and :func:`tune` reports them at its result
    (``TuneResult.held_out``), apart from the training set (``TuneResult.training``).
    ``threads`` evaluates the scenarios of one call in parallel threads (``f`` must be
    thread-safe; the strides release the GIL); the result does not depend on it.

    ``f`` returns a number, or ``(number, details)`` with ``details`` a dict of what the
    reports should keep about the scenario (peaks, strides run: ``ScenarioReport.details``).
    """

    def __init__(self, f, training, held_out=(), *, aggregate="max", q=0.9, failure_value=None, threads=1):
        if not callable(f):
            raise TypeError(f"f: expected a callable f(x, scenario) -> float, got {check.show(f)}")
        self.f = f
        self.training = self._scenarios("training", training, allow_empty=False)
        self.held_out = self._scenarios("held_out", held_out, allow_empty=True)
        if not isinstance(aggregate, str):
            raise TypeError(f"aggregate: expected one of {', '.join(_AGGREGATES)}, got {check.show(aggregate)}")
        self.aggregate = check.choice("aggregate", aggregate, _AGGREGATES)
        self.q = check.number("q", q, minimum=0.0, maximum=1.0)
        self.failure_value = check.optional(check.finite, "failure_value", failure_value)
        self.threads = check.count("threads", threads)
        self.last = None

    @staticmethod
    def _scenarios(name, value, allow_empty):
        if isinstance(value, (str, bytes, dict)) or value is None:
            raise TypeError(f"{name}: expected a sequence of scenarios, got {check.show(value)}")
        try:
            out = list(value)
        except TypeError:
            raise TypeError(f"{name}: expected a sequence of scenarios, got {check.show(value)}") from None
        if not out and not allow_empty:
            raise ValueError(f"{name}: expected at least one scenario")
        return out

    def _one(self, x, s):
        """(value or None, failure message, details) of one scenario."""
        name = f"f (scenario {s!r})"
        try:
            out = self.f(np.array(x, float), s)
        except _TRIAL_FAILURES as e:
            return None, f"{type(e).__name__}: {e}", None
        details = None
        if isinstance(out, tuple):
            if len(out) != 2 or not isinstance(out[1], dict):
                raise TypeError(f"{name}: expected a number or (number, dict of details), got {check.show(out)}")
            out, details = out
        return _real(name, out, x), "", details

    def evaluate(self, x, which="training"):
        """A :class:`ScenarioReport` of the set ``which`` ("training" or "held_out") at x."""
        check.choice("which", which, ("training", "held_out"))
        x = check.vector("x", x)
        scen = self.training if which == "training" else self.held_out
        if self.threads > 1 and len(scen) > 1:
            with ThreadPoolExecutor(self.threads) as pool:
                outs = list(pool.map(lambda s: self._one(x, s), scen))
        else:
            outs = [self._one(x, s) for s in scen]
        failed = np.array([v is None for v, _, _ in outs], bool)
        values = np.array([np.nan if v is None else v for v, _, _ in outs])
        if failed.any() and self.failure_value is None:
            agg = float("nan")
        else:
            agg = self._aggregate(np.where(failed, self.failure_value if failed.any() else 0.0, values))
        return ScenarioReport(x=x.copy(), which=which, scenarios=list(scen), values=values, failed=failed,
                              failures=[m for _, m, _ in outs], aggregate=agg, details=[d for _, _, d in outs])

    def _aggregate(self, v):
        if self.aggregate == "max":
            return float(np.max(v))
        if self.aggregate == "mean":
            return float(np.mean(v))
        return float(np.quantile(v, self.q))

    def report(self, x, which="training"):
        """The same as :meth:`evaluate` (the name :func:`tune` calls)."""
        return self.evaluate(x, which)

    def __call__(self, x):
        rep = self.last = self.evaluate(x)
        if rep.failed.any() and self.failure_value is None:
            i = int(np.flatnonzero(rep.failed)[0])
            raise _core.StrideError(f"scenario {rep.scenarios[i]!r} failed: {rep.failures[i]}")
        return rep.aggregate


def trajectory_peak(P, z0, strides=1, *, quantity, dense_dt=1e-4, alpha=None, absolute=True):
    """The largest value of ``quantity`` along the dense trajectory of ``strides`` strides
    of the map ``P`` from ``z0`` (:meth:`~stridemap.ReturnMap.simulate`: samples every
    ``dense_dt`` s, at every integrator step and on both sides of every event).

    ``quantity`` is a state name of ``P.model`` (its absolute value with ``absolute=True``,
    the default: the peak pitch |theta|, say) or a callable ``q(trajectory) -> array`` of
    one value per sample. A failed stride raises its StrideError. Returns
    ``(peak, time of the peak in s, trajectory)``.
    """
    if not isinstance(P, ReturnMap):
        raise TypeError(f"P: expected a stridemap.ReturnMap, got {type(P).__name__}")
    absolute = check.flag("absolute", absolute)
    if isinstance(quantity, str):
        names = list(P.model.state_names)
        check.choice("quantity", quantity, names)
        i = names.index(quantity)

        def q(traj):
            return traj.x[:, i]
    elif callable(quantity):
        q = quantity
    else:
        raise TypeError(f"quantity: expected a state name or a callable q(trajectory), got {check.show(quantity)}")
    dense_dt = check.positive("dense_dt", dense_dt)
    traj = P.simulate(z0, strides, dense_dt=dense_dt, alpha=alpha)
    v = check.array("quantity", q(traj), (len(traj.t),), finite=False)
    if absolute:
        v = np.abs(v)
    k = int(np.nanargmax(v))
    return float(v[k]), float(traj.t[k]), traj


class BasinFraction:
    """The basin-size objective: ``x -> 1 - (fraction of the sampled perturbed starts from
    which the closed loop converges)``.

    ``controller(x)`` builds a stride controller (a :class:`~stridemap.StrideLqr`, a
    :class:`stridemap.minitaur.VppDlqr`, a :class:`stridemap.basin.ClosedLoop` or any
    object with ``P``, ``z_star``, ``K``, ``columns`` and ``r``). Its closed loop is
    iterated in batch (:func:`stridemap.basin.iterate`, the GIL released, ``threads``)
    from ``z* + scale * u`` for ``samples`` draws u: standard normal per coordinate
    (``distribution="normal"``) or uniform on the box [-1, 1]^n (``"box"``), drawn once
    from ``seed`` (the same u for every x: the objective is deterministic, and two x are
    compared on the same starts). A start converges when ``V(z - z*)`` falls below ``tol``
    times its initial value within ``max_strides`` strides; a failed stride or a
    divergence (V above 1e4 times its initial value) does not converge. ``scale`` is a
    number or one per coordinate.

    ``metric``: V(dz) = dz' S dz with ``"lyapunov"`` (default) the S of the linearised
    closed loop A = dF/dz at z* (A' S A - S = -I, scaled to max |S_ij| = 1): V then
    decreases at every stride near the gait, so a loop whose Jacobian amplifies some
    directions by a large factor in one stride (a large singular value, a non-normal
    A) is not taken for diverging; ``"euclidean"``: S = I (where A is not stable, the
    Lyapunov S does not exist and the Euclidean metric is used).

    A controller that cannot be built (``ConvergenceError``: no stabilising LQR, no gait)
    raises, which :func:`tune` makes an infeasible point. ``last`` holds the last call's
    ``(converged, status, strides)``.
    """

    def __init__(self, controller, scale, *, samples=200, distribution="normal", seed=0, tol=1e-4,
                 max_strides=300, metric="lyapunov", threads=None):
        if not callable(controller):
            raise TypeError(f"controller: expected a callable x -> stride controller, got {check.show(controller)}")
        self.controller = controller
        self.scale = scale
        self.samples = check.count("samples", samples)
        if not isinstance(distribution, str):
            raise TypeError(f"distribution: expected 'normal' or 'box', got {check.show(distribution)}")
        self.distribution = check.choice("distribution", distribution, ("normal", "box"))
        self.seed = check.count("seed", seed, minimum=0)
        self.tol = check.positive("tol", tol)
        self.max_strides = check.count("max_strides", max_strides)
        if not isinstance(metric, str):
            raise TypeError(f"metric: expected 'lyapunov' or 'euclidean', got {check.show(metric)}")
        self.metric = check.choice("metric", metric, ("lyapunov", "euclidean"))
        self.threads = check.optional(check.count, "threads", threads, minimum=0)
        self.last = None
        self._u = {}

    def _scale(self, n):
        if np.ndim(self.scale) == 0:
            s = np.full(n, check.positive("scale", self.scale))
        else:
            s = check.vector("scale", self.scale, n)
            if not np.all(s > 0):
                raise ValueError(f"scale: every entry must be > 0, got {s.tolist()}")
        return s

    def starts(self, z_star):
        """The sampled starts around ``z_star`` (samples, n)."""
        z_star = check.vector("z_star", z_star)
        n = len(z_star)
        if n not in self._u:
            rng = np.random.default_rng(self.seed)
            self._u[n] = (rng.standard_normal((self.samples, n)) if self.distribution == "normal"
                          else rng.uniform(-1.0, 1.0, (self.samples, n)))
        return z_star + self._scale(n) * self._u[n]

    def weight(self, closed_loop):
        """The S of V(dz) = dz' S dz for a :class:`stridemap.basin.ClosedLoop` (see ``metric``)."""
        n = closed_loop.dim
        if self.metric == "euclidean":
            return np.eye(n)
        _, A = closed_loop.jacobian(closed_loop.z_star)
        if not np.max(np.abs(np.linalg.eigvals(A))) < 1.0:
            return np.eye(n)
        S = solve_discrete_lyapunov(A.T, np.eye(n))
        return 0.5 * (S + S.T) / np.max(np.abs(S))

    def fraction(self, x):
        """The fraction of the starts that converge under ``controller(x)``."""
        F = basin.ClosedLoop(self.controller(np.array(x, float)))
        conv, status, strides, _ = basin.iterate(F, self.starts(F.z_star), S=self.weight(F), tol=self.tol,
                                                 max_strides=self.max_strides, threads=self.threads)
        self.last = (conv, status, strides)
        return float(np.mean(conv))

    def __call__(self, x):
        return 1.0 - self.fraction(x)
