"""The factored Poincare map of bounding (seed 003, section III, eqs 23-27).

    P = P2 o P1,   P1 = G o F_sp o F_f o F_sa,   P2 = F_f o G,

with G = diag(1, -1, 1, -1, 1) on z = (y, theta, xd, yd, thetad). P1 runs from the
anterior touchdown through the anterior stance, the flight and the posterior stance
to the posterior liftoff and reflects the result; P2 undoes the reflection and flies
to the next anterior touchdown. Theorem 2: when the posterior touchdown angle obeys
(25), gamma_p^td = -gamma_a^lo, P1 is an involution (24), P1 o P1 = id, so at a
symmetric fixed point |det DP1| = 1 (Theorem 1) and |det DP| = |det DF_f| (34).

Both factors are return maps of the core on the bounding model's sections
``"anterior_touchdown_to_posterior_liftoff"`` and
``"posterior_liftoff_to_anterior_touchdown"``, with exact Jacobians. The flight's
touchdown angle is a :class:`~stridemap.studies.bounding.determinant.TouchdownLaw` of the flight's
initial state (by default (33)); its Jacobian adds the law's gradient through the
exact parameter Jacobian of the flight map.

Lemma 1 (the stance flows are time-reversal related, G^ phi_sp^t = phi_sa^-t G^ with
G^ = diag(-1, 1, -1, 1, -1, 1)) is checked by :func:`lemma1_residual`, integrating
the core's stance vector fields forward (DOP853) and backward (Radau) in time with
scipy: two different integrators, so agreement is not a bitwise mirror of one
step sequence.
"""
import numpy as np

from ... import _core
from ..._util import validate as check
from .determinant import TouchdownLaw, constant_law, symmetric_law
from ...gaits.gait import Gait
from ...policies import FixedTouchdown, SymmetricTouchdown
from ...maps.return_map import ReturnMap

__all__ = ["G", "G_HAT", "FactoredMap", "lemma1_residual"]

#: Reflection on the section coordinates z = (y, theta, xd, yd, thetad) (seed 003, eq. 16).
G = np.diag([1.0, -1.0, 1.0, -1.0, 1.0])
#: Reflection on the full state (x, y, theta, xd, yd, thetad) (seed 003, Lemma 1).
G_HAT = np.diag([-1.0, 1.0, -1.0, 1.0, -1.0, 1.0])


class FactoredMap:
    """P = P2 o P1 for the bounding model about a symmetric ``gait``.

    ``c`` is the gain of (33) for the flight's anterior touchdown angle. By default
    the posterior touchdown angle follows (32) (so (25) holds); pass
    ``posterior=<angle>`` to hold it fixed instead, which violates (25).
    """

    def __init__(self, gait, c=0.0, *, posterior=None, law=None, rtol=1e-12, atol=1e-12, **options):
        if not isinstance(gait, Gait) or not isinstance(gait.model, _core.Bounding) \
                or gait.return_map.section_name != "anterior_touchdown":
            raise TypeError(f"gait: expected a Gait of sm.models.Bounding on the anterior_touchdown section, "
                            f"got {gait!r}")
        c = check.finite("c", c)
        posterior = check.optional(check.leg_angle, "posterior", posterior)
        if law is not None and not isinstance(law, TouchdownLaw):
            law = check.leg_angle("law", law)
        self.gait = gait
        model = gait.model
        opts = dict(options, rtol=rtol, atol=atol)
        ga, gp = (float(a) for a in gait.touchdown)
        if posterior is None:
            first_policy = SymmetricTouchdown(gait, 0.0)
        else:
            first_policy = FixedTouchdown(anterior=ga, posterior=float(posterior))
        self.symmetric = posterior is None
        self.first = ReturnMap(model, first_policy, "anterior_touchdown_to_posterior_liftoff", **opts)
        self.flight = ReturnMap(model, FixedTouchdown(anterior=ga, posterior=gp),
                                "posterior_liftoff_to_anterior_touchdown", **opts)
        self._ia = self.flight.alpha_names.index("touchdown_anterior")
        if law is None:
            law = symmetric_law(model, ga, gait.liftoff[1], c)
        elif not isinstance(law, TouchdownLaw):
            law = constant_law(law)
        self.law = law

    # -- P1 -------------------------------------------------------------------------
    _SEQUENCE = ["stance_anterior", "flight", "stance_posterior"]

    def _first(self, z, derivatives):
        st = self.first.evaluate(check.vector("z", z, 5), derivatives=derivatives)
        if st.phases != self._SEQUENCE:
            raise _core.ConstraintViolationError(
                f"P1: the stride from z = {np.asarray(z)} runs {' -> '.join(st.phases)}, not anterior "
                "stance -> flight -> posterior stance (seed 003 and Theorem 2 treat bounds without "
                "double stance)")
        return st

    def P1(self, z):
        """G Pi F_sp F_f F_sa Sigma_sa (z). Raises
        :class:`~stridemap.ConstraintViolationError` if the stride from z has a double
        stance (outside the domain of Theorem 2)."""
        return G @ self._first(z, "none").z

    def P1_jacobian(self, z):
        """(P1(z), DP1(z))."""
        st = self._first(z, "state")
        return G @ st.z, G @ st.jacobian

    # -- P2 -------------------------------------------------------------------------
    def _flight_alpha(self, w0):
        a = self.flight.alpha
        a[self._ia] = self.law.value(w0)
        return a

    def P2(self, w):
        """F_f(G w): the flight from the posterior liftoff state G w."""
        w0 = G @ check.vector("w", w, 5)
        return self.flight(w0, self._flight_alpha(w0))

    def P2_jacobian(self, w):
        """(P2(w), DP2(w)): the exact flight Jacobian plus the law's gradient, times G."""
        w0 = G @ check.vector("w", w, 5)
        z1, A, B = self.flight.parameter_jacobian(w0, self._flight_alpha(w0))
        dg, dgT = self.law.derivatives(w0)
        if dgT != 0.0:
            raise NotImplementedError("P2_jacobian: laws that depend on the flight time")
        return z1, (A + np.outer(B[:, self._ia], dg)) @ G

    # -- composition -------------------------------------------------------------
    def __call__(self, z):
        """P(z) = P2(P1(z))."""
        return self.P2(self.P1(z))

    def jacobian(self, z):
        """(P(z), DP2(P1 z) DP1(z))."""
        w, J1 = self.P1_jacobian(z)
        z1, J2 = self.P2_jacobian(w)
        return z1, J2 @ J1

    def involution_residual(self, z):
        """max |P1(P1(z)) - z| (Theorem 2, eq. 24). Raises
        :class:`~stridemap.ConstraintViolationError` outside the theorem's domain."""
        z = check.vector("z", z, 5)
        return float(np.max(np.abs(self.P1(self.P1(z)) - z)))


def lemma1_residual(gait, x0=None, t=None, rtol=1e-12, atol=1e-12):
    """max |G^ phi_sp^t(x0) - phi_sa^-t(G^ x0)| over t in [0, t] (Lemma 1, eq. 26).

    ``x0`` is a posterior-stance state with the posterior toe at x = 0 (default: the
    gait's posterior touchdown state); ``t`` defaults to the gait's posterior stance
    time. Also returns the two stance durations T_sp(x0) and T_sa(G^ x0) (the latter
    backward in time), which Lemma 1 says are equal: ``(residual, T_sp, T_sa)``.
    """
    from scipy.integrate import solve_ivp

    if not isinstance(gait, Gait) or not isinstance(gait.model, _core.Bounding):
        raise TypeError(f"gait: expected a Gait of sm.models.Bounding, got {gait!r}")
    x0 = check.optional(check.vector, "x0", x0, 6)
    t = check.optional(check.positive, "t", t)
    rtol, atol = check.positive("rtol", rtol), check.positive("atol", atol)
    m = gait.model
    ev = {e["guard"]: e for e in gait.events}
    ip = m.internal_index
    prm = dict(zip(m.parameter_names, m.parameter_values))
    p = np.array(m.initial_p(), dtype=float)
    if x0 is None:
        x0 = np.array(ev["touchdown_posterior"]["x"])
        # the posterior toe lands at H_p,x + l0 sin(gamma_p); put it at x = 0
        x0[0] -= x0[0] - prm["hip_to_com"] * np.cos(x0[2]) + prm["leg_length"] * np.sin(gait.touchdown[1])
        if t is None:
            t = ev["liftoff_posterior"]["time"] - ev["touchdown_posterior"]["time"]
    x0 = np.asarray(x0, dtype=float)
    if t is None:
        raise ValueError("t: give the stance time when x0 is given, got t=None")
    p = np.array(p, dtype=float)
    p_sp, p_sa = p.copy(), p.copy()
    p_sp[ip("toe_posterior")] = 0.0
    p_sa[ip("toe_anterior")] = 0.0
    p_sp[ip("torque_posterior")] = p_sa[ip("torque_anterior")] = 0.0
    sp, sa = m.phase_index("stance_posterior"), m.phase_index("stance_anterior")
    lo_p, lo_a = m.guard_index("liftoff_posterior"), m.guard_index("liftoff_anterior")

    def liftoff(guard, pp):
        def ev_(_, x):
            return m.guard_value(guard, x, pp)
        ev_.terminal = True
        ev_.direction = -1.0
        return ev_

    ts = np.linspace(0.0, t, 41)
    fwd = solve_ivp(lambda _, x: m.vector_field(sp, x, p_sp), (0.0, 2 * t), x0, rtol=rtol, atol=atol,
                    dense_output=True, events=liftoff(lo_p, p_sp), method="DOP853")
    bwd = solve_ivp(lambda _, x: m.vector_field(sa, x, p_sa), (0.0, -2 * t), G_HAT @ x0, rtol=rtol,
                    atol=atol, dense_output=True, events=liftoff(lo_a, p_sa), method="Radau")
    res = max(float(np.max(np.abs(G_HAT @ fwd.sol(s) - bwd.sol(-s)))) for s in ts)
    t_sp = float(fwd.t_events[0][0]) if len(fwd.t_events[0]) else float("nan")
    t_sa = float(-bwd.t_events[0][0]) if len(bwd.t_events[0]) else float("nan")
    return res, t_sp, t_sa
