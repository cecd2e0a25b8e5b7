"""Ready objectives of :func:`~stridemap.tune`: the closed-loop spectral radius at a gait,
with its eigenvalue-perturbation gradient, and the worst case of several."""
import numpy as np

from ..._util import validate as check
from ...gaits.gait import fixed_point
from ...maps.return_map import ReturnMap
from ...maps.stability import trivial_mask
from .values import TRIAL_FAILURES, real

__all__ = ["SpectralRadius", "worst_case"]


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
            except TRIAL_FAILURES as e:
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
        return w, V, trivial_mask(w, self.trivial)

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
        except TRIAL_FAILURES:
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
        return max(real(f"objectives[{k}]", o(x), x) for k, o in enumerate(objectives))
    return f
