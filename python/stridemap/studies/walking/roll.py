"""Roll motion of the pace as a double inverted pendulum (seed 001, section 4.3, Appendix B).

Model (Fig 4b): link 1 is the pair of supporting legs, pivoting about the feet on the
floor; link 2 is the body with the swinging legs, hinged to link 1 at the hips and
driven by the hip roll torque u_2. Conventions, stated once:

- ``xi1`` (rad) is the supporting legs' roll angle from the vertical, positive when the
  legs lean away from the body's side (outwards); ``xi2`` (rad) is the body's roll angle,
  with ``xi2 = 3 pi / 2`` for a level body (the body's centre of mass then lies at the
  horizontal distance ``p2`` from the hips on the swing side, which is what pulls the
  supporting legs back: the constant ``-b`` of (8)).
- ``m1, p1, J1``: mass (kg), pivot-to-CoM distance (m) and inertia about the CoM (kg m^2)
  of link 1, ``l1`` its length (m, feet to hips); ``m2, p2, J2`` the same for link 2
  (``p2`` from the hips).
- The support phase lasts ``T0 = T/2`` (duty factor 0.5, (4) and (7)); at its end the
  other lateral pair takes over, and in that leg's mirrored frame the angle and rate
  change sign, hence the steady-walk conditions xi1(0) = -xi1(T0), xi1'(0) = -xi1'(T0)
  (5)-(6).

Equation of motion (A14), with Coriolis terms neglected as in the seed (Assumption 4):

    [ J + 0            m2 l1 p2 cos(xi1 - xi2) ] [xi1'']   [ -u2 ]   [ (m1 p1 + m2 l1) g sin xi1 ]
    [ m2 l1 p2 cos(.)  J2 + m2 p2^2            ] [xi2''] = [  u2 ] + [ m2 p2 g sin xi2           ]

with J = J1 + m1 p1^2 + m2 l1^2 (A18). The seed prints the (2, 2) entry as "J2 m2 p2^2";
the sum J2 + m2 p2^2 (inertia of link 2 about the hip) is what the model requires, so that
is used. Adding the two rows eliminates u2:

    (J + m2 l1 p2 cos(xi1 - xi2)) xi1'' = (m1 p1 + m2 l1) g sin xi1 + m2 p2 g sin xi2
                                          - (J2 + m2 p2^2 + m2 l1 p2 cos(xi1 - xi2)) xi2''

which is integrated with the body trajectory (A15) prescribed. Linearising about
xi1 = 0, xi2 = 3 pi/2 with xi2_max = 0 gives xi1'' = a xi1 - b (8)/(A17) with
a = (m1 p1 + m2 l1) g / J and b = m2 p2 g / J (A18), when the coupling term
m2 l1 p2 cos(xi1 - xi2) xi1'' is dropped as the seed does; keeping it (xi1'' ~ -b is not
small) gives the slope a - b m2 l1 p2 / J instead (:attr:`PaceRoll.a_linearised`).
"""
import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from ._validate import (arithmetic_errors_as_value_errors, count, nonnegative, number, positive, real_array,
                        roll_angle, show)

__all__ = ["PaceRoll", "body_roll", "SupportPhase", "simulate_support", "steady_residual", "SteadyWalk",
           "steady_walk", "linear_steady_motion", "max_period_pace", "max_period_pace_linear",
           "max_period_pace_simulated", "b_from_max_period"]

#: Integration tolerances of the support-phase simulation (relative and absolute, on rad and rad/s).
RTOL, ATOL = 1e-11, 1e-12
#: Most right-hand-side evaluations of one support phase. Collie-2's phases take at most ~400
#: (the notebook's longest, a 1.5 s fall, included); far more means dynamics too fast or badly
#: scaled to integrate at RTOL (found by hypothesis: p2 = g = 1e10 took minutes).
MAX_EVALUATIONS = 100_000


class _TooMuchWork(Exception):
    pass


@dataclass(frozen=True)
class PaceRoll:
    """Parameters of the double inverted pendulum (A14); immutable. See the module doc."""
    m1: float
    p1: float
    J1: float
    l1: float
    m2: float
    p2: float
    J2: float
    gravity: float = 9.81

    def __post_init__(self):
        for name in ("m1", "l1", "m2", "p2", "gravity"):
            positive(name, getattr(self, name))
        for name in ("p1", "J1", "J2"):
            nonnegative(name, getattr(self, name))
        # Found by a search over finite extreme parameters: J underflowed to 0 (a and b then
        # divided by zero) or the coefficients of (A14) overflowed. Every coefficient the
        # model uses must be finite, and J, a and b positive.
        names = "m1, p1, J1, l1, m2, p2, J2, gravity"
        try:
            terms = {"J": self.J, "a": self.a, "b": self.b, "a_linearised": self.a_linearised,
                     "J2 + m2 p2^2": self.J2 + self.m2 * self.p2**2, "m2 l1 p2": self.m2 * self.l1 * self.p2,
                     "(m1 p1 + m2 l1) g": (self.m1 * self.p1 + self.m2 * self.l1) * self.gravity}
        except (OverflowError, ZeroDivisionError) as e:
            raise ValueError(f"{names}: a coefficient of (A14)/(A18) is out of the range of floating point "
                             f"for {self!r} ({e}; rescale the units)") from None
        for k, v in terms.items():
            if not math.isfinite(v) or (k in ("J", "a", "b") and not v > 0.0):
                raise ValueError(f"{names}: {k} of (A14)/(A18) is {v:g} for {self!r}, out of the range of "
                                 "floating point (rescale the units)")

    @property
    def J(self):
        """J = J1 + m1 p1^2 + m2 l1^2 (A18): inertia of link 1 plus the point mass m2 at the hips (kg m^2)."""
        return self.J1 + self.m1 * self.p1**2 + self.m2 * self.l1**2

    @property
    def a(self):
        """a = (m1 p1 + m2 l1) g / J (A18) (1/s^2)."""
        return (self.m1 * self.p1 + self.m2 * self.l1) * self.gravity / self.J

    @property
    def b(self):
        """b = m2 p2 g / J (A18) (1/s^2)."""
        return self.m2 * self.p2 * self.gravity / self.J

    @property
    def a_linearised(self):
        """The slope of xi1'' in xi1 at xi1 = 0 (level body) of the u2-free equation: a - b m2 l1 p2 / J.

        Derived, not in the seed: the coupling m2 l1 p2 cos(xi1 - xi2) = -m2 l1 p2 sin xi1
        multiplies xi1'' = -b, which is not small, so it contributes to first order; (A18)
        drops it. For the assumed Collie-2 it is about 5 % below a.
        """
        return self.a - self.b * self.m2 * self.l1 * self.p2 / self.J

    def mass_matrix(self, xi1, xi2):
        """The 2 x 2 matrix of (A14) (with the (2, 2) entry J2 + m2 p2^2, see the module doc)."""
        c = self.m2 * self.l1 * self.p2 * np.cos(xi1 - xi2)
        return np.array([[self.J, c], [c, self.J2 + self.m2 * self.p2**2]])

    def gravity_torques(self, xi1, xi2):
        """The last vector of (A14): ((m1 p1 + m2 l1) g sin xi1, m2 p2 g sin xi2)."""
        g = self.gravity
        return np.array([(self.m1 * self.p1 + self.m2 * self.l1) * g * np.sin(xi1), self.m2 * self.p2 * g * np.sin(xi2)])

    def support_acceleration(self, xi1, xi2, xi2dd):
        """xi1'' from the sum of the rows of (A14) (u2 eliminated) for a prescribed body roll."""
        M = self.mass_matrix(xi1, xi2)
        G = self.gravity_torques(xi1, xi2)
        return (G[0] + G[1] - (M[0, 1] + M[1, 1]) * xi2dd) / (M[0, 0] + M[1, 0])

    def hip_torque(self, xi1, xi2, xi1dd, xi2dd):
        """The hip roll torque u2 that realises (xi1'', xi2''), from the second row of (A14) (N m)."""
        M = self.mass_matrix(xi1, xi2)
        G = self.gravity_torques(xi1, xi2)
        return M[1, 0] * xi1dd + M[1, 1] * xi2dd - G[1]

    def balance_angle(self):
        """The angle where xi1'' = 0 with the body level (xi2 = 3 pi/2, xi2'' = 0): sin xi1 = b / a.

        Beyond it (moving outwards) gravity tips the supporting legs over; in the
        linearisation (8) it is xi1 = b / a, the bound of (9).
        """
        r = self.b / self.a
        if r >= 1.0:
            raise ValueError(f"p2: b / a = {r:g} >= 1, the supporting legs have no balance angle (p2 = {self.p2:g} m)")
        return float(np.arcsin(r))

    @classmethod
    def collie2(cls):
        """An assumed Collie-2 roll model (the seed does not give the link parameters).

        Derived, not from the seed: each leg is a uniform rod of length l = 0.3 m whose
        inertia about the hip is J_swing = 0.0153 kg m^2 (section 5), so m_leg = 3 J / l^2
        = 0.51 kg; link 1 is the two supporting legs (m1 = 1.02 kg, p1 = 0.15 m,
        J1 = m1 l^2 / 12); link 2 is the rest of the 7.5 kg robot (Fig 1), m2 = 6.48 kg.
        The lateral offset p2 is chosen so that b of (A18) equals the b implied by the
        seed's pace limit (10) with xi_limit = 10 deg and T_max = 0.85 s (section 4.3),
        b = 32 xi_limit / T_max^2 = 7.73 1/s^2. J2 = 0.027 kg m^2 (a 6.48 kg box of
        0.2 x 0.1 m cross-section) only matters for a body roll xi2_max > 0.
        """
        l, J_swing, total = 0.3, 0.0153, 7.5
        m_leg = 3.0 * J_swing / l**2
        m1, p1, J1 = 2.0 * m_leg, 0.5 * l, 2.0 * m_leg * l**2 / 12.0
        m2 = total - m1
        J = J1 + m1 * p1**2 + m2 * l**2
        b = b_from_max_period(0.85, np.radians(10.0))
        p2 = b * J / (m2 * 9.81)
        return cls(m1=m1, p1=p1, J1=J1, l1=l, m2=m2, p2=p2, J2=m2 * (0.2**2 + 0.1**2) / 12.0)


@arithmetic_errors_as_value_errors
def body_roll(t, T, xi2_max=0.0):
    """The body roll trajectory (A15): xi2 = xi2_max sin^2(pi t / T0) + 3 pi / 2, T0 = T/2 (A16).

    Returns (xi2, xi2', xi2''). The seed restricts 0 < xi2_max < 0.1 rad and then sets
    xi2_max = 0 for the analysis; values in [0, 0.1] are accepted here.
    """
    T = positive("T", T)
    xi2_max = nonnegative("xi2_max", xi2_max)
    if xi2_max > 0.1:
        raise ValueError(f"xi2_max: (A16) requires xi2_max < 0.1 rad, got {xi2_max:g}")
    return _body_roll(real_array("t", t), T, xi2_max)


def _body_roll(t, T, xi2_max):
    """(A15) on checked arguments (the right-hand side of the support phase calls it)."""
    w = np.pi / (0.5 * T)
    # sin^2(w t) = (1 - cos 2 w t) / 2
    return (xi2_max * np.sin(w * t) ** 2 + 1.5 * np.pi,
            xi2_max * w * np.sin(2.0 * w * t),
            2.0 * xi2_max * w**2 * np.cos(2.0 * w * t))


@dataclass
class SupportPhase:
    """One simulated support phase: dense samples and whether the legs fell."""
    t: np.ndarray      #: times (s)
    xi: np.ndarray     #: xi1 (rad)
    xid: np.ndarray    #: xi1' (rad/s)
    fell: bool         #: xi1 reached fall_angle before the end
    t_end: float       #: end time: T0, the requested duration, or the fall (s)


def _linear_rhs(a, b):
    return lambda t, y: [y[1], a * y[0] - b]


def _nonlinear_rhs(model, T, xi2_max):
    if xi2_max > 0.1:
        raise ValueError(f"xi2_max: (A16) requires xi2_max < 0.1 rad, got {xi2_max:g}")

    def rhs(t, y):
        xi2, _, xi2dd = _body_roll(t, T, xi2_max)
        return [y[1], model.support_acceleration(y[0], xi2, xi2dd)]
    return rhs


def _model_ab(model):
    if isinstance(model, PaceRoll):
        return model.a, model.b
    try:
        a, b = model
    except (TypeError, ValueError):
        raise TypeError(f"model: expected a PaceRoll or a pair (a, b) of the linear model (8), got {show(model)}") from None
    return nonnegative("a", a), positive("b", b)


@arithmetic_errors_as_value_errors
def simulate_support(model, xi0, xid0, T, xi2_max=0.0, duration=None, fall_angle=np.pi / 2, n=201):
    """Integrate one support phase from xi1(0) = xi0, xi1'(0) = xid0.

    ``model`` is a :class:`PaceRoll` (the nonlinear (A14) with the body roll (A15)) or a
    pair ``(a, b)`` (the linear (8)/(A17)). The phase lasts T0 = T/2 unless ``duration`` is
    given (e.g. to follow a falling motion, Fig 6); it ends early when |xi1| reaches
    ``fall_angle`` (rad; default: the legs lie flat). scipy DOP853 at rtol 1e-11, atol 1e-12.
    """
    T = positive("T", T)
    tf = 0.5 * T if duration is None else positive("duration", duration)
    fall_angle = positive("fall_angle", fall_angle)
    n = count("n", n, minimum=2)
    xi0, xid0 = number("xi0", xi0), number("xid0", xid0)
    xi2_max = nonnegative("xi2_max", xi2_max)
    if isinstance(model, PaceRoll):
        rhs = _nonlinear_rhs(model, T, xi2_max)
    else:
        rhs = _linear_rhs(*_model_ab(model))
        if xi2_max:
            raise ValueError(f"xi2_max: the linear model (8) assumes xi2_max = 0, got {xi2_max:g}")

    def fall(t, y):
        return abs(y[0]) - fall_angle
    fall.terminal = True
    events = [fall]
    if isinstance(model, PaceRoll):
        # The coefficient of xi1'' in the summed rows of (A14): where it vanishes the roll is
        # not determined by (A14) (it can, for a large lateral offset p2) and xi1'' grows
        # without bound. The phase stops once the coefficient has fallen to 1e-6 of its
        # initial value (xi1'' a million times its scale), before the steps shrink to nothing.
        def coefficient(t, y):
            M = model.mass_matrix(y[0], _body_roll(t, T, xi2_max)[0])
            return M[0, 0] + M[1, 0]
        c0 = abs(coefficient(0.0, [xi0, xid0]))

        def singular(t, y):
            return abs(coefficient(t, y)) - 1e-6 * c0
        singular.terminal = True
        events.append(singular)
    evaluations = [0]

    def counted(t, y):
        evaluations[0] += 1
        if evaluations[0] > MAX_EVALUATIONS:
            raise _TooMuchWork
        return rhs(t, y)
    try:
        sol = solve_ivp(counted, (0.0, tf), [xi0, xid0], method="DOP853", rtol=RTOL, atol=ATOL,
                        dense_output=True, events=events)
    except _TooMuchWork:
        raise ValueError(f"model, T: one support phase needs more than {MAX_EVALUATIONS} evaluations of its "
                         "right-hand side: the roll dynamics are too fast or too badly scaled for these "
                         "parameters") from None
    t_end = float(sol.t[-1])
    if sol.status == -1 or (len(events) > 1 and sol.t_events[1].size):
        # Found by hypothesis: with a large lateral offset p2 the coefficient of xi1'' in the
        # summed rows of (A14) vanishes at some roll angle, and the integration stops there;
        # the truncated phase was returned as if it had run to its end.
        raise ValueError(f"model: the support phase cannot be integrated beyond t = {t_end:.4g} s "
                         f"(xi1 = {sol.y[0, -1]:.4g} rad): the coefficient of xi1'' in (A14) vanishes there "
                         f"for these link parameters ({sol.message})")
    t = np.linspace(0.0, t_end, n)
    y = sol.sol(t)
    return SupportPhase(t, y[0], y[1], bool(sol.status == 1), t_end)


@arithmetic_errors_as_value_errors
def steady_residual(model, xi0, xid0, T, xi2_max=0.0):
    """Residual of the steady-walk conditions (5)-(6) over one phase T0 = T/2 ((4), (7)):
    (xi1(0) + xi1(T0), xi1'(0) + xi1'(T0))."""
    ph = simulate_support(model, xi0, xid0, T, xi2_max, n=2)
    if ph.fell:
        raise ValueError(f"xi0, xid0: the supporting legs fall at t = {ph.t_end:.4g} s")
    return np.array([xi0 + ph.xi[-1], xid0 + ph.xid[-1]])


@arithmetic_errors_as_value_errors
def linear_steady_motion(a, b, T, t):
    """The steady solution of (8) under (5)-(7): xi1(t) = (b/a)(1 - cosh(sqrt(a)(t - T0/2)) / cosh(sqrt(a) T0/2)).

    Derived: with xi1 = b/a + A cosh(k(t - T0/2)) + B sinh(k(t - T0/2)), k = sqrt(a),
    condition (6) forces B = 0 and (5) forces A = -(b/a) / cosh(k T0/2), so xi1(0) = xi1(T0) = 0.
    For a -> 0 it tends to (b/2) t (T0 - t). Returns (xi1, xi1').
    """
    a, b, T = nonnegative("a", a), positive("b", b), positive("T", T)
    T0 = 0.5 * T
    t = real_array("t", t)
    if a * T0**2 < 1e-8:
        return 0.5 * b * t * (T0 - t), b * (0.5 * T0 - t)
    k = np.sqrt(a)
    # cosh(k s) / cosh(k T0/2) and sinh(k s) / cosh(k T0/2), s = t - T0/2, without overflow
    s, r = t - 0.5 * T0, np.abs(t - 0.5 * T0)
    e = np.exp(k * (r - 0.5 * T0)) / (1.0 + np.exp(-k * T0))
    ch, sh = e * (1.0 + np.exp(-2.0 * k * r)), np.sign(s) * e * (1.0 - np.exp(-2.0 * k * r))
    return (b / a) * (1.0 - ch), -(b / k) * sh


@dataclass
class SteadyWalk:
    """A steady support phase: initial state satisfying (5)-(6) and its peak roll."""
    xi0: float       #: xi1(0) (rad)
    xid0: float      #: xi1'(0) (rad/s)
    xi_max: float    #: max xi1 over the phase (rad); xi1(T0/2) when the motion is symmetric
    phase: SupportPhase


@arithmetic_errors_as_value_errors
def steady_walk(model, T, xi2_max=0.0):
    """The steady support phase of period T: the initial state satisfying (5)-(6).

    The body roll (A15) is symmetric about T0/2 and the equation is time-reversible, so
    the steady motion is symmetric: xi1(0) = xi1(T0) and xi1'(0) = -xi1'(T0), which with (5)
    gives xi1(0) = 0 (derived; :func:`linear_steady_motion` shows it for the linear model).
    xi1'(0) is then the root of xi1'(T0/2) = 0, found by bracketing (scipy brentq), which is
    robust near the separatrix where the shot is very sensitive. The result is checked
    against (5)-(6) on the full phase (residual <= 1e-9). Raises ValueError otherwise.
    """
    T = positive("T", T)
    a, b = _model_ab(model)
    half = 0.5 * 0.5 * T

    def mid_rate(v0):
        ph = simulate_support(model, 0.0, v0, T, xi2_max, duration=half, n=2)
        if not ph.fell:
            return ph.xid[-1]
        return np.sign(ph.xi[-1]) * (abs(ph.xid[-1]) + 1.0)  # fell outwards: too fast; inwards: too slow

    v_lo, v_hi = 0.0, max(float(linear_steady_motion(a, b, T, 0.0)[1]), 1e-3)
    if mid_rate(v_lo) >= 0.0:
        raise ValueError(f"model: the supporting legs do not swing back (b must pull them inwards), got {show(model)}")
    for _ in range(60):
        if mid_rate(v_hi) > 0.0:
            break
        v_lo, v_hi = v_hi, 2.0 * v_hi
    else:
        raise ValueError(f"T: no steady pace roll found for T = {T} s")
    v0 = brentq(mid_rate, v_lo, v_hi, xtol=1e-15, rtol=1e-15, maxiter=200)
    try:
        res = steady_residual(model, 0.0, v0, T, xi2_max)
    except ValueError as e:
        raise ValueError(f"T: no steady pace roll found for T = {T} s ({e})") from None
    if np.abs(res).max() > 1e-9:
        raise ValueError(f"T: no steady pace roll found for T = {T} s (residual of (5)-(6) {res})")
    ph = simulate_support(model, 0.0, v0, T, xi2_max, n=401)
    return SteadyWalk(0.0, float(v0), float(ph.xi.max()), ph)


@arithmetic_errors_as_value_errors
def max_period_pace(b, xi_limit):
    """Maximum period of the pace (10): T < sqrt(32 xi_limit / b) (s).

    From (5)-(9) with the term a xi1 of (8) ignored: xi1'' = -b gives the steady motion
    xi1 = (b/2) t (T0 - t) with peak b T0^2 / 8 = b T^2 / 32 at T0/2, and xi1_max < xi_limit.
    ``xi_limit`` in rad, in (0, pi/2) (the seed's 10 deg is ``np.radians(10)``).
    """
    return float(np.sqrt(32.0 * roll_angle("xi_limit", xi_limit) / positive("b", b)))


@arithmetic_errors_as_value_errors
def b_from_max_period(T_max, xi_limit):
    """The b for which (10) gives T_max: b = 32 xi_limit / T_max^2 (1/s^2); ``xi_limit`` in rad, in (0, pi/2)."""
    return 32.0 * roll_angle("xi_limit", xi_limit) / positive("T_max", T_max) ** 2


@arithmetic_errors_as_value_errors
def max_period_pace_linear(a, b, xi_limit):
    """Maximum period of the linear model (8) without dropping a xi1 (derived, not in the seed):
    the peak (b/a)(1 - 1/cosh(sqrt(a) T/4)) of :func:`linear_steady_motion` equals xi_limit at
    T = (4/sqrt(a)) arccosh(1 / (1 - a xi_limit / b)). Requires xi_limit < b/a (9)."""
    a, b, xi_limit = positive("a", a), positive("b", b), roll_angle("xi_limit", xi_limit)
    if xi_limit >= b / a:
        raise ValueError(f"xi_limit: (9) requires xi_limit < b/a = {b / a:.6g} rad")
    return float(4.0 / np.sqrt(a) * np.arccosh(1.0 / (1.0 - a * xi_limit / b)))


@arithmetic_errors_as_value_errors
def max_period_pace_simulated(model, xi_limit, xi2_max=0.0, T_bracket=(0.05, 2.5)):
    """The period at which the steady motion of ``model`` peaks at xi_limit (bisection on
    :func:`steady_walk`; ``xi_limit`` in rad, in (0, pi/2)). Raises ValueError if the bracket
    does not contain it."""
    xi_limit = roll_angle("xi_limit", xi_limit)

    def f(T):
        return steady_walk(model, T, xi2_max).xi_max - xi_limit
    try:
        lo, hi = (positive("T_bracket", T) for T in T_bracket)
    except TypeError:
        raise TypeError(f"T_bracket: expected two periods (lo, hi) in s, got {T_bracket!r}") from None
    if not lo < hi:
        raise ValueError(f"T_bracket: expected lo < hi, got {T_bracket!r}")
    try:
        flo, fhi = f(lo), f(hi)
    except ValueError as e:
        raise ValueError(f"T_bracket: {e}") from None
    if flo * fhi > 0:
        raise ValueError(f"T_bracket: the peak roll does not reach xi_limit between {lo} and {hi} s")
    return float(brentq(f, lo, hi, xtol=1e-10))
