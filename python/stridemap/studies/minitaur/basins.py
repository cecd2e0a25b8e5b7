"""Basins of attraction of the Minitaur's DLQR closed loops (seed 002, section 3.4,
Appendix B): the stride's domain constraint and the SOS estimate with it."""
import math

import numpy as np

from ... import _core
from ...analysis.basin import quadratic_constraint, sos_estimate, taylor_model
from ...maps.closed_loop import as_closed_loop

__all__ = ["touchdown_clearance", "minitaur_estimate"]


def touchdown_clearance(closed_loop):
    """For a Minitaur closed loop: ``g(z)``, the height (m) of the anterior hip above its
    touchdown height ``l_a sin(theta_td_a)`` at the start of the stride (posterior
    liftoff), with l_a = l_p and theta_td_a = pi - theta_lo_p of (4.7). The anterior
    touchdown guard fires when the descending hip crosses that height, so a stride
    that starts with g <= 0 misses it and falls (the hip reaches the ground): the
    stride's domain, which a smooth Taylor model of the map does not see."""
    F = as_closed_loop(closed_loop)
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


def minitaur_estimate(controller, *, margin=1e-3, **kwargs):
    """``(taylor, constraint, estimate)``: the Taylor model of a Minitaur closed loop and
    its SOS estimate with the stride's domain constraint: :func:`touchdown_clearance`
    >= ``margin`` (m) on the whole set (``kwargs`` go to :func:`sos_estimate`)."""
    T = taylor_model(controller)
    g = quadratic_constraint(touchdown_clearance(controller), T.z_star, name="touchdown_clearance",
                             margin=margin)
    return T, g, sos_estimate(T, constraints=[g], **kwargs)
