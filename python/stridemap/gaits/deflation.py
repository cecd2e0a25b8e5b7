"""Deflated Gauss-Newton (Farrell, Birkisson & Funke 2015), the solver of
:func:`~stridemap.gaits.search.find_gaits`: a Newton step on the deflated residual
M(z) F(z), with M = prod_i (||z - z_i||^-p + shift) over the gaits already found, so that a
solve from a new start cannot converge to one of them again; and the undeflated polish of
a root it found.

``eq`` is a request's equations (:func:`~stridemap.gaits.gait._request_equations`):
``residual(z) -> (F, J, r)``, ``value(z) -> (F, r)`` and ``in_domain(z)``.
"""
import numpy as np

from .. import _core


def _log_deflation_gradient(z, roots, power, shift):
    """grad log M(z) for M = prod (||z - z_i||^-p + shift), and M itself."""
    g = np.zeros_like(z)
    M = 1.0
    for r in roots:
        d = z - r
        nd = float(np.linalg.norm(d))
        if nd == 0.0:
            return None, np.inf
        m = nd ** -power + shift
        M *= m
        g += -power * nd ** (-power - 2) * d / m
    return g, M


def _deflated_solve(eq, z0, roots, *, power, shift, tol, max_iterations):
    """Deflated Gauss-Newton from z0; (z, residual) or (None, reason)."""
    z = np.array(z0, dtype=float)
    try:
        F, J, r = eq.residual(z)
    except (_core.StrideError, ValueError):
        return None, "stride failed at the start"
    for _ in range(max_iterations):
        if not (np.all(np.isfinite(F)) and np.all(np.isfinite(J))):
            return None, "non-finite residual"
        if np.max(np.abs(r)) <= tol and np.max(np.abs(F)) <= tol:
            return z, float(np.max(np.abs(r)))
        dz = np.linalg.lstsq(J, -F, rcond=None)[0]
        g, M = _log_deflation_gradient(z, roots, power, shift)
        if g is not None:
            denom = 1.0 - float(g @ dz)
            if abs(denom) < 1e-12:
                return None, "deflated step undefined"
            dz = dz / denom
        norm = np.linalg.norm(F)
        # backtracking: a step is taken when it decreases ||F|| or the deflated ||M F||;
        # the full step is evaluated with its Jacobian (it is taken most often), the
        # shorter ones without, and the Jacobian is computed once one is taken
        Jt = None
        for k in range(8):
            zt = z + dz
            try:
                if not eq.in_domain(zt):
                    raise ValueError("left the section")
                if k == 0:
                    Ft, Jt, rt = eq.residual(zt)
                else:
                    (Ft, rt), Jt = eq.value(zt), None
            except (_core.StrideError, ValueError):
                dz = dz / 2.0
                continue
            _, Mt = _log_deflation_gradient(zt, roots, power, shift)
            nt = np.linalg.norm(Ft)
            if nt < norm or (np.isfinite(Mt) and nt * Mt < norm * M):
                break
            dz = dz / 2.0
        else:
            return None, "no descent (stride failures or no decrease)"
        if Jt is None:
            try:
                Ft, Jt, rt = eq.residual(zt)
            except (_core.StrideError, ValueError):
                return None, "stride failed at a step taken"
        z, F, J, r = zt, Ft, Jt, rt
    return None, f"no convergence in {max_iterations} iterations"


def _polish(eq, z, residual, steps=3):
    """Up to ``steps`` undeflated Gauss-Newton steps; the best point and its residual."""
    best = (z, residual)
    for _ in range(steps):
        try:
            F, J, r = eq.residual(z)
            z = z + np.linalg.lstsq(J, -F, rcond=None)[0]
            res = float(np.max(np.abs(eq.residual(z)[2])))
        except (_core.StrideError, ValueError):
            break
        if not res < best[1]:
            break
        best = (z, res)
    return best
