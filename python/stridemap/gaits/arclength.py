"""Equations of passive gaits and Keller's pseudo-arclength continuation on them.

Shared by :func:`~stridemap.continue_family` (one-parameter families) and
:func:`~stridemap.find_gait` (the homotopy from a built-in seed to the request).

Unknowns ``u = (z, w)``: the section state and ``m`` extra unknowns ``w`` on which
the map's parameters, the requested forward speed and the fixed section coordinates
depend affinely: ``alpha(w) = alpha0 + D w``, ``v(w) = v0 + dv . w`` and
``z_k = c_k + dc_k . w``. Equations: the fixed-point residual ``P(z, alpha) - z``, in
full, then ``speed(z) - v(w)`` when the speed is fixed, then the coordinate
equations. A passive map conserves energy, so one component of the residual is
redundant and its Jacobian has one rank fewer than rows on the curve; the
corrector therefore solves in the least-squares sense (Gauss-Newton, quadratic on
a consistent system) and the tangent is the right singular vector of the smallest
singular value. The model-specific part (speed coordinate, gait parameters, domain)
comes from the model's traits.
"""
import numpy as np

from .. import _core


class GaitEquations:
    """The equations above for a :class:`~stridemap.ReturnMap` ``P`` (see the module
    docstring). ``speed`` is ``None`` (speed free) or ``(v0, dv)``; ``coordinates``
    maps a section coordinate index to ``(c, dc)``; ``D`` is ``(nalpha, m)``;
    ``scale`` the scale of each unknown (steps and tangents are in scaled units)."""

    def __init__(self, P, traits, *, alpha0, D, speed, coordinates, scale):
        self.P = P
        self.traits = traits
        self.n = P.dim
        self.alpha0 = np.asarray(alpha0, dtype=float)
        self.D = np.asarray(D, dtype=float).reshape(len(self.alpha0), -1)
        self.m = self.D.shape[1]
        self.speed = speed
        self.coordinates = dict(coordinates)
        self.scale = np.asarray(scale, dtype=float)
        name = traits.forward_speed
        self._speed_coordinate = P.coordinates.index(name) if name in P.coordinates else None
        if self._speed_coordinate is None:
            self._speed_state = list(P.model.state_names).index(name)

    def alpha(self, u):
        return self.alpha0 + self.D @ u[self.n:]

    def forward_speed(self, z):
        """The forward speed of a section state (m/s)."""
        if self._speed_coordinate is not None:
            return float(z[self._speed_coordinate])
        return float(self.P.lift(z)[0][self._speed_state])

    def speed_gradient(self, z):
        g = np.zeros(self.n)
        if self._speed_coordinate is not None:
            g[self._speed_coordinate] = 1.0
            return g
        for i in range(self.n):
            h = 1e-6 * max(1.0, abs(z[i]))
            e = np.zeros(self.n)
            e[i] = h
            g[i] = (self.forward_speed(z + e) - self.forward_speed(z - e)) / (2 * h)
        return g

    def residual(self, u):
        """(F, dF/du, P(z) - z)."""
        n, m = self.n, self.m
        z, w = u[:n], u[n:]
        a = self.alpha(u)
        if m:
            z1, A, B = self.P.parameter_jacobian(z, a)
        else:
            z1, A = self.P.jacobian(z, a)
        r = z1 - z
        rows, jac = [r], [np.hstack([A - np.eye(n), B @ self.D if m else np.zeros((n, 0))])]
        if self.speed is not None:
            v0, dv = self.speed
            rows.append([self.forward_speed(z) - v0 - np.dot(dv, w)])
            jac.append(np.concatenate([self.speed_gradient(z), -np.asarray(dv, dtype=float)])[None, :])
        for k, (c, dc) in self.coordinates.items():
            rows.append([z[k] - c - np.dot(dc, w)])
            row = np.zeros(n + m)
            row[k] = 1.0
            row[n:] = -np.asarray(dc, dtype=float)
            jac.append(row[None, :])
        return np.concatenate(rows), np.vstack(jac), r

    def value(self, u):
        """(F, P(z) - z) without the derivatives (one stride without its variational
        equations: the trial points of a line search)."""
        n = self.n
        z, w = u[:n], u[n:]
        r = self.P(z, self.alpha(u)) - z
        rows = [r]
        if self.speed is not None:
            v0, dv = self.speed
            rows.append([self.forward_speed(z) - v0 - np.dot(dv, w)])
        for k, (c, dc) in self.coordinates.items():
            rows.append([z[k] - c - np.dot(dc, w)])
        return np.concatenate(rows), r

    def in_domain(self, u):
        return bool(self.traits.in_domain(self.P, u[:self.n], self.alpha(u)))


def tangent(J, scale, previous=None):
    """Unit null vector of J in scaled variables, oriented like ``previous``."""
    _, _, vt = np.linalg.svd(J * scale)
    t = vt[-1]
    if previous is not None and t @ previous < 0:
        t = -t
    return t


def correct(eq, u, t, u_pred, tol, max_iter):
    """Gauss-Newton on F(u) = 0, with the arclength condition t . (u - u_pred)/scale = 0
    when ``t`` is given. Returns (u, max|P(z)-z|, dF/du, iterations) or
    (None, message, None, None)."""
    res = np.inf
    for it in range(max_iter + 1):
        try:
            F, J, r = eq.residual(u)
        except (_core.StrideError, ValueError) as err:
            return None, f"stride failed: {err}", None, None
        if not np.all(np.isfinite(F)) or not np.all(np.isfinite(J)):
            return None, "non-finite residual", None, None
        res = float(np.max(np.abs(r)))
        if res <= tol and np.max(np.abs(F)) <= tol:
            return u, res, J, it
        if it == max_iter:
            break
        if t is None:
            # Without the arclength row a family's Jacobian has a null direction whose
            # singular value is only rounding (~1e-12 of the largest): truncated, so that
            # the energy drift in F is not divided by it (a jump of ~1e-4 from a gait
            # at 5e-9, measured).
            du = np.linalg.lstsq(J * eq.scale, -F, rcond=1e-9)[0] * eq.scale
        else:
            M = np.vstack([J * eq.scale, t])
            rhs = np.concatenate([-F, [-(t @ ((u - u_pred) / eq.scale))]])
            du = np.linalg.lstsq(M, rhs, rcond=None)[0] * eq.scale
        u = u + du
        if not eq.in_domain(u):
            return None, "left the section", None, None
    return None, f"no convergence (max |P(z) - z| = {res:.3g})", None, None
