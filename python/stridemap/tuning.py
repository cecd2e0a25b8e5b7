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

Algorithms are NLopt's names: derivative-free ``"LN_BOBYQA"`` (default), ``"LN_COBYLA"``,
``"LN_NELDERMEAD"``, ``"LN_SBPLX"``, global ``"GN_DIRECT_L"``, ``"GN_CRS2_LM"``,
``"GN_ISRES"``; with gradients ``"LD_MMA"``, ``"LD_SLSQP"``, ``"LD_LBFGS"``, ... An ``LD_``
algorithm needs ``gradient=``.

Failed strides: a :class:`~stridemap.StrideError` (or a fixed point's
:class:`~stridemap.ConvergenceError`) raised by the objective at a trial point makes that
point infeasible, not a crash. :func:`tune` gives it ``penalty`` when one is set, and
otherwise the worst value seen so far plus its magnitude plus 1 (so it is never
preferred), with a zero gradient; the count is ``TuneResult.failures``. A failure at
``x0`` itself raises a ``ValueError``: there is nothing to compare it with. Every other
exception stops NLopt and is re-raised as it was.

NLopt's return codes (``TuneResult.code``): 1 success, 2 stopval reached, 3 ftol reached,
4 xtol reached, 5 maximum evaluations reached, 6 maximum time reached, -4 roundoff limited
(the best point is still returned). Codes -1 (failure) and -3 (out of memory) raise
:class:`~stridemap.ConvergenceError`; -2 (invalid arguments) a ``ValueError``; an exception
raised by the objective stops NLopt and is re-raised as it was.
"""
from dataclasses import dataclass

import numpy as np

from . import _core
from . import _validate as check

__all__ = ["tune", "minimax", "TuneResult", "SpectralRadius", "worst_case", "algorithms"]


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

    @property
    def success(self):
        """Whether NLopt reported success (codes 1-6) rather than roundoff limitation."""
        return self.code > 0


def algorithms():
    """NLopt's algorithm names in this build."""
    return list(_core.minimize_algorithms())


def _start_and_bounds(x0, bounds):
    """x0 as a vector and bounds as an (n, 2) array, checked."""
    x0 = check.vector("x0", x0)
    n = len(x0)
    if n == 0:
        raise ValueError("x0: expected at least one parameter")
    try:
        b = np.array(bounds, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"bounds: expected {n} (lower, upper) pairs of numbers, got {bounds!r}") from None
    if b.shape != (n, 2):
        raise ValueError(f"bounds: expected {n} (lower, upper) pairs, got shape {b.shape}")
    if not np.all(np.isfinite(b)) or not np.all(b[:, 0] < b[:, 1]):
        raise ValueError(f"bounds: each pair must be finite with lower < upper, got {b.tolist()}")
    return x0, b


def _algorithm(algorithm):
    if not isinstance(algorithm, str):
        raise TypeError(f"algorithm: expected an NLopt algorithm name, got {algorithm!r}")
    check.choice("algorithm", algorithm, algorithms())


def tune(objective, x0, bounds, *, algorithm="LN_BOBYQA", gradient=None, max_evaluations=200,
         xtol=1e-8, ftol=0.0, stopval=None, initial_step=None, local_algorithm=None, progress=False,
         constraints=(), constraint_tol=1e-8, penalty=None):
    """Minimises ``objective(x)`` over ``bounds`` from ``x0`` with an NLopt algorithm.

    ``bounds`` is a sequence of ``(lower, upper)`` pairs, one per parameter (finite,
    lower < upper). ``gradient`` is ``None`` (derivative-free), a callable ``g(x)``
    returning the gradient, or ``True`` when ``objective(x)`` itself returns
    ``(value, gradient)``. ``xtol`` and ``ftol`` are NLopt's relative tolerances on x and
    f; ``stopval`` stops at the first f <= stopval; ``local_algorithm`` is the local
    optimiser of algorithms that need one (``"G_MLSL_LDS"``, ``"AUGLAG"``).
    ``progress=True`` shows a tqdm bar of the evaluations with the best value so far.

    ``constraints`` are callables ``c(x)``, feasible where ``c(x) <= 0`` (to
    ``constraint_tol``); with a gradient-based algorithm each returns ``(value,
    gradient)``. Only NLopt's constrained algorithms take them (``LD_SLSQP``, ``LD_MMA``,
    ``LD_CCSAQ``, ``LN_COBYLA``, ``GN_ISRES``, ``AUGLAG``).

    The objective must return finite values. A failed stride (``StrideError``) at a trial
    point is infeasible: it gets ``penalty`` (see the module docstring).
    """
    if not callable(objective):
        raise TypeError(f"objective: expected a callable f(x) -> float, got {objective!r}")
    x0, b = _start_and_bounds(x0, bounds)
    n = len(x0)
    _algorithm(algorithm)
    if local_algorithm is not None:
        check.choice("local_algorithm", local_algorithm, algorithms())
    max_evaluations = check.count("max_evaluations", max_evaluations)
    xtol = check.nonnegative("xtol", xtol)
    ftol = check.nonnegative("ftol", ftol)
    stopval = -np.inf if stopval is None else check.finite("stopval", stopval)
    step = np.zeros(0) if initial_step is None else check.vector("initial_step", initial_step, n)
    uses_gradient = _core.minimize_algorithm_uses_gradient(algorithm)
    if uses_gradient and gradient is None:
        raise ValueError(f"gradient: the algorithm {algorithm} uses gradients; give gradient= "
                         "(a callable, or True when the objective returns (value, gradient)), "
                         "or choose a derivative-free algorithm (LN_..., GN_...)")
    if gradient is not None and gradient is not True and not callable(gradient):
        raise TypeError(f"gradient: expected None, True or a callable g(x), got {gradient!r}")
    constraints = tuple(constraints)
    for c in constraints:
        if not callable(c):
            raise TypeError(f"constraints: expected callables c(x) (<= 0 feasible), got {c!r}")
    constraint_tol = check.positive("constraint_tol", constraint_tol)
    penalty = None if penalty is None else check.finite("penalty", penalty)

    bar = None
    if progress:
        from tqdm.auto import tqdm
        bar = tqdm(total=max_evaluations, desc=f"tune ({algorithm})", leave=False)
    best = [np.inf]
    worst = [-np.inf]
    failures = [0]

    def value(x):
        try:
            v = objective(x)
        except (_core.StrideError, _core.ConvergenceError) as e:
            failures[0] += 1
            if penalty is not None:
                return penalty, np.zeros(n)
            if not np.isfinite(worst[0]):
                raise ValueError(f"x0: the objective fails at the starting point {x.tolist()} "
                                 f"({type(e).__name__}: {e}); start from a feasible point") from e
            return worst[0] + abs(worst[0]) + 1.0, np.zeros(n)
        if gradient is True:
            v, g = v
            v, g = float(v), np.asarray(g, float)
        else:
            v, g = float(v), None
        if np.isfinite(v):
            worst[0] = max(worst[0], v)
        return v, g

    def f(x):
        x = np.array(x, float)
        v, g = value(x)
        if uses_gradient:
            if g is None:
                g = np.asarray(gradient(x), float)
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
                           float(stopval), step, [_constraint(c, uses_gradient) for c in constraints],
                           float(constraint_tol))
    finally:
        if bar is not None:
            bar.close()
    res = TuneResult(x=np.array(r.x), fun=float(r.fun), code=int(r.code), message=r.message,
                     evaluations=int(r.evaluations), history=np.array(r.history_f),
                     history_x=np.array(r.history_x).reshape(-1, n), algorithm=algorithm,
                     failures=failures[0], max_constraint=float(r.max_constraint))
    owner = objective if isinstance(objective, SpectralRadius) else getattr(objective, "__self__", None)
    if isinstance(owner, SpectralRadius):      # the objective or its value_and_gradient
        res.eigenvalues = owner.eigenvalues(res.x)
    return res


def _constraint(c, uses_gradient):
    def wrapped(x):
        out = c(np.array(x, float))
        if uses_gradient:
            v, g = out
            return float(v), np.asarray(g, float)
        return float(out)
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
    objectives = tuple(objectives)
    if not objectives:
        raise ValueError("objectives: expected at least one")
    for f in objectives:
        if not callable(f):
            raise TypeError(f"objectives: expected SpectralRadius objectives or callables, got {f!r}")
    x0, b = _start_and_bounds(x0, bounds)
    n = len(x0)
    _algorithm(algorithm)
    uses_gradient = _core.minimize_algorithm_uses_gradient(algorithm)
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
            for f in fns:
                try:
                    r = f(np.array(x, float))
                    out.append((float(r[0]), np.asarray(r[1], float)) if uses_gradient else (float(r), None))
                except (_core.StrideError, _core.ConvergenceError):
                    if top[0] is None:
                        raise
                    failures[0] += 1
                    out.append((top[0], np.zeros(n)))
            cache["key"], cache["out"] = key, out
            trials_x.append(np.array(x, float))
            trials_f.append(max(v for v, _ in out))
        return cache["out"]

    try:
        v0 = [v for v, _ in evaluate(x0)]
    except (_core.StrideError, _core.ConvergenceError) as e:
        raise ValueError(f"x0: an objective fails at the starting point {x0.tolist()} "
                         f"({type(e).__name__}: {e}); start from a feasible point") from e
    F0 = max(v0)
    top[0] = F0 + 1.0 + abs(F0)
    if t_bounds is None:
        t_lo, t_hi = min(v0) - 10.0 * (1.0 + abs(F0)), top[0]
    else:
        t_lo, t_hi = (check.finite("t_bounds", t) for t in t_bounds)
        if not t_lo < t_hi or not t_lo <= F0 <= t_hi:
            raise ValueError(f"t_bounds: expected lower < upper around max_k f_k(x0) = {F0}, got {t_bounds!r}")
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
    are matched to the nearest computed eigenvalues. ``z`` must stay a fixed point for
    every x (feedback that vanishes at the gait, as in (32)-(33)), unless
    ``resolve=True``: then the fixed point is re-solved at each x (warm-started from the
    last one; the fixed point's dependence on x is then not in the gradient, which
    is exact only for ``resolve=False``). A stride that fails, or a fixed point that
    cannot be found, gives ``penalty`` (finite, so NLopt can go on).
    """

    def __init__(self, P, z, parameters, *, trivial=(), resolve=False, penalty=10.0, fd_step=1e-6):
        from .return_map import ReturnMap
        if not isinstance(P, ReturnMap):
            raise TypeError(f"P: expected a stridemap.ReturnMap, got {type(P).__name__}")
        self.P = P
        self.z = check.vector("z", z, P.dim).copy()
        if isinstance(parameters, str):
            parameters = (parameters,)
        parameters = tuple(parameters)
        if not parameters:
            raise ValueError("parameters: expected at least one policy parameter name")
        for p in parameters:
            check.choice("parameters", p, P.alpha_names)
        self.parameters = parameters
        self.index = [P.alpha_names.index(p) for p in parameters]
        self.trivial = tuple(float(t) for t in trivial)
        if len(self.trivial) >= P.dim:
            raise ValueError(f"trivial: at most {P.dim - 1} structural eigenvalues, got {len(self.trivial)}")
        self.resolve = bool(resolve)
        self.penalty = check.finite("penalty", penalty)
        self.fd_step = check.positive("fd_step", fd_step)
        self.alpha0 = np.array(P.alpha, float)

    def alpha(self, x):
        x = check.vector("x", x, len(self.parameters))
        a = self.alpha0.copy()
        a[self.index] = x
        return a

    def _jacobian(self, alpha):
        z = self.z
        if self.resolve:
            from .gait import fixed_point
            fp = fixed_point(self.P, z, alpha=dict(zip(self.P.alpha_names, alpha)), tol=1e-10)
            z = self.z = np.array(fp.z)
        return np.array(self.P.evaluate(z, alpha, derivatives="state").jacobian)

    def _nontrivial(self, A):
        w, V = np.linalg.eig(A)
        keep = np.ones(len(w), bool)
        for t in self.trivial:
            d = np.where(keep, np.abs(w - t), np.inf)
            keep[int(np.argmin(d))] = False
        return w, V, keep

    def eigenvalues(self, x):
        """The non-trivial closed-loop eigenvalues at x, by decreasing modulus."""
        w, _, keep = self._nontrivial(self._jacobian(self.alpha(x)))
        w = w[keep]
        return w[np.argsort(-np.abs(w))]

    def __call__(self, x):
        try:
            w, _, keep = self._nontrivial(self._jacobian(self.alpha(x)))
        except (_core.StrideError, _core.ConvergenceError):
            return self.penalty
        return float(np.max(np.abs(w[keep])))

    def value_and_gradient(self, x):
        """(rho, d rho / dx) by the eigenvalue perturbation formula (see the module)."""
        a = self.alpha(x)
        A = self._jacobian(a)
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
            dA = (self._jacobian(ap) - self._jacobian(am)) / (2 * h)
            dlam = (u @ dA @ v) / (u @ v)
            g[j] = float(np.real(np.conj(lam) * dlam) / abs(lam))
        return float(abs(lam)), g


def worst_case(*objectives):
    """``x -> max_k f_k(x)``: the worst of several objectives (derivative-free only)."""
    if not objectives:
        raise ValueError("objectives: expected at least one")
    for f in objectives:
        if not callable(f):
            raise TypeError(f"objectives: expected callables, got {f!r}")

    def f(x):
        return max(float(o(x)) for o in objectives)
    return f
