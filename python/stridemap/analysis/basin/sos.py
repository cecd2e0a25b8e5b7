"""The sum-of-squares (SOS) estimate (3.22) of seed 002 (section 3.4) of the basin of
attraction of a closed-loop return map's fixed point, on its second-order Taylor model
(:mod:`.taylor`): a quadratic Lyapunov function ``V(dx) = dx' S dx`` and the largest
``rho`` such that ``{V <= rho}`` lies in ``{V(f(dx)) - V(dx) <= -eps |dx|^2}``, certified
by a SOS multiplier ``s(dx) = dx' M dx``:
``-(V(f(dx)) - V(dx) + eps |dx|^2) - s(dx) (rho - V(dx))`` is SOS. Alternating rho-steps
(bisection on rho, V fixed) and V-steps (s and rho fixed, V re-optimised). cvxpy with
Clarabel (or SCS). Optional quadratic domain constraints (:mod:`.constraints`) must hold
on the whole set.
"""
import math
from dataclasses import dataclass, field

import numpy as np

from ... import _core
from ..._util import validate as check
from ..._util.quadratic import quadratic_form
from ..._util.progress import check_progress, progress as progress_bar
from .constraints import QuadraticConstraint
from .sampling import sample_ellipsoid
from .taylor import TaylorModel

__all__ = ["SosEstimate", "sos_estimate"]


# --- polynomial bookkeeping for the SOS programs (generic in the dimension) ----------------

class _Monomials:
    """Monomials of degree 2..4 in n variables, as exponent tuples with an index, and the
    Gram basis m(x) = (x_1..x_n, x_i x_j for i <= j) whose products span them."""

    def __init__(self, n):
        self.n = n
        eye = np.eye(n, dtype=int)
        self.basis = [tuple(eye[i]) for i in range(n)] + \
                     [tuple(eye[i] + eye[j]) for i in range(n) for j in range(i, n)]
        idx = {}
        for a in self.basis:
            for b in self.basis:
                idx.setdefault(tuple(np.add(a, b)), len(idx))
        self.index = idx
        self.count = len(idx)
        N = len(self.basis)
        G = np.zeros((self.count, N * N))
        for i, a in enumerate(self.basis):
            for j, b in enumerate(self.basis):
                G[idx[tuple(np.add(a, b))], i * N + j] += 1.0
        self.gram_map = G   # coefficients = gram_map @ vec_C(Gram)

    def quadratic_products(self, polys):
        """Coefficient matrix C (count, n*n) with C @ vec_C(S) the coefficients of
        sum_ij S_ij polys[i] polys[j]; ``polys`` are dicts {exponent: coefficient}."""
        n = len(polys)
        C = np.zeros((self.count, n * n))
        for i in range(n):
            for j in range(n):
                for ea, ca in polys[i].items():
                    for eb, cb in polys[j].items():
                        C[self.index[tuple(u + v for u, v in zip(ea, eb))], i * n + j] += ca * cb
        return C

    def form_times(self, S):
        """Coefficient matrix C (count, n*n) with C @ vec_C(M) the coefficients of
        (x' M x)(x' S x)."""
        n = self.n
        if not hasattr(self, "_idx4"):
            eye = np.eye(n, dtype=int)
            self._idx4 = np.array([self.index[tuple(eye[a] + eye[b] + eye[i] + eye[j])]
                                   for a in range(n) for b in range(n)
                                   for i in range(n) for j in range(n)]).reshape(n * n, n * n)
        C = np.zeros((self.count, n * n))
        cols = np.repeat(np.arange(n * n), n * n)
        np.add.at(C, (self._idx4.reshape(-1), cols), np.tile(np.asarray(S, float).reshape(-1), n * n))
        return C

    def linear_polys(self, A):
        eye = np.eye(self.n, dtype=int)
        return [{tuple(eye[j]): A[i, j] for j in range(self.n) if A[i, j] != 0.0} for i in range(self.n)]

    def taylor_polys(self, A, H):
        eye = np.eye(self.n, dtype=int)
        polys = []
        for i in range(self.n):
            p = {tuple(eye[j]): A[i, j] for j in range(self.n)}
            for j in range(self.n):
                for k in range(self.n):
                    e = tuple(eye[j] + eye[k])
                    p[e] = p.get(e, 0.0) + 0.5 * H[i, j, k]
            polys.append(p)
        return polys


def _vecC(X):
    import cvxpy as cp
    return cp.vec(X, order="C")


# --- the SOS estimate (3.22) ---------------------------------------------------------------

@dataclass
class SosEstimate:
    """``{dx : dx' S dx <= rho}``, certified on the Taylor model ``taylor``: with
    ``s(dx) = dx' M dx`` (M PSD) and Gram matrix ``gram`` (PSD),
    ``-(V(f(dx)) - V(dx) + eps |dx|^2) - s(dx) (rho - V(dx)) = m(dx)' gram m(dx)``."""

    S: np.ndarray
    rho: float
    eps: float
    M: np.ndarray
    gram: np.ndarray
    taylor: TaylorModel
    history: list = field(default_factory=list)   #: (step, rho, trace(D S D)/rho) per step
    certificate_residual: float = float("nan")   #: max |coefficient mismatch| (scaled)
    gram_min_eigenvalue: float = float("nan")     #: min eigenvalue of gram and M (scaled)
    scale: np.ndarray = None   #: D: the Gram basis m is in xi = dx / D (V~ has unit diagonal at S0)
    constraints: list = field(default_factory=list)   #: QuadraticConstraint s certified on the set
    sigma: np.ndarray = None   #: their S-procedure multipliers
    solver_failures: int = 0   #: solves that failed inside the solver, counted as infeasible

    @property
    def z_star(self):
        return self.taylor.z_star

    def V(self, dx):
        dx = np.asarray(dx, float)
        return quadratic_form(dx, self.S)

    def contains(self, z):
        """Whether the states z (rows) lie in the estimate (z, not dx)."""
        return self.V(np.asarray(z, float) - self.z_star) <= self.rho

    def decrease(self, dx):
        """``V(f(dx)) - V(dx) + eps |dx|^2`` on the Taylor model (<= 0 inside)."""
        dx = np.asarray(dx, float)
        return self.V(self.taylor(dx)) - self.V(dx) + self.eps * np.sum(dx * dx, axis=-1)

    def semi_axes(self):
        """Semi-axis lengths of the ellipsoid (in the units of dx), largest first."""
        return np.sort(np.sqrt(self.rho / np.linalg.eigvalsh(self.S)))[::-1]


class _SosProgram:
    """The SOS programs of (3.22) for one Taylor model, in the scaled coordinates
    dx = D xi (D = diag(scale)) where V has a unit diagonal at the start."""

    def __init__(self, taylor, D, eps, solver, constraints=()):
        n = taylor.dim
        # constraints in xi: g0 - margin + (D grad)' xi + 1/2 xi' (D hess D) xi
        self.constraints = [(c.g0 - c.margin, D * c.grad, D[:, None] * c.hess * D[None, :])
                            for c in constraints]
        self.n, self.D, self.eps, self.solver = n, D, eps, solver
        self.failures = 0   #: solves that failed inside the solver (counted as infeasible)
        Di = 1.0 / D
        # f~(xi) = D^-1 f(D xi): A~ = D^-1 A D, H~_ijk = H_ijk D_j D_k / D_i
        self.A = Di[:, None] * taylor.A * D[None, :]
        self.H = taylor.H * D[None, :, None] * D[None, None, :] * Di[:, None, None]
        self.mono = _Monomials(n)
        mono = self.mono
        self.C_f = mono.quadratic_products(mono.taylor_polys(self.A, self.H))     # V(f(x))
        self.C_x = mono.quadratic_products(mono.linear_polys(np.eye(n)))          # V(x)
        self.c_eps = self.C_x @ (eps * np.diag(D * D)).reshape(-1)                # eps |D xi|^2

    def rho_problem(self, S):
        """Feasibility in (M, Gram) for fixed S, with rho a cvxpy Parameter."""
        import cvxpy as cp
        n, N = self.n, len(self.mono.basis)
        M = cp.Variable((n, n), symmetric=True)
        G = cp.Variable((N, N), symmetric=True)
        rho = cp.Parameter(nonneg=True)
        C_sV = self.mono.form_times(S) @ _vecC(M)
        lhs = -(self.C_f - self.C_x) @ S.reshape(-1) - self.c_eps - rho * (self.C_x @ _vecC(M)) + C_sV
        cons = [M >> 0, G >> 0, self.mono.gram_map @ _vecC(G) == lhs]
        sig = cp.Variable(len(self.constraints), nonneg=True) if self.constraints else None
        for k, (g0, c, Hc) in enumerate(self.constraints):
            cons += self._constraint_block(g0 - sig[k] * rho, c, 0.5 * Hc + sig[k] * S)
        return cp.Problem(cp.Minimize(0), cons), rho, M, G, sig

    def _constraint_block(self, w00, c, W11):
        """S-procedure for {V <= rho} inside {g >= 0} with a constant multiplier sigma:
        g(xi) - sigma (rho - V(xi)) = [1; xi]' W [1; xi] with W PSD."""
        import cvxpy as cp
        n = self.n
        W = cp.Variable((n + 1, n + 1), symmetric=True)
        return [W >> 0, W[0, 0] == w00, 2 * W[0, 1:] == c, W[1:, 1:] == W11]

    def v_problem(self, M, rho, objective, sig=None):
        """(S, Gram) for fixed multiplier M and rho, minimising trace(S) or max eig(S)."""
        import cvxpy as cp
        n, N = self.n, len(self.mono.basis)
        S = cp.Variable((n, n), symmetric=True)
        G = cp.Variable((N, N), symmetric=True)
        C_sV = self.mono.form_times(M) @ _vecC(S)
        lhs = -(self.C_f - self.C_x) @ _vecC(S) - self.c_eps - rho * (self.C_x @ M.reshape(-1)) + C_sV
        obj = cp.trace(S) if objective == "trace" else cp.lambda_max(S)
        cons = [G >> 0, self.mono.gram_map @ _vecC(G) == lhs]
        for k, (g0, c, Hc) in enumerate(self.constraints):
            cons += self._constraint_block(g0 - sig[k] * rho, c, 0.5 * Hc + sig[k] * S)
        return cp.Problem(cp.Minimize(obj), cons), S, G

    def solve(self, prob):
        """Whether the solver proves the program feasible; an inaccurate solution or a
        solver failure counts as infeasible (the bisection then stays conservative)."""
        import warnings
        import cvxpy as cp
        try:
            with warnings.catch_warnings():
                warnings.filterwarnings("ignore", message="Solution may be inaccurate")
                prob.solve(solver=self.solver)
        except cp.error.SolverError:
            return False
        except BaseException as e:
            # A solver written in Rust (Clarabel) reports an internal failure as a pyo3
            # PanicException, which derives from BaseException, not Exception (Clarabel
            # 0.10 and 0.11 panic in their eigendecomposition on some of the Minitaur
            # programs, depending on the version and the BLAS). Like a SolverError it
            # proves nothing, so it counts as infeasible: only certificates the solver
            # returned as optimal are ever used. The count is kept in
            # SosEstimate.solver_failures, so that it is not silent.
            if type(e).__name__ != "PanicException":
                raise
            self.failures += 1
            return False
        return prob.status == cp.OPTIMAL

    def check(self, S, M, G, rho):
        """Coefficient mismatch and smallest eigenvalues of the certificate (scaled)."""
        lhs = (-(self.C_f - self.C_x) @ S.reshape(-1) - self.c_eps - rho * (self.C_x @ M.reshape(-1))
               + self.mono.form_times(S) @ M.reshape(-1))
        res = float(np.max(np.abs(self.mono.gram_map @ G.reshape(-1) - lhs)))
        return res, float(min(np.linalg.eigvalsh(G)[0], np.linalg.eigvalsh(M)[0]))


def _initial_lyapunov(A, Q=None):
    from scipy.linalg import solve_discrete_lyapunov
    n = A.shape[0]
    Q = np.eye(n) if Q is None else Q
    return solve_discrete_lyapunov(A.T, Q)


def _taylor_upper_bound(taylor, S, eps, rng, samples=20000):
    """min V over sampled points where the Taylor model violates the decrease: an upper
    bound on any certifiable rho for this V (inf if no violation found)."""
    n = taylor.dim
    L = np.linalg.cholesky(np.linalg.inv(S))
    best = np.inf
    for r in np.geomspace(1e-3, 1e3, 25):
        d = rng.standard_normal((samples // 25, n))
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        dx = math.sqrt(r) * d @ L.T                          # V(dx) = r
        viol = (quadratic_form(taylor(dx), S) - r
                + eps * np.sum(dx * dx, axis=1)) > 0
        if np.any(viol):
            best = min(best, r)
            break
    return best


def _sampled_level(taylor, S, rho, eps, constraints, rng, samples=4000):
    """The largest level <= rho below which no sampled point of {V <= rho} violates the
    decrease of the Taylor model or a constraint. The solver accepts programs to its own
    tolerance; where the certified polynomial's coefficients fall below it (a nearly
    linear model over a huge set), the certificate can cover points that violate the
    decrease, which this check finds."""
    dx = np.vstack([sample_ellipsoid(S, rho, samples // 2, rng, distribution=d) for d in ("volume", "level")])
    v = quadratic_form(dx, S)
    fx = taylor(dx)
    bad = (quadratic_form(fx, S) - v + eps * np.sum(dx * dx, axis=1)) > 0
    for c in constraints:
        bad |= c(dx) < 0
    return float(min(rho, np.min(v[bad]) * (1 - 1e-9))) if np.any(bad) else float(rho)


def sos_estimate(taylor, S0=None, *, eps=None, constraints=(), iterations=4, objective="trace",
                 solver="CLARABEL", rho_rtol=1e-3, seed=0, progress=None):
    """SOS estimate (3.22) of the basin of the Taylor model ``taylor``.

    ``S0``: initial quadratic Lyapunov function (default: the solution of
    ``A' S A - S = -I`` in the coordinates scaled by ``taylor.step``'s scale). ``eps``
    (units of V per |dx|^2): default 1e-3 times the smallest eigenvalue of the linear
    decrease ``S0 - A' S0 A``. Each of ``iterations`` rounds is a rho-step (the largest
    rho for which the SOS program in (M, Gram) is feasible, by bisection to
    ``rho_rtol``, started from a sampled upper bound) and a V-step (multiplier and rho
    fixed, S re-optimised to minimise trace(D S D)/rho or its largest eigenvalue,
    ``objective`` "trace" or "ball"; the previous S is feasible, so the estimate never
    gets worse in that measure). The certificate is re-checked numerically at the end, and
    the decrease (and the constraints) are sampled on the set: a sampled violation, which
    means the solver accepted the program beyond its accuracy, lowers rho below it
    (``history`` then ends with a "sampled" step).

    ``constraints``: :class:`QuadraticConstraint` s that must hold on the whole set
    (the stride's domain, e.g. :func:`touchdown_clearance`), each certified by the
    S-procedure with a constant multiplier: ``g - sigma (rho - V)`` is a PSD quadratic
    form in (1, dx) (lossless for one quadratic constraint).

    Parameters
    ----------
    taylor : TaylorModel
        The model of the closed loop (:func:`taylor_model`).
    S0 : array_like, shape (n, n), optional
        Initial Lyapunov matrix (positive definite).
    eps : float, optional
        Required decrease per |dx|^2.
    constraints : sequence of QuadraticConstraint
        Constraints certified on the set.
    iterations : int
        Rounds of rho-step and V-step.
    objective : {"trace", "ball"}
        The V-step's measure.
    solver : str
        The cvxpy solver.
    rho_rtol : float
        Relative tolerance of the bisection on rho.
    seed : int
        Seed of the sampled checks.
    progress : bool or None, optional
        A bar of the rounds made (each a rho-step, then a V-step but in the last, out of
        ``iterations``); None shows it in a terminal or a notebook only
        (docs/progress.md).

    Returns
    -------
    SosEstimate
        ``S`` and ``rho`` of the set {dx' S dx <= rho}, the multipliers, the history.

    Raises
    ------
    ValueError
        A bad argument, naming it, or an infeasible first program.
    """
    check.choice("objective", objective, ("trace", "ball"))
    if not isinstance(taylor, TaylorModel):
        raise TypeError(f"taylor: expected a basin.TaylorModel, got {type(taylor).__name__}")
    import cvxpy as cp
    check.choice("solver", solver, cp.installed_solvers())
    iterations = check.count("iterations", iterations)
    progress = check_progress(progress)
    rho_rtol = check.positive("rho_rtol", rho_rtol)
    eps = check.optional(check.positive, "eps", eps)
    if isinstance(constraints, QuadraticConstraint):
        constraints = [constraints]
    n = taylor.dim
    A = taylor.A
    if np.max(np.abs(np.linalg.eigvals(A))) >= 1.0:
        raise ValueError("taylor: the linearisation is not stable (spectral radius >= 1)")
    rng = np.random.default_rng(seed)
    if S0 is None:
        D0 = taylor.step / taylor.step.max()
        Dinv = np.diag(1.0 / D0)
        S0 = Dinv @ _initial_lyapunov(np.diag(1 / D0) @ A @ np.diag(D0)) @ Dinv
    S0 = check.array("S0", S0, (n, n))
    S = 0.5 * (S0 + S0.T)
    if np.linalg.eigvalsh(S)[0] <= 0:
        raise ValueError("S0: must be a symmetric positive definite (n, n) matrix")
    if eps is None:
        eps = 1e-3 * float(np.linalg.eigvalsh(S - A.T @ S @ A)[0])
    eps = float(eps)
    if not eps > 0:
        raise ValueError(f"eps: must be > 0 (S0 - A' S0 A must be positive definite), got {eps}")
    # scaled coordinates: V has a unit diagonal at S0
    D = 1.0 / np.sqrt(np.diag(S))
    constraints = list(constraints)
    for c in constraints:
        if not isinstance(c, QuadraticConstraint):
            raise TypeError("constraints: expected basin.QuadraticConstraint objects")
        if not c.g0 - c.margin > 0:
            raise ValueError(f"constraints: {c.name} is not satisfied at the fixed point")
    prog = _SosProgram(taylor, D, eps, solver, constraints)
    Ds = np.diag(D)
    St = Ds @ S @ Ds
    history = []
    rho, M, G = 0.0, None, None
    with progress_bar(progress, total=int(iterations), desc="sos_estimate", unit="round") as bar:
        for it in range(int(iterations)):
            prob, rho_p, Mv, Gv, sigv = prog.rho_problem(St)
            snap = lambda: (Mv.value.copy(), Gv.value.copy(),
                            None if sigv is None else np.maximum(sigv.value, 0.0).copy())
            S_raw = np.diag(1 / D) @ St @ np.diag(1 / D)
            hi = _taylor_upper_bound(taylor, S_raw, eps, rng)
            lo = rho if it > 0 else 0.0
            best = None
            if it > 0:
                rho_p.value = lo
                if prog.solve(prob):
                    best = snap()
            if not np.isfinite(hi):
                hi = max(1.0, 10 * lo)
                while True:
                    rho_p.value = hi
                    if not prog.solve(prob):
                        break
                    lo, best, hi = hi, snap(), 10 * hi
            if best is None:
                # find any feasible level first (the certificate always exists near 0)
                t = hi
                for _ in range(60):
                    t *= 0.5
                    rho_p.value = t
                    if prog.solve(prob):
                        lo, best = t, snap()
                        break
                if best is None:
                    raise _core.ConvergenceError("sos_estimate: no feasible rho found")
                hi = min(hi, 2 * lo)
            while hi - lo > rho_rtol * lo:
                mid = 0.5 * (lo + hi)
                rho_p.value = mid
                if prog.solve(prob):
                    lo, best = mid, snap()
                else:
                    hi = mid
            rho, (M, G, sig) = lo, best
            history.append(("rho", rho, float(np.trace(St) / rho)))
            bar.update(1)
            bar.set_postfix_str(f"rho = {rho:.4g}")
            if it == iterations - 1:
                break
            vprob, Sv, Gv2 = prog.v_problem(M, rho, objective, sig)
            if not prog.solve(vprob):
                break
            St_new = 0.5 * (Sv.value + Sv.value.T)
            if np.linalg.eigvalsh(St_new)[0] <= 0:
                break
            St = St_new
            G = Gv2.value.copy()
            history.append(("V", rho, float(np.trace(St) / rho)))
    res, mineig = prog.check(St, M, G, rho)
    S_raw = np.diag(1 / D) @ St @ np.diag(1 / D)
    M_raw = np.diag(1 / D) @ M @ np.diag(1 / D)
    S_raw = 0.5 * (S_raw + S_raw.T)
    sampled = _sampled_level(taylor, S_raw, rho, eps, constraints, rng)
    if sampled < rho:
        rho = sampled
        history.append(("sampled", rho, float(np.trace(St) / rho) if rho > 0 else float("inf")))
    return SosEstimate(S=S_raw, rho=float(rho), eps=eps, M=M_raw, gram=G,
                       taylor=taylor, history=history, certificate_residual=res,
                       gram_min_eigenvalue=mineig, scale=D, constraints=constraints,
                       sigma=None if sig is None else np.asarray(sig), solver_failures=prog.failures)
