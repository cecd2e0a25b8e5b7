"""A stride LQR for any return map.

:class:`StrideLqr` linearises a :class:`~stridemap.ReturnMap` at a fixed point z*,
A = dP/dz and B = dP/dalpha restricted to the columns of a chosen subset of the policy's
parameters (the inputs), computes the discrete LQR gain K for z+ = A z + B u with the cost
sum z' Q z + u' R u (``sm.dlqr``, the core's DARE solver), and applies the stride law

    alpha[k] = r - K (z[k] - z*),

where r is the map's nominal alpha (the operating point). This is the controller of seed
002, (3.23)-(3.26), written for any model: :class:`stridemap.studies.minitaur.VppDlqr` is this
class with the thesis' weights (4.4) and the Minitaur's stride bookkeeping.

(A, B) must be stabilisable. A conservative passive model is not stabilisable by inputs
that cannot change its energy (the energy eigenvalue 1 of a passive bounding or SLIP gait
is unreachable by touchdown angles): ``sm.dlqr`` then raises ConvergenceError naming it.
"""
import numpy as np

from .._util import validate as check
from ..maps.return_map import ReturnMap
from ..maps.stability import dlqr

__all__ = ["StrideLqr"]


class StrideLqr:
    """DLQR on the return map ``P`` at its fixed point ``z_star`` with the parameters
    ``inputs`` (names in ``P.alpha_names``; default: all of the policy's parameters when
    the policy lists them) as inputs, weights ``Q`` (n, n; default identity) and ``R``
    (m, m; default identity).

    Parameters
    ----------
    P : ReturnMap
        The map, whose parameters are the inputs.
    z_star : array_like, shape (P.dim,)
        The fixed point (SI units of ``P.coordinates``).
    inputs : sequence of str, optional
        Names of the parameters used as inputs.
    Q : array_like, shape (n, n), optional
        State weight (positive semidefinite).
    R : array_like, shape (m, m), optional
        Input weight (positive definite).

    Raises
    ------
    TypeError, ValueError
        A bad argument, naming it.
    ConvergenceError
        The pair (A, B) is not stabilisable (e.g. a conservative gait's energy eigenvalue 1).

    See Also
    --------
    stridemap.dlqr : the Riccati solve on given (A, B).
    """

    def __init__(self, P, z_star, inputs=None, Q=None, R=None):
        if not isinstance(P, ReturnMap):
            raise TypeError(f"P: expected a stridemap.ReturnMap, got {type(P).__name__}")
        self.P = P
        self.z_star = check.vector("z_star", z_star, P.dim)
        policy_names = list(getattr(P.policy, "names", None) or [])
        if isinstance(inputs, str):
            raise TypeError(f"inputs: expected a list of parameter names, got {inputs!r}")
        if inputs is None:
            if not policy_names:
                raise ValueError("inputs: name the inputs (the policy does not list its parameters)")
            inputs = policy_names
        names = list(P.alpha_names)
        # A policy that lists its parameters (VirtualPivot) restricts the inputs to them;
        # otherwise any entry of P.alpha_names may be an input.
        self.inputs = [check.choice("inputs", n, policy_names or names) for n in inputs]
        if not self.inputs or len(set(self.inputs)) != len(self.inputs):
            raise ValueError(f"inputs: expected distinct parameter names, got {self.inputs}")
        for n in self.inputs:
            if names.count(n) > 1:
                raise ValueError(f"inputs: {n!r} names more than one entry of P.alpha_names "
                                 "(the model's and the policy's copy); it is ambiguous as an input")
        self.columns = [P.alpha_names.index(n) for n in self.inputs]
        _, self.A, B_all = P.parameter_jacobian(self.z_star)
        self.B = B_all[:, self.columns]
        n, m = P.dim, len(self.inputs)
        self.Q = np.eye(n) if Q is None else check.array("Q", Q, (n, n))
        self.R = np.eye(m) if R is None else check.array("R", R, (m, m))
        self.r = np.array(P.alpha, float)
        self.K, self.S, self.closed_loop_eigenvalues = dlqr(self.A, self.B, self.Q, self.R)

    @property
    def open_loop_eigenvalues(self):
        return np.linalg.eigvals(self.A)

    @property
    def spectral_radius(self):
        """Of the linearised closed loop A - B K."""
        return float(np.max(np.abs(self.closed_loop_eigenvalues)))

    def alpha(self, k, z):
        """The map's alpha for stride k at the section state z: r - K (z - z*)."""
        a = self.r.copy()
        a[self.columns] -= np.einsum("...j,ij->...i", check.vector("z", z, self.P.dim, finite=False) - self.z_star,
                                     self.K)
        return a

    def run(self, z0, strides, P=None):
        """Closed-loop section states z_0 .. z_strides on the map ``P`` (default: the
        linearisation's map). A failed stride raises its StrideError."""
        P = self.P if P is None else P
        if P.alpha_names != self.P.alpha_names:
            raise ValueError(f"P: expected a map with the parameters {self.P.alpha_names}, got {P.alpha_names}")
        z = check.vector("z0", z0, P.dim)
        strides = check.count("strides", strides)
        out = [z]
        for k in range(strides):
            z = np.array(P.evaluate(z, self.alpha(k, z)).z)
            out.append(z)
        return np.array(out)
