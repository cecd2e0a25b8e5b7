"""NLopt on the exact return maps: :func:`tune` (one objective) and :func:`minimax` (the
largest of several, in epigraph form), run by the C++ core; see :mod:`stridemap.tuning`
for the conventions (failed strides, return codes)."""
from dataclasses import dataclass

import numpy as np

from ... import _core
from ..._util import validate as check
from ..._util.progress import check_progress, enabled, progress as progress_bar
from .objectives import SpectralRadius
from .robust import ScenarioReport, Scenarios
from .values import TRIAL_FAILURES, grad, real, value_and_gradient

__all__ = ["tune", "minimax", "TuneResult", "algorithms"]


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
    #: for a :class:`~stridemap.tuning.Scenarios` objective: its training set at x, scenario by scenario
    training: "ScenarioReport" = None
    #: for a :class:`~stridemap.tuning.Scenarios` objective with a held-out set: that set at x (never seen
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


def tune(objective, x0, bounds, *, algorithm="LN_BOBYQA", gradient=None, max_evaluations=200,
         xtol=1e-8, ftol=0.0, stopval=None, initial_step=None, local_algorithm=None, progress=None,
         constraints=(), constraint_tol=1e-8, penalty=None):
    """Minimises ``objective(x)`` over ``bounds`` from ``x0`` with an NLopt algorithm.

    ``bounds`` is a sequence of ``(lower, upper)`` pairs, one per parameter (finite,
    lower < upper), and ``x0`` must lie within them. ``gradient`` is ``None``
    (derivative-free), a callable ``g(x)`` returning the gradient, or ``True`` when
    ``objective(x)`` itself returns ``(value, gradient)``. ``xtol`` and ``ftol`` are
    NLopt's relative tolerances on x and f; ``stopval`` stops at the first f <= stopval;
    ``local_algorithm`` is the local optimiser of algorithms that need one
    (``"G_MLSL_LDS"``, ``"AUGLAG"``). ``max_evaluations`` is NLopt's maxeval, which some
    algorithms exceed by an evaluation (``LD_LBFGS`` checks it between line searches,
    ``GN_DIRECT_L`` after dividing a box).

    ``constraints`` are callables ``c(x)``, feasible where ``c(x) <= 0`` (to
    ``constraint_tol``); with a gradient-based algorithm each returns ``(value,
    gradient)``. Only NLopt's constrained algorithms take them (``LD_SLSQP``, ``LD_MMA``,
    ``LD_CCSAQ``, ``LN_COBYLA``, ``GN_ISRES``, ``AUGLAG``).

    The objective must return finite real values. A failed stride (``StrideError``) at a
    trial point is infeasible: it gets ``penalty`` (see the module docstring). For a
    :class:`~stridemap.tuning.Scenarios` objective the result carries its training and held-out reports at x.

    Parameters
    ----------
    objective : callable
        ``objective(x) -> float`` (or ``(float, gradient)`` with ``gradient=True``).
    x0 : array_like, shape (n,)
        Start, within ``bounds`` (the units of the parameters).
    bounds : sequence of (float, float)
        ``(lower, upper)`` per parameter, finite.
    algorithm : str
        An NLopt algorithm name (``tuning.algorithms()``).
    gradient : None, callable or True
        How the gradient is given (above).
    max_evaluations : int
        NLopt's maxeval.
    xtol, ftol : float
        Relative stopping tolerances on x and f.
    stopval : float, optional
        Stop at the first f <= stopval.
    initial_step : float or array_like, optional
        NLopt's initial step (units of x).
    local_algorithm : str, optional
        The local optimiser of ``G_MLSL_LDS`` and ``AUGLAG``.
    progress : bool or None, optional
        A bar of the objective's evaluations (out of ``max_evaluations``) with the best
        value so far; None shows it in a terminal or a notebook only
        (docs/progress.md).
    constraints : sequence of callable
        Inequality constraints ``c(x) <= 0``.
    constraint_tol : float
        Feasibility tolerance of the constraints.
    penalty : float, optional
        The value of a trial point whose stride fails.

    Returns
    -------
    TuneResult
        ``x``, ``fun``, ``code`` (NLopt's), ``evaluations``, ``history``, ``failures``.

    Raises
    ------
    TypeError, ValueError
        A bad argument (``x0`` outside the bounds, an unknown algorithm, an objective's
        non-finite or non-scalar value), naming it.

    Examples
    --------
    >>> import stridemap as sm
    >>> r = sm.tune(lambda x: (x[0] - 0.3) ** 2, x0=[0.0], bounds=[(-1.0, 1.0)])
    >>> round(float(r.x[0]), 4)
    0.3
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
    progress = enabled(progress)

    failures = [0]
    failed_x = []

    def value(x):
        """(value, gradient or None, failure or None) of the objective at x, the outputs checked."""
        try:
            out = objective(x)
        except TRIAL_FAILURES as e:
            return None, None, e
        if gradient is True:
            v, g = value_and_gradient("objective", out, n, x)
        else:
            v, g = real("objective", out, x), None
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
                g = grad("gradient", gradient(x), n, x)
            out = (v, g)
        else:
            out = v
        best[0] = min(best[0], v)
        bar.update(1)
        bar.set_postfix(best=f"{best[0]:.6g}")
        return out

    with progress_bar(progress, total=max_evaluations, desc=f"tune ({algorithm})", unit="evaluation") as bar:
        r = _core.minimize(f, x0, b[:, 0].copy(), b[:, 1].copy(), uses_gradient, algorithm,
                           local_algorithm or "", max_evaluations, float(xtol), float(ftol), 0.0,
                           float(stopval), step, [_constraint(c, uses_gradient, n) for c in constraints],
                           float(constraint_tol))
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
        res.training = owner.report(res.x, progress=progress)
        if owner.held_out:
            res.held_out = owner.report(res.x, "held_out", progress=progress)
    return res


def _constraint(c, uses_gradient, n):
    def wrapped(x):
        x = np.array(x, float)
        out = c(x)
        if uses_gradient:
            return value_and_gradient("constraints", out, n, x)
        return real("constraints", out, x)
    return wrapped


def minimax(objectives, x0, bounds, *, algorithm="LD_SLSQP", max_evaluations=200, xtol=1e-8,
            t_bounds=None, constraint_tol=1e-10, progress=None):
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

    Parameters
    ----------
    progress : bool or None, optional
        A bar of the trial points x evaluated (each f_k once at each; ``evaluations`` of
        the result, x0 included) with the best max_k f_k so far; None shows it in a terminal
        or a notebook only (docs/progress.md).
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
    progress = check_progress(progress)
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
                except TRIAL_FAILURES:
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
                    out.append((real(name, r[0], xk), grad(f"{name} (its gradient)", r[1], n, xk)))
                else:
                    out.append((real(name, r, xk), None))
            cache["key"], cache["out"] = key, out
            trials_x.append(np.array(x, float))
            trials_f.append(max(v for v, _ in out))
            bar.update(1)
            bar.set_postfix(best=f"{min(trials_f):.6g}")
        return cache["out"]

    with progress_bar(progress, total=max_evaluations + 1, desc=f"minimax ({algorithm})", unit="x") as bar:
        r = _minimax_run(evaluate, x0, b, n, algorithm, uses_gradient, max_evaluations, xtol, constraint_tol,
                         None if t_bounds is None else (t_lo, t_hi), top, len(fns))
        x = r.x[:n]
        vals = np.array([v for v, _ in evaluate(x)])
    res = TuneResult(x=x, fun=float(vals.max()), code=r.code, message=r.message, evaluations=len(trials_f),
                     history=np.array(trials_f), history_x=np.array(trials_x).reshape(-1, n),
                     algorithm=algorithm, failures=failures[0], max_constraint=r.max_constraint, values=vals)
    worst = objectives[int(np.argmax(vals))]
    if isinstance(worst, SpectralRadius):
        res.eigenvalues = worst.eigenvalues(x)
    return res


def _minimax_run(evaluate, x0, b, n, algorithm, uses_gradient, max_evaluations, xtol, constraint_tol, t_bounds,
                 top, count):
    """The epigraph problem of :func:`minimax` solved by :func:`tune` (``top[0]`` set to
    the failure value): its TuneResult in (x, t)."""
    try:
        v0 = [v for v, _ in evaluate(x0)]
    except TRIAL_FAILURES as e:
        raise ValueError(f"x0: an objective fails at the starting point {x0.tolist()} "
                         f"({type(e).__name__}: {e}); start from a feasible point") from e
    F0 = max(v0)
    top[0] = F0 + 1.0 + abs(F0)
    if t_bounds is not None:
        t_lo, t_hi = t_bounds
    else:
        t_lo, t_hi = min(v0) - 10.0 * (1.0 + abs(F0)), top[0]
    if t_bounds is not None and not t_lo <= F0 <= t_hi:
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

    return tune(epigraph, np.append(x0, min(F0, t_hi)), np.vstack([b, [t_lo, t_hi]]), algorithm=algorithm,
                gradient=True if uses_gradient else None, max_evaluations=max_evaluations, xtol=xtol,
                progress=False, constraints=[branch(k) for k in range(count)], constraint_tol=constraint_tol)
