"""The analytic determinant of the flight map (seed 003, eqs 28-31 and 34).

The flight from a state z0 = (y0, theta0, xd0, yd0, thetad0) (posterior liftoff)
to the anterior touchdown is ballistic (28); its duration T solves the touchdown
condition (29),

    h(z0, T) = y0 + yd0 T - g T^2 / 2 + L sin(theta0 + thetad0 T) - l0 cos(gamma_a) = 0,

where the touchdown angle gamma_a may be a feedback law gamma_a(z0, T). The
Jacobian of (28) is I + u grad(T)^T + T e_y e_yd^T with u = (yd0 - g T, thetad0, -g)
on the (y, theta, yd) block and unit rows for xd and thetad, so (matrix
determinant lemma)

    det D F_f = 1 - g dT/dyd0 + yd0 dT/dy0 + thetad0 dT/dtheta0          (30)

and implicit differentiation of (29), dT/dq = -h_q / h_T, gives (31):

    det D F_f = Delta_1 / (-Delta_2),
    Delta_1 = l0 sin(gamma_a) (yd0 dg/dy0 + thetad0 dg/dtheta0 - g dg/dyd0 - dg/dT),
    Delta_2 = yd0 - g T + thetad0 L cos(theta0 + thetad0 T) + l0 sin(gamma_a) dg/dT,

with g = gamma_a's partial derivatives. We re-derived (30)-(31) this way and they
agree with the seed as printed. For a constant angle Delta_1 = 0: the flight map
then has determinant 0 (the touchdown set is a level set, a 4-D manifold).

For the law (33), gamma_a = gamma_a_bar + c (gamma_p_lo_bar - gamma_p_lo) with the
posterior liftoff angle gamma_p_lo = -arccos((y0 - L sin theta0) / l0) of z0,
the partial derivatives are dg/dy0 = -c / (l0 sin|gamma_p_lo|),
dg/dtheta0 = c L cos(theta0) / (l0 sin|gamma_p_lo|), dg/dyd0 = dg/dT = 0, so

    Delta_1 = -c sin(gamma_a) / sin|gamma_p_lo| * (yd0 - L thetad0 cos theta0),

the vertical velocity of the posterior hip at liftoff, and -Delta_2 the (negated)
vertical velocity of the anterior hip at touchdown. At a G-symmetric gait these
two hip velocities are mirror images and gamma_a = -gamma_p_lo, hence
|det D F_f| = |c| (34).
"""
import math
from dataclasses import dataclass

import numpy as np

from ... import _core
from ..._util import validate as check

__all__ = ["TouchdownLaw", "symmetric_law", "constant_law", "flight_time",
           "flight_map_determinant", "MAX_FLIGHT_SAMPLES"]

#: Most samples of the touchdown condition (29) that :func:`flight_time` takes to bracket
#: the touchdown: t_max / dt with dt = min(2 ms, 0.2 / |thetad0|). A bounding flight
#: (< 1 s, |thetad0| < 10 rad/s) takes a few hundred; beyond 1e6 the pitch turns too fast
#: for the sampling, and the call is refused instead of running for hours.
MAX_FLIGHT_SAMPLES = 1e6


@dataclass(frozen=True)
class TouchdownLaw:
    """A touchdown-angle feedback law gamma_a(z0, T) of the flight's initial state z0
    (5-vector) and duration T: ``value(z0)`` and ``derivatives(z0)`` -> (dg/dz0 (5,), dg/dT)."""

    value: object
    derivatives: object
    description: str = ""


def constant_law(gamma_a):
    """gamma_a held constant (a fixed touchdown angle, in (-pi/2, pi/2))."""
    g = check.leg_angle("gamma_a", gamma_a)
    return TouchdownLaw(lambda z0: g, lambda z0: (np.zeros(5), 0.0), f"gamma_a = {g}")


def _posterior_liftoff_angle(z0, L, l0):
    u = (z0[0] - L * np.sin(z0[1])) / l0
    if not -1.0 < u < 1.0:
        raise ValueError(f"z0: the posterior hip height y - L sin(theta) = {u * l0} m is not in (-l0, l0)")
    return -np.arccos(u), u


def symmetric_law(model, gamma_a_bar, gamma_p_lo_bar, c):
    """Seed 003, eq. (33): gamma_a = gamma_a_bar + c (gamma_p_lo_bar - gamma_p_lo(z0)),
    with the posterior liftoff angle of z0 for the geometry of ``model``."""
    L, l0, _ = _params(model)
    ga, gp = check.leg_angle("gamma_a_bar", gamma_a_bar), check.leg_angle("gamma_p_lo_bar", gamma_p_lo_bar)
    c = check.finite("c", c)

    def value(z0):
        with np.errstate(over="ignore", invalid="ignore"):
            g = ga + c * (gp - _posterior_liftoff_angle(z0, L, l0)[0])
        if not abs(g) < 0.5 * np.pi:
            raise ValueError(f"c: the touchdown angle of (33) with c = {c:g} at z0 = {np.asarray(z0).tolist()} is "
                             f"{g:g} rad, not a leg angle in (-pi/2, pi/2)")
        return g

    def derivatives(z0):
        _, u = _posterior_liftoff_angle(z0, L, l0)
        s = l0 * np.sqrt(1.0 - u * u)        # l0 sin|gamma_p_lo|
        d = np.zeros(5)
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            d[0] = -c / s
            d[1] = c * L * np.cos(z0[1]) / s
        if not np.all(np.isfinite(d)):
            raise ValueError(f"c: the gradient of (33) overflows for c = {c:g} at z0 = {np.asarray(z0).tolist()} "
                             f"(posterior liftoff angle {np.degrees(_posterior_liftoff_angle(z0, L, l0)[0]):.4g} deg)")
        return d, 0.0

    return TouchdownLaw(value, derivatives, f"eq. (33) with c = {c}")


def _params(model):
    if not isinstance(model, _core.Bounding):
        raise TypeError(f"model: expected a sm.models.Bounding, got {type(model).__name__}")
    p = dict(zip(model.parameter_names, model.parameter_values))
    return p["hip_to_com"], p["leg_length"], p["gravity"]


def flight_time(model, z0, gamma_a, t_max=10.0):
    """Duration T of the flight from z0 to the anterior touchdown at angle gamma_a:
    the first positive root of (29) on a descending crossing, by bracketing and Brent."""
    from scipy.optimize import brentq

    L, l0, g = _params(model)
    z0 = check.vector("z0", z0, 5)
    gamma_a = check.leg_angle("gamma_a", gamma_a)
    t_max = check.positive("t_max", t_max)

    def h(t):
        return (z0[0] + z0[3] * t - 0.5 * g * t * t + L * np.sin(z0[1] + z0[4] * t)
                - l0 * np.cos(gamma_a))

    # Sample finer than the fastest pitch oscillation and the ballistic time scale.
    dt = min(0.002, 0.2 / (abs(z0[4]) + 1e-9))
    samples = t_max / dt
    if not samples <= MAX_FLIGHT_SAMPLES:
        raise ValueError(f"z0, t_max: bracketing the touchdown over t_max = {t_max:g} s at the pitch rate "
                         f"thetad0 = {z0[4]:g} rad/s takes {samples:.3g} samples of (29), more than "
                         f"{MAX_FLIGHT_SAMPLES:g} (the pitch turns too fast, or t_max is too long)")
    with np.errstate(over="ignore", invalid="ignore"):
        t, ht = 1e-9, h(1e-9)
        for k in range(1, int(samples) + 2):
            t1 = 1e-9 + k * dt
            h1 = h(t1)
            if not (math.isfinite(ht) and math.isfinite(h1)):
                raise ValueError(f"z0: the touchdown condition (29) overflows at t = {t1:.4g} s for z0 = {z0.tolist()}")
            if ht > 0 >= h1:
                return brentq(h, t, t1, xtol=1e-15, rtol=1e-15)
            t, ht = t1, h1
    raise ValueError(f"z0: no anterior touchdown within t_max = {t_max:g} s (the flight never reaches the ground)")


def flight_map_determinant(model, z0, law):
    """det D_z F_f at z0 by (31) for the touchdown-angle ``law`` (a
    :class:`TouchdownLaw`, or a number for a constant angle). Returns
    ``(det, Delta_1, Delta_2, T)``."""
    L, l0, g = _params(model)
    z0 = check.vector("z0", z0, 5)
    if not isinstance(law, TouchdownLaw):
        law = constant_law(check.leg_angle("law", law))
    gamma = law.value(z0)
    T = flight_time(model, z0, gamma)
    dg, dgT = law.derivatives(z0)
    y0, th0, _, yd0, thd0 = z0
    s = l0 * np.sin(gamma)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        d1 = s * (yd0 * dg[0] + thd0 * dg[1] - g * dg[3] - dgT)
        d2 = yd0 - g * T + thd0 * L * np.cos(th0 + thd0 * T) + s * dgT
        det = d1 / (-d2)
    if not all(math.isfinite(v) for v in (det, d1, d2)):
        raise ValueError(f"z0: (31) is not finite at z0 = {z0.tolist()} (Delta_1 = {d1:g}, Delta_2 = {d2:g}: "
                         "the anterior hip touches down with no vertical velocity, or a term overflows)")
    return det, d1, d2, T
