"""Robust objectives: aggregates over training and held-out scenarios, the peak of a
quantity along a trajectory, and the sampled basin fraction of a closed loop."""
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np
from scipy.linalg import solve_discrete_lyapunov

from ... import _core
from ..._util import validate as check
from ..._util.progress import check_progress, progress as progress_bar
from ...analysis import basin
from ...maps.return_map import ReturnMap
from .values import TRIAL_FAILURES, real

__all__ = ["Scenarios", "ScenarioReport", "trajectory_peak", "BasinFraction"]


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
        except TRIAL_FAILURES as e:
            return None, f"{type(e).__name__}: {e}", None
        details = None
        if isinstance(out, tuple):
            if len(out) != 2 or not isinstance(out[1], dict):
                raise TypeError(f"{name}: expected a number or (number, dict of details), got {check.show(out)}")
            out, details = out
        return real(name, out, x), "", details

    def evaluate(self, x, which="training", *, progress=None):
        """A :class:`ScenarioReport` of the set ``which`` ("training" or "held_out") at x.

        Parameters
        ----------
        progress : bool or None, optional
            A bar of the scenarios run; None
            shows it in a terminal or a notebook only (docs/progress.md).
            The objective's own calls (by :func:`tune`) show none.
        """
        check.choice("which", which, ("training", "held_out"))
        x = check.vector("x", x)
        progress = check_progress(progress)
        scen = self.training if which == "training" else self.held_out
        outs = []
        with progress_bar(progress, total=len(scen), desc=f"scenarios ({which})", unit="scenario") as bar:
            if self.threads > 1 and len(scen) > 1:
                with ThreadPoolExecutor(self.threads) as pool:
                    for out in pool.map(lambda s: self._one(x, s), scen):   # in order, as they finish
                        outs.append(out)
                        bar.update(1)
            else:
                for s in scen:
                    outs.append(self._one(x, s))
                    bar.update(1)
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

    def report(self, x, which="training", *, progress=None):
        """The same as :meth:`evaluate` (the name :func:`tune` calls).

        Parameters
        ----------
        progress : bool or None, optional
            As for :meth:`evaluate`.
        """
        return self.evaluate(x, which, progress=progress)

    def __call__(self, x):
        rep = self.last = self.evaluate(x, progress=False)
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
    :class:`stridemap.studies.minitaur.VppDlqr`, a :class:`stridemap.basin.ClosedLoop` or any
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
                                                 max_strides=self.max_strides, threads=self.threads, progress=False)
        self.last = (conv, status, strides)
        return float(np.mean(conv))

    def __call__(self, x):
        return 1.0 - self.fraction(x)
