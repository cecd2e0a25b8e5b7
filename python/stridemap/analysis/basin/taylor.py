"""The second-order Taylor model ``f(dx) = A dx + 1/2 H[dx, dx]`` of a closed-loop return
map about its fixed point, from the exact Jacobians (A) and central differences of them
(H), with the difference step verified."""
from dataclasses import dataclass

import numpy as np

from ..._util import validate as check
from ...maps.closed_loop import as_closed_loop

__all__ = ["TaylorModel", "taylor_model", "positive_per_coordinate"]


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


def positive_per_coordinate(name, value, n):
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

    Parameters
    ----------
    closed_loop : ClosedLoop or controller
        The stabilised closed loop F(z) = P(z, r - K (z - z*)).
    step : array_like, optional
        Central-difference step per coordinate (section units).
    scale : array_like, optional
        Size per coordinate (section units).
    max_discrepancy : float
        Largest relative change of H between the step and half of it.

    Returns
    -------
    TaylorModel
        ``A``, ``H``, the step, its discrepancy and the asymmetry.

    Raises
    ------
    ValueError
        The step is not verified (naming ``step``), or a bad argument.
    """
    F = as_closed_loop(closed_loop)
    z = F.z_star
    n = F.dim
    max_discrepancy = check.positive("max_discrepancy", max_discrepancy)
    scale = np.maximum(0.05, 0.05 * np.abs(z)) if scale is None else positive_per_coordinate("scale", scale, n)
    step = 1e-4 * scale if step is None else positive_per_coordinate("step", step, n)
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
