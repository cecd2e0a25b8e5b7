"""Basins of attraction of closed-loop return maps and safe gait transitions (seed 002,
section 3.4, Appendix B, section 4.2).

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
  domain constraints (:class:`QuadraticConstraint`) must hold on the whole set; for the
  Minitaur, :func:`touchdown_clearance` (a stride that starts with the anterior hip
  below its touchdown height falls, which the smooth Taylor model cannot see).
- :func:`sampling_estimate`: the true closed-loop map iterated in the core's parallel
  batch from many initial states; the converged set and the largest sublevel set of V
  inside it. This is the ground truth the SOS set is held to.

Deltas ``dx = z - z*`` are in the section coordinates of the map (for the Minitaur
``(q1p, q2p, q3, dq1p, dq2p, dq3)``, rad and rad/s, (B.1)); ``|dx|`` is the Euclidean
norm in those units, as in (3.22).

Then :func:`transition_matrix` (Table 4.4: which fixed point lies in which other's
estimated BoA) and :func:`transition_simulation` (Figs 4.10-4.11: switch the
controller's target gait and check the motor and friction limits stride by stride).

Quick start::

    import stridemap as sm
    from stridemap import basin
    C = basin.table_controller(2.25)           # DLQR (alpha_3) at the Table 4.2 gait
    T = basin.taylor_model(C)                   # A, H, with the FD step verified
    est = basin.sos_estimate(T)                 # V = dx' S dx <= rho, as in the thesis
    T, g, est = basin.minitaur_estimate(C)      # ... with the touchdown-clearance constraint
    smp = basin.sampling_estimate(C, est.S, 8 * est.rho, samples=200)
"""
import math
import re
from dataclasses import dataclass, field

import numpy as np

from . import _core
from . import _sweep_engine
from . import _validate as check

__all__ = [
    "ClosedLoop", "TaylorModel", "taylor_model", "SosEstimate", "sos_estimate",
    "QuadraticConstraint", "quadratic_constraint", "touchdown_clearance",
    "SamplingEstimate", "sampling_estimate", "sample_ellipsoid", "transition_matrix",
    "plot_transition_matrix", "TransitionResult", "transition_simulation",
    "simulated_transition_matrix", "iterate", "table_controller", "minitaur_estimate",
    "TABLE_4_2_SPEEDS", "APPENDIX_B", "appendix_b_quadratic", "TABLE_4_4",
]


def _progress(iterable, show, **kw):
    if not check.flag("progress", show):
        return iterable
    from tqdm.auto import tqdm
    return tqdm(iterable, **kw)


# --- the closed loop ------------------------------------------------------------------

class ClosedLoop:
    """The closed-loop return map ``F(z) = P(z, r - K (z - z*))`` of a stride controller
    with a linear law on some of the map's parameters (a
    :class:`stridemap.minitaur.VppDlqr`, or any object with ``P``, ``z_star``, ``K``,
    ``columns`` and ``r``).

    ``F`` and its exact Jacobian ``dF/dz = dP/dz - dP/dalpha[:, columns] K``
    (chain rule on the core's exact Jacobians), and :meth:`batch` for many states in
    parallel (each sample gets its own alpha).
    """

    def __init__(self, controller):
        for name in ("P", "z_star", "K", "columns", "r"):
            if not hasattr(controller, name):
                raise TypeError(f"controller: needs attribute {name!r} (e.g. a minitaur.VppDlqr)")
        from .return_map import ReturnMap
        if not isinstance(controller.P, ReturnMap):
            raise TypeError(f"controller: its P must be a stridemap ReturnMap, got {type(controller.P).__name__}")
        self.controller = controller
        self.P = controller.P
        self.dim = self.P.dim
        na = len(self.P.alpha_names)
        self.z_star = check.vector("controller.z_star", controller.z_star, self.dim)
        self.columns = [check.count("controller.columns", c, minimum=0, maximum=na - 1) for c in controller.columns]
        self.K = check.array("controller.K", controller.K, (len(self.columns), self.dim))
        self.r = check.vector("controller.r", controller.r, na)

    def alpha(self, z):
        """The map's parameters at the section state ``z`` (rows for a 2-D ``z``)."""
        z = check.array("z", z, finite=False)
        if z.ndim not in (1, 2) or z.shape[-1] != self.dim:
            raise ValueError(f"z: expected shape ({self.dim},) or (N, {self.dim}), got {z.shape}")
        a = np.broadcast_to(self.r, z.shape[:-1] + self.r.shape).copy()
        # einsum sums each row in the same order whatever the number of rows (a matrix
        # product may not), so batch rows are bitwise the single evaluations
        a[..., self.columns] -= np.einsum("...j,ij->...i", z - self.z_star, self.K)
        return a

    def __call__(self, z):
        z = check.vector("z", z, self.dim)
        return self.P(z, self.alpha(z))

    def jacobian(self, z):
        """``(F(z), dF/dz)`` from the exact state and parameter Jacobians."""
        z = check.vector("z", z, self.dim)
        z1, A, B = self.P.parameter_jacobian(z, self.alpha(z))
        return z1, A - B[:, self.columns] @ self.K

    def batch(self, Z, threads=None):
        """``(F(Z), status)`` for the rows of ``Z`` in parallel (status 0: completed)."""
        Z = check.array("Z", Z, (None, self.dim), finite=False)
        return self.P.batch(Z, self.alpha(Z), threads=threads)


def _closed_loop(c):
    return c if isinstance(c, ClosedLoop) else ClosedLoop(c)


# --- second-order Taylor model -----------------------------------------------------------

@dataclass
class TaylorModel:
    """``f(dx) = A dx + 1/2 H[:, j, k] dx_j dx_k``: the second-order Taylor model of a
    closed-loop return map at its fixed point ``z_star`` (``F(z* + dx) - z*``)."""

    z_star: np.ndarray
    A: np.ndarray              #: dF/dz at z* (exact)
    H: np.ndarray              #: d2F_i/dz_j dz_k (n, n, n), symmetric in (j, k)
    step: np.ndarray           #: FD steps used for H, per coordinate
    step_discrepancy: float    #: max |H(step) - H(step/2)| / max |H|
    asymmetry: float           #: max |H_ijk - H_ikj| / max |H| before symmetrising
    residual: float            #: |F(z*) - z*| (how exact the fixed point is)

    @property
    def dim(self):
        return self.A.shape[0]

    def __call__(self, dx):
        """f(dx) for one delta (n,) or rows (N, n)."""
        dx = np.asarray(dx, float)
        return dx @ self.A.T + 0.5 * np.einsum("ijk,...j,...k->...i", self.H, dx, dx)


def _positive_per_coordinate(name, value, n):
    """A positive number or n positive numbers, as an (n,) array."""
    a = check.array(name, value)
    if a.ndim == 0:
        a = np.full(n, float(a))
    if a.shape != (n,) or not np.all(a > 0):
        raise ValueError(f"{name}: expected a positive number or {n} positive numbers, got {value!r}")
    return a


def _jacobian_derivative(F, z, h):
    n = len(z)
    T = np.empty((n, n, n))
    for k in range(n):
        e = np.zeros(n)
        e[k] = h[k]
        Jp = F.jacobian(z + e)[1]
        Jm = F.jacobian(z - e)[1]
        T[:, :, k] = (Jp - Jm) / (2.0 * h[k])
    return T


def taylor_model(closed_loop, *, step=None, scale=None, max_discrepancy=1e-3):
    """Second-order Taylor model of ``closed_loop`` (a :class:`ClosedLoop` or a
    controller) at its fixed point.

    ``A`` is the exact Jacobian; ``H[:, :, k]`` is the central difference of the exact
    Jacobian along coordinate k with step ``step[k]`` (default ``1e-4 * scale[k]``,
    ``scale`` the per-coordinate size, default 0.05 rad for angles-like coordinates
    and 1 rad/s for the rest, i.e. ``max(0.05, 0.05 |z*_k|)``). The step is verified
    against half of it: the relative change of H (``step_discrepancy``, an estimate of
    the truncation + round-off error) must stay below ``max_discrepancy``, else a
    ``ValueError`` names ``step``. H is symmetrised in its last two indices; the
    asymmetry before that is reported (second independent check).
    """
    F = _closed_loop(closed_loop)
    z = F.z_star
    n = F.dim
    max_discrepancy = check.positive("max_discrepancy", max_discrepancy)
    scale = np.maximum(0.05, 0.05 * np.abs(z)) if scale is None else _positive_per_coordinate("scale", scale, n)
    step = 1e-4 * scale if step is None else _positive_per_coordinate("step", step, n)
    z1, A = F.jacobian(z)
    T1 = _jacobian_derivative(F, z, step)
    T2 = _jacobian_derivative(F, z, 0.5 * step)
    Tmax = max(np.max(np.abs(T2)), 1e-300)
    disc = float(np.max(np.abs(T1 - T2)) / Tmax)
    if disc > max_discrepancy:
        raise ValueError(f"step: H changes by {disc:.3g} (relative) between step and step/2; "
                         "choose another step")
    # Richardson: the central difference errs by O(h^2); (4 T(h/2) - T(h)) / 3 removes it.
    T = (4.0 * T2 - T1) / 3.0
    asym = float(np.max(np.abs(T - T.transpose(0, 2, 1))) / Tmax)
    H = 0.5 * (T + T.transpose(0, 2, 1))
    return TaylorModel(z_star=z.copy(), A=A, H=H, step=step, step_discrepancy=disc,
                       asymmetry=asym, residual=float(np.max(np.abs(z1 - z))))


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


# --- domain constraints ---------------------------------------------------------------------

@dataclass
class QuadraticConstraint:
    """``g(dx) = g0 + grad' dx + 1/2 dx' hess dx >= margin``: a quadratic model of a
    scalar condition on the section state that the stride needs (its domain), for
    :func:`sos_estimate` (``constraints=``)."""

    name: str
    g0: float
    grad: np.ndarray
    hess: np.ndarray
    margin: float = 0.0
    fun: object = None            #: the exact g(z), for checks

    def __call__(self, dx):
        dx = np.asarray(dx, float)
        return (self.g0 + dx @ self.grad + 0.5 * np.einsum("...i,ij,...j->...", dx, self.hess, dx)
                - self.margin)


def quadratic_constraint(fun, z_star, *, name="g", margin=0.0, scale=None, step=1e-3):
    """Second-order Taylor model of the scalar ``fun(z)`` at ``z_star`` by central
    differences of its values (steps ``step * scale``, scale as in
    :func:`taylor_model`) as a :class:`QuadraticConstraint` ``fun >= margin``."""
    if not callable(fun):
        raise TypeError(f"fun: expected a callable z -> float, got {fun!r}")
    z = check.array("z_star", z_star, ndim=1)
    n = len(z)
    if n == 0:
        raise ValueError("z_star: expected at least one coordinate")
    if not isinstance(name, str):
        raise TypeError(f"name: expected a string, got {name!r}")
    margin = check.finite("margin", margin)
    scale = np.maximum(0.05, 0.05 * np.abs(z)) if scale is None else _positive_per_coordinate("scale", scale, n)
    h = check.positive("step", step) * scale

    def value(x):
        return check.finite("fun(z)", fun(x))
    f0 = value(z)
    grad = np.empty(n)
    hess = np.empty((n, n))
    E = np.diag(h)
    for i in range(n):
        fp, fm = value(z + E[i]), value(z - E[i])
        grad[i] = (fp - fm) / (2 * h[i])
        hess[i, i] = (fp - 2 * f0 + fm) / h[i] ** 2
        for j in range(i):
            hess[i, j] = hess[j, i] = (value(z + E[i] + E[j]) - value(z + E[i] - E[j])
                                       - value(z - E[i] + E[j]) + value(z - E[i] - E[j])) / (4 * h[i] * h[j])
    return QuadraticConstraint(name=name, g0=f0, grad=grad, hess=hess, margin=margin, fun=fun)


def touchdown_clearance(closed_loop):
    """For a Minitaur closed loop: ``g(z)``, the height (m) of the anterior hip above its
    touchdown height ``l_a sin(theta_td_a)`` at the start of the stride (posterior
    liftoff), with l_a = l_p and theta_td_a = pi - theta_lo_p of (4.7). The anterior
    touchdown guard fires when the descending hip crosses that height, so a stride
    that starts with g <= 0 misses it and falls (the hip reaches the ground): the
    stride's domain, which a smooth Taylor model of the map does not see."""
    F = _closed_loop(closed_loop)
    m = F.P.model
    if not isinstance(m, _core.Minitaur):
        raise TypeError(f"closed_loop: expected a closed loop of a Minitaur, got a {m.name} map")
    names = F.P.alpha_names
    i_L, i_l = names.index("hip_spacing"), names.index("l_p")
    i_tx, i_ty = m.internal_index("toe_posterior_x"), m.internal_index("toe_posterior_y")

    def g(z):
        z = np.asarray(z, float)
        a = F.alpha(z)
        x0, p0, _ = F.P.lift(z)
        half = 0.5 * a[i_L]
        e = np.array([math.cos(x0[2]), math.sin(x0[2])])
        d = x0[:2] - half * e - np.array([p0[i_tx], p0[i_ty]])     # posterior toe -> hip
        theta_lo = math.atan2(d[1], d[0])
        return x0[1] + half * e[1] - a[i_l] * math.sin(math.pi - theta_lo)
    return g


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
        return np.einsum("...i,ij,...j->...", dx, self.S, dx)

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
        viol = (np.einsum("...i,ij,...j->...", taylor(dx), S, taylor(dx)) - r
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
    v = np.einsum("...i,ij,...j->...", dx, S, dx)
    fx = taylor(dx)
    bad = (np.einsum("...i,ij,...j->...", fx, S, fx) - v + eps * np.sum(dx * dx, axis=1)) > 0
    for c in constraints:
        bad |= c(dx) < 0
    return float(min(rho, np.min(v[bad]) * (1 - 1e-9))) if np.any(bad) else float(rho)


def sos_estimate(taylor, S0=None, *, eps=None, constraints=(), iterations=4, objective="trace",
                 solver="CLARABEL", rho_rtol=1e-3, seed=0, progress=False):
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
    """
    check.choice("objective", objective, ("trace", "ball"))
    if not isinstance(taylor, TaylorModel):
        raise TypeError(f"taylor: expected a basin.TaylorModel, got {type(taylor).__name__}")
    import cvxpy as cp
    check.choice("solver", solver, cp.installed_solvers())
    iterations = check.count("iterations", iterations)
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
    for it in _progress(range(int(iterations)), progress, desc="SOS", leave=False):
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


# --- sampling ----------------------------------------------------------------------------

def sample_ellipsoid(S, rho, n, rng=None, *, distribution="volume"):
    """``n`` points dx with ``dx' S dx <= rho``: uniform in the volume
    (``distribution="volume"``), or with V(dx) uniform in [0, rho] (``"level"``)."""
    S = check.array("S", S, ndim=2)
    d = S.shape[0]
    if S.shape != (d, d) or d == 0 or not np.allclose(S, S.T) or np.linalg.eigvalsh(S)[0] <= 0:
        raise ValueError(f"S: expected a symmetric positive definite matrix, got {S.tolist()}")
    rho = check.positive("rho", rho)
    n = check.count("n", n, minimum=0)
    check.choice("distribution", distribution, ("volume", "level"))
    if rng is not None and not isinstance(rng, np.random.Generator):
        rng = check.count("rng", rng, minimum=0, maximum=None)
    rng = np.random.default_rng(rng)
    u = rng.standard_normal((n, d))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    r = rng.random(n) ** (1.0 / d) if distribution == "volume" else np.sqrt(rng.random(n))
    L = np.linalg.cholesky(np.linalg.inv(S))
    return math.sqrt(rho) * (r[:, None] * u) @ L.T


@dataclass
class SamplingEstimate:
    """Initial deltas, whether the true closed loop converged from each, and the
    largest sublevel set ``{V <= rho}`` of the given V that contains no failure."""

    dx0: np.ndarray
    converged: np.ndarray
    status: np.ndarray        #: STATUS code of the failing stride (0: none failed)
    strides: np.ndarray       #: strides taken until converged / failed / the limit
    S: np.ndarray
    rho: float                #: largest level with no sampled failure below it
    rho_sampled: float        #: the largest level sampled (rho is a lower bound if equal)

    def V(self, dx):
        dx = np.asarray(dx, float)
        return np.einsum("...i,ij,...j->...", dx, self.S, dx)


def iterate(closed_loop, Z0, *, S=None, tol=1e-4, max_strides=300, threads=None, progress=False):
    """Iterates the closed loop from every row of ``Z0`` in batch (the samples still
    running, all cores) until ``V(z - z*) <= tol * V(z0 - z*)`` with ``V = dx' S dx``
    (S default I): converged. A failed stride (its STATUS code kept), ``V > 1e4 V(z0)``
    (diverging) or ``max_strides`` strides: not converged.
    Returns (converged, status, strides taken, final states)."""
    F = _closed_loop(closed_loop)
    Z = check.array("Z0", Z0, (None, F.dim))
    N = len(Z)
    S = np.eye(F.dim) if S is None else check.array("S", S, (F.dim, F.dim))
    tol = check.positive("tol", tol)
    max_strides = check.count("max_strides", max_strides, minimum=0)
    V = lambda z: np.einsum("...i,ij,...j->...", z - F.z_star, S, z - F.z_star)
    v0 = V(Z)
    converged = v0 == 0.0
    status = np.zeros(N, int)
    strides = np.zeros(N, int)
    active = ~converged
    for k in _progress(range(int(max_strides)), progress, desc="strides", leave=False):
        idx = np.flatnonzero(active)
        if len(idx) == 0:
            break
        Z1, st = F.batch(Z[idx], threads=threads)
        strides[idx] += 1
        bad = st != 0
        status[idx[bad]] = st[bad]
        active[idx[bad]] = False
        ok = idx[~bad]
        Z[ok] = Z1[~bad]
        v = V(Z[ok])
        done = v <= tol * v0[ok]
        converged[ok[done]] = True
        active[ok[done]] = False
        # a state that leaves far (1e4 times its initial V) is counted as diverging
        far = v > 1e4 * np.maximum(v0[ok], 1e-300)
        active[ok[far]] = False
    return converged, status, strides, Z


def sampling_estimate(closed_loop, S, rho_max, *, samples=200, distribution="level", tol=1e-4,
                      max_strides=300, seed=0, threads=None, progress=False, client=None, store=None,
                      chunks=None):
    """The true closed loop iterated (batch, all cores) from ``samples`` initial states
    ``z* + dx`` with ``V(dx) = dx' S dx <= rho_max`` (see :func:`sample_ellipsoid`);
    a sample converges when V has dropped by ``tol`` within ``max_strides`` strides with
    every stride completed. Returns the converged set and the largest sublevel set of V
    that it contains (the smallest V of a non-converged sample).

    With ``client`` (a ``dask.distributed.Client``), ``store`` (a zarr path, resumable)
    or ``chunks`` (samples per task) the samples run chunked through
    :mod:`stridemap.sweep`: chunk k draws its samples from the generator seeded
    ``(seed, k)``, so the estimate depends on ``chunks`` but not on the engine."""
    F = _closed_loop(closed_loop)
    S = check.array("S", S, (F.dim, F.dim))
    rho_max = check.positive("rho_max", rho_max)
    samples = check.count("samples", samples)
    if client is not None or store is not None or chunks is not None:
        check.choice("distribution", distribution, ("volume", "level"))
        return _chunked_sampling(F, S, rho_max, samples=samples, distribution=distribution,
                                 tol=check.positive("tol", tol),
                                 max_strides=check.count("max_strides", max_strides, minimum=0),
                                 seed=check.count("seed", seed, minimum=0, maximum=None), threads=threads,
                                 progress=progress, client=client, store=store, chunks=chunks)
    dx0 = sample_ellipsoid(S, rho_max, samples, seed, distribution=distribution)
    conv, status, strides, _ = iterate(F, F.z_star + dx0, S=S, tol=tol, max_strides=max_strides,
                                       threads=threads, progress=progress)
    v = np.einsum("...i,ij,...j->...", dx0, S, dx0)
    rho = float(np.min(v[~conv])) if np.any(~conv) else float(np.max(v))
    return SamplingEstimate(dx0=dx0, converged=conv, status=status, strides=strides, S=S, rho=rho,
                            rho_sampled=float(np.max(v)))



class _BasinKernel:
    """The closed loop iterated from the samples of one chunk (a kernel of the sweep
    engine, stridemap._sweep_engine); chunk k draws its own samples from the generator
    seeded (seed, k), so that a chunk is the same on any engine and in any order."""

    def __init__(self, F, S, rho_max, distribution, tol, max_strides, seed, chunks, threads):
        self.F, self.S, self.rho_max, self.distribution = F, S, rho_max, distribution
        self.tol, self.max_strides, self.seed, self.chunks, self.threads = tol, max_strides, seed, chunks, threads

    def __call__(self, points, n):
        k = int(points["sample"][0]) // self.chunks
        rng = np.random.default_rng([self.seed, k])
        dx0 = sample_ellipsoid(self.S, self.rho_max, n, rng, distribution=self.distribution)
        conv, status, strides, _ = iterate(self.F, self.F.z_star + dx0, S=self.S, tol=self.tol,
                                           max_strides=self.max_strides, threads=self.threads)
        data = dict(dx0=dx0, converged=np.asarray(conv, bool), stride_status=np.asarray(status, np.int64),
                    strides=np.asarray(strides, np.int64))
        return data, np.zeros(n, np.int64), [""] * n


def _chunked_sampling(F, S, rho_max, *, samples, distribution, tol, max_strides, seed, threads, progress,
                      client, store, chunks):
    """The chunked form of :func:`sampling_estimate` (with ``client``, ``store`` or
    ``chunks``): ``chunks`` samples per task (default 10000, at most ``samples``),
    through the sweep engine over a grid of sample indices."""
    store, chunks, progress, _ = _sweep_engine.check_engine(store=store, client=client, chunks=chunks,
                                                            progress=progress, threads=None)
    chunks = min(samples, 10000) if chunks is None else chunks
    declared = dict(dx0=("float64", (F.dim,)), converged=("bool", ()), stride_status=("int64", ()),
                    strides=("int64", ()))
    # the samples' grid (8 bytes a sample) is allocated only once the result fits
    _sweep_engine.check_memory({"sample": range(samples)}, samples, -(-samples // chunks), 8 * F.dim + 25 + 8,
                               what="samples")
    grid = {"sample": np.arange(samples, dtype=float)}
    parts = {"closed loop": F, "S": S, "rho_max": rho_max, "distribution": distribution, "tol": tol,
             "max_strides": max_strides, "seed": seed}
    # in-process: one chunk at a time, each over all cores (the batch); on Dask one
    # thread per task (the workers' threads are the parallelism)
    kernel = _BasinKernel(F, S, rho_max, distribution, tol, max_strides, seed, chunks,
                          1 if client is not None else threads)
    data, _, _ = _sweep_engine.execute(
        kernel, grid, chunks=chunks, store=store, client=client, progress=progress, threads=1, kind="basin",
        parts=parts, desc="basin samples", what="sampling_estimate", declared=declared,
        layout=dict(attrs=dict(chunks=chunks, sweep=_sweep_engine.describe("basin", grid, chunks))))
    dx0, conv = data["dx0"], data["converged"]
    v = np.einsum("...i,ij,...j->...", dx0, S, dx0)
    rho = float(np.min(v[~conv])) if np.any(~conv) else float(np.max(v))
    return SamplingEstimate(dx0=dx0, converged=conv, status=data["stride_status"], strides=data["strides"],
                            S=S, rho=rho, rho_sampled=float(np.max(v)))

# --- transitions -------------------------------------------------------------------------

def transition_matrix(z_stars, estimates):
    """``T[i, j]``: whether fixed point ``z_stars[i]`` lies in the estimated basin of
    gait j, ``estimates[j] = (z_star_j, S_j, rho_j)`` (or an object with ``z_star``,
    ``S``, ``rho``); the diagonal is True. Table 4.4's rows are "from", columns "to"."""
    Z = check.array("z_stars", z_stars, ndim=2)
    n = Z.shape[1]
    T = np.zeros((len(Z), len(estimates)), bool)
    for j, e in enumerate(estimates):
        try:
            zj, Sj, rj = (e.z_star, e.S, e.rho) if hasattr(e, "S") else e
        except (TypeError, ValueError):
            raise TypeError(f"estimates[{j}]: expected (z_star, S, rho) or an estimate, got {e!r}") from None
        zj = check.vector(f"estimates[{j}].z_star", zj, n)
        Sj = check.array(f"estimates[{j}].S", Sj, (n, n))
        rj = check.number(f"estimates[{j}].rho", rj, finite=False)   # -inf: an empty estimate
        d = Z - zj
        T[:, j] = np.einsum("...i,ij,...j->...", d, Sj, d) <= rj
    return T


def plot_transition_matrix(T, speeds, reference=None, ax=None, title=None):
    """Table 4.4 as an image: O (in the basin) / X; with ``reference`` (the thesis'
    matrix, None on the diagonal) the cells that differ are outlined in red."""
    import matplotlib.pyplot as plt
    if ax is None:
        _, ax = plt.subplots(figsize=(5.2, 4.6))
    T = np.asarray(T, bool)
    img = T.astype(float)
    np.fill_diagonal(img, 0.5)
    ax.imshow(img, cmap="Greens", vmin=-0.5, vmax=1.5)
    n = len(speeds)
    for i in range(n):
        for j in range(n):
            txt = "-" if i == j else ("O" if T[i, j] else "X")
            ax.text(j, i, txt, ha="center", va="center", fontsize=10)
            if reference is not None and i != j and reference[i][j] is not None \
                    and bool(reference[i][j]) != bool(T[i, j]):
                ax.add_patch(plt.Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, ec="red", lw=2))
    ax.set_xticks(range(n), [f"{s:g}" for s in speeds])
    ax.set_yticks(range(n), [f"{s:g}" for s in speeds])
    ax.set_xlabel("to: target speed (m/s)")
    ax.set_ylabel("from: initial speed (m/s)")
    if title:
        ax.set_title(title)
    return ax


@dataclass
class TransitionResult:
    """Strides of a switch from gait ``a`` to gait ``b`` (Figs 4.10-4.11)."""

    z: np.ndarray                    #: section states z_0 .. z_n
    forward_speed: np.ndarray        #: mean forward speed of each stride, m/s
    peak_torque: np.ndarray          #: per stride, N m
    peak_speed: np.ndarray           #: per stride, rad/s
    peak_friction_ratio: np.ndarray  #: per stride
    within_limits: np.ndarray        #: per stride
    failure: str = None              #: the StrideError message if a stride failed
    distance: float = float("nan")   #: |z_n - z*_b| at the end
    converged: bool = False          #: reached z*_b within tol, every stride completed
    diagnostics: list = field(default_factory=list)   #: StrideDiagnostics per stride

    @property
    def succeeded(self):
        """Converged to the target gait with every stride inside the limits."""
        return self.converged and bool(np.all(self.within_limits))


def transition_simulation(a, b, *, via=(), strides_before=2, strides_via=15, strides_after=20,
                          limits=None, tol=1e-3, dense_dt=5e-4):
    """Runs ``strides_before`` strides of controller ``a`` (a
    :class:`~stridemap.minitaur.VppDlqr`) from its fixed point, then switches the target
    to each controller of ``via`` for ``strides_via`` strides and finally to ``b``
    (alpha = r_b - K_b (z - z*_b)) for ``strides_after`` strides, evaluating every
    stride's motor torques, speeds and friction ratio with
    :func:`stridemap.minitaur.stride_diagnostics` against ``limits`` (default
    :data:`~stridemap.minitaur.MOTOR_LIMITS`). A failing stride (fall, double stance,
    phase order) ends the run with ``failure`` set."""
    from .minitaur import MOTOR_LIMITS, MotorLimits, _controller, stride_diagnostics
    _controller(a)
    _controller(b)
    if isinstance(via, (str, bytes)) or not hasattr(via, "__iter__"):
        raise TypeError(f"via: expected a sequence of controllers, got {via!r}")
    via = [_controller(c) for c in via]
    strides_before = check.count("strides_before", strides_before, minimum=0)
    strides_via = check.count("strides_via", strides_via, minimum=0)
    strides_after = check.count("strides_after", strides_after)
    limits = MOTOR_LIMITS if limits is None else limits
    if not isinstance(limits, MotorLimits):
        raise TypeError(f"limits: expected a minitaur.MotorLimits, got {type(limits).__name__}")
    tol = check.positive("tol", tol)
    z = np.array(a.z_star, float)
    zs, vx, tq, sp, fr, ok, diags = [z.copy()], [], [], [], [], [], []
    failure = None
    plan = [a] * strides_before
    for c in via:
        plan += [c] * strides_via
    plan += [b] * strides_after
    for c in plan:
        try:
            d = stride_diagnostics(c.P, z, 1, alphas=c.alpha, dense_dt=dense_dt)
        except _core.StrideError as e:
            failure = f"{type(e).__name__}: {e}"
            break
        diags.append(d)
        z = np.array(d.z[-1])
        zs.append(z.copy())
        vx.append(float((d.x[-1, 0] - d.x[0, 0]) / (d.t[-1] - d.t[0])))
        tq.append(d.peak_torque)
        sp.append(d.peak_speed)
        fr.append(d.peak_friction_ratio)
        ok.append(d.within(limits))
    dist = float(np.linalg.norm(z - b.z_star))
    return TransitionResult(z=np.array(zs), forward_speed=np.array(vx), peak_torque=np.array(tq),
                            peak_speed=np.array(sp), peak_friction_ratio=np.array(fr),
                            within_limits=np.array(ok, bool), failure=failure, distance=dist,
                            converged=failure is None and dist < tol, diagnostics=diags)


def simulated_transition_matrix(controllers, *, rows=None, strides_after=60, progress=False, **kwargs):
    """The transition matrix by direct simulation: ``T[i, j]`` is 1 when the switch from
    gait i to gait j (:func:`transition_simulation`, one stride at i first) converges
    with every stride inside the limits, 0 otherwise (-1 on the diagonal and for rows
    not in ``rows``); also returns the :class:`TransitionResult` per pair."""
    n = len(controllers)
    rows = range(n) if rows is None else [check.count("rows", i, minimum=0, maximum=n - 1) for i in rows]
    T = -np.ones((n, n), int)
    results = {}
    pairs = [(i, j) for i in rows for j in range(n) if i != j]
    for i, j in _progress(pairs, progress, desc="transitions"):
        r = transition_simulation(controllers[i], controllers[j], strides_before=1,
                                  strides_after=strides_after, **kwargs)
        results[(i, j)] = r
        T[i, j] = int(r.succeeded)
    return T, results


# --- the thesis' gaits, controllers and Appendix B --------------------------------------------

TABLE_4_2_SPEEDS = (0.8, 1.15, 1.2, 1.4, 1.6, 1.75, 2.05, 2.25)


def _data_file():
    from .minitaur import thesis_tables
    return thesis_tables()


def table_controller(speed, *, inputs=None, rtol=1e-12, tol=1e-10):
    """The DLQR controller (3.23)-(3.26), weights (4.4), on the input set alpha_3 at
    the Table 4.2/4.3 gait of forward speed ``speed`` (m/s), polished by Newton with
    k_a = k_p (the table's k_a differs by <= 5e-4 N/m; see docs/minitaur.md)."""
    from . import models, policies
    from .gait import fixed_point
    from .minitaur import ALPHA_SETS, VppDlqr
    from .return_map import ReturnMap
    rows = {r["vx"]: r for r in _data_file()["rows"]}
    row = rows[check.choice("speed", speed, sorted(rows))]
    rtol, tol = check.positive("rtol", rtol), check.positive("tol", tol)
    a = list(row["alpha"])
    a[1] = a[0]
    P = ReturnMap(models.Minitaur(), policies.VirtualPivot(*a), rtol=rtol, atol=rtol)
    fp = fixed_point(P, row["state"], tol=tol)
    return VppDlqr(P, fp.z, inputs=ALPHA_SETS["alpha_3"] if inputs is None else inputs)


def minitaur_estimate(controller, *, margin=1e-3, **kwargs):
    """``(taylor, constraint, estimate)``: the Taylor model of a Minitaur closed loop and
    its SOS estimate with the stride's domain constraint: :func:`touchdown_clearance`
    >= ``margin`` (m) on the whole set (``kwargs`` go to :func:`sos_estimate`)."""
    T = taylor_model(controller)
    g = quadratic_constraint(touchdown_clearance(controller), T.z_star, name="touchdown_clearance",
                             margin=margin)
    return T, g, sos_estimate(T, constraints=[g], **kwargs)


#: Table 4.4 of the thesis: T[i][j] = 1 if the fixed point of speed i lies in the
#: estimated basin of speed j (rows "from", columns "to"), None on the diagonal.
TABLE_4_4 = [[None, 1, 1, 1, 0, 0, 0, 0], [1, None, 1, 1, 1, 1, 1, 0], [1, 1, None, 1, 1, 1, 1, 1],
             [1, 1, 1, None, 1, 1, 1, 1], [0, 1, 1, 1, None, 1, 1, 1], [0, 1, 1, 1, 1, None, 1, 1],
             [0, 1, 1, 1, 1, 1, None, 1], [0, 1, 1, 1, 1, 1, 1, None]]

#: Appendix B: the thesis' V (in dx of (B.1)) and rho per speed, transcribed from the
#: seed. B.1.7 (2.05 m/s) is garbled by the extraction (terms repeated); the reading
#: kept is the one with each of the 21 quadratic monomials once, in the order of the
#: other speeds. B.1.8 (2.25 m/s) has no rho in the seed (the text ends): None.
APPENDIX_B = {
    0.8: ("1.7346x1^2 + 0.9881x1x2 + 0.0964x1x3 + 0.0242x1x4 - 0.0033x1x5 - 0.0034x1x6 + 2.1354x2^2 "
          "- 2.4055x2x3 - 0.0201x2x4 + 0.1507x2x5 + 0.1644x2x6 + 0.7986x3^2 + 0.0283x3x4 - 0.0855x3x5 "
          "- 0.1308x3x6 + 0.0009x4^2 + 0.0001x4x5 - 0.0053x4x6 + 0.0034x5^2 + 0.0030x5x6 + 0.0089x6^2",
          0.4967),
    1.15: ("4.1045x1^2 + 0.3979x1x2 + 1.1558x1x3 + 0.1064x1x4 - 0.0757x1x5 - 0.2321x1x6 + 34.2965x2^2 "
           "- 31.4145x2x3 - 0.5016x2x4 + 1.5290x2x5 + 2.6369x2x6 + 7.9219x3^2 + 0.2649x3x4 - 0.7448x3x5 "
           "- 1.2932x3x6 + 0.0060x4^2 - 0.0067x4x5 - 0.0411x4x6 + 0.0219x5^2 + 0.0477x5x6 + 0.0797x6^2",
           10.0017),
    1.2: ("11.1406x1^2 + 0.7988x1x2 + 1.1119x1x3 + 0.2398x1x4 - 0.1344x1x5 - 0.5801x1x6 + 11.3877x2^2 "
          "- 9.2611x2x3 - 0.0795x2x4 + 0.1334x2x5 + 0.3979x2x6 + 2.0621x3^2 + 0.0485x3x4 - 0.0734x3x5 "
          "- 0.2034x3x6 + 0.0025x4^2 - 0.0135x4x6 + 0.0024x5^2 + 0.0012x5x6 + 0.0188x6^2",
          1.1672),
    1.4: ("9.8643x1^2 - 2.5453x1x2 - 1.6771x1x3 + 0.4351x1x4 + 0.0530x1x5 - 1.2303x1x6 + 9.4908x2^2 "
          "+ 1.7415x2x3 + 0.4101x2x4 + 0.0453x2x5 - 1.1331x2x6 + 3.4662x3^2 + 0.0758x3x4 - 0.1672x3x5 "
          "- 0.2725x3x6 + 0.0362x4^2 + 0.0666x4x5 - 0.1760x4x6 + 0.0665x5^2 - 0.1235x5x6 + 0.2242x6^2",
          9.0646),
    1.6: ("45.3577x1^2 - 3.3951x1x2 - 4.8180x1x3 + 1.6975x1x4 - 0.2389x1x5 - 4.9018x1x6 + 39.9887x2^2 "
          "- 12.7119x2x3 + 0.1054x2x4 - 2.6116x2x5 - 1.4078x2x6 + 8.4207x3^2 - 0.1828x3x4 - 0.0941x3x5 "
          "+ 0.5707x3x6 + 0.0555x4^2 + 0.0870x4x5 - 0.2876x4x6 + 0.1361x5^2 - 0.1392x5x6 + 0.3911x6^2",
          9.3400),
    1.75: ("6.5988x1^2 + 0.8922x1x2 - 3.5576x1x3 + 0.3827x1x4 - 0.0148x1x5 - 1.1418x1x6 + 7.6774x2^2 "
           "+ 3.6869x2x3 + 0.2386x2x4 - 0.2398x2x5 - 0.7082x2x6 + 6.3716x3^2 - 0.1452x3x4 - 0.2902x3x5 "
           "+ 0.4476x3x6 + 0.0253x4^2 + 0.0471x4x5 - 0.1322x4x6 + 0.0515x5^2 - 0.1013x5x6 + 0.1777x6^2",
           9.7076),
    2.05: ("14.1960x1^2 - 0.5034x1x2 - 8.6085x1x3 + 0.8133x1x4 + 0.0881x1x5 - 2.3529x1x6 + 37.4264x2^2 "
           "- 6.3309x2x3 + 0.3208x2x4 - 1.3220x2x5 - 0.7782x2x6 + 7.1070x3^2 - 0.5347x3x4 - 0.3333x3x5 "
           "+ 1.5933x3x6 + 0.0267x4^2 + 0.0329x4x5 - 0.1520x4x6 + 0.0534x5^2 - 0.0823x5x6 + 0.2188x6^2",
           25.0002),
    2.25: ("2.8539x1^2 + 0.8429x1x2 - 1.3206x1x3 + 0.1346x1x4 - 0.0346x1x5 - 0.3754x1x6 + 2.1275x2^2 "
           "- 1.1468x2x3 + 0.0873x2x4 + 0.0506x2x5 - 0.2142x2x6 + 2.0377x3^2 - 0.0991x3x4 - 0.0692x3x5 "
           "+ 0.3227x3x6 + 0.0059x4^2 + 0.0066x4x5 - 0.0347x4x6 + 0.0082x5^2 - 0.0169x5x6 + 0.0516x6^2",
           None),
}

_TERM = re.compile(r"([+-]?)\s*([0-9.]+)x(\d)(?:\^2|x(\d))")


def appendix_b_quadratic(speed):
    """``(S, rho)`` of Appendix B at ``speed`` (m/s): V(dx) = dx' S dx (S symmetric,
    cross terms halved); rho is None for 2.25 m/s (missing in the seed)."""
    text, rho = APPENDIX_B[check.choice("speed", speed, sorted(APPENDIX_B))]
    S = np.zeros((6, 6))
    seen = set()
    for sign, c, i, j in _TERM.findall(text):
        v = float(c) * (-1.0 if sign == "-" else 1.0)
        i = int(i) - 1
        j = i if not j else int(j) - 1
        if (i, j) in seen:
            raise ValueError(f"Appendix B {speed}: term x{i + 1}x{j + 1} twice")
        seen.add((i, j))
        if i == j:
            S[i, i] = v
        else:
            S[i, j] = S[j, i] = 0.5 * v
    return S, rho
