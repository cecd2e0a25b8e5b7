"""Maximum speed of the dynamic walk (seed 001, section 5 and Appendix C).

Conventions (SI): the stride ``S`` (m) is the foot's travel relative to the body in one
support phase, the period ``T`` (s) is one full gait cycle, the duty factor is
alpha = 0.5, so a support (and a swing) phase lasts ``T0 = T/2`` and the speed is
``V_G = 2 S / T`` (11). The swing leg is the one-link model of Fig 7: length ``l`` (m),
moment of inertia ``J`` (kg m^2) about the hip, angle ``theta`` (rad) from the vertical,
positive when the foot is behind the hip; ``U_limit`` (N m) is the actuator's torque limit.
"""
from dataclasses import dataclass

import numpy as np

from ._validate import arithmetic_errors_as_value_errors, positive, positive_array, real_array, show

__all__ = [
    "walking_speed", "swing_trajectory", "SwingTrajectory", "peak_swing_acceleration", "swing_torque",
    "max_stride", "speed_bound", "stride_limit", "type_b_period", "max_speed", "MaxSpeed",
]


@arithmetic_errors_as_value_errors
def walking_speed(S, T):
    """Speed V_G = 2 S / T (11) for the duty factor 0.5 (m/s)."""
    return 2.0 * real_array("S", S) / positive_array("T", T)


@dataclass(frozen=True)
class SwingTrajectory:
    """The cubic swing-leg angle theta(t) = c0 + c1 t + c2 t^2 + c3 t^3 on [0, T0] of (A20)-(A21)."""
    coefficients: np.ndarray  #: (c0, c1, c2, c3)
    T0: float                 #: swing time T/2 (s)

    def angle(self, t):
        c0, c1, c2, c3 = self.coefficients
        t = real_array("t", t)
        with np.errstate(over="ignore", invalid="ignore"):
            return _finite_cubic(t, c0 + t * (c1 + t * (c2 + t * c3)))

    def velocity(self, t):
        _, c1, c2, c3 = self.coefficients
        t = real_array("t", t)
        with np.errstate(over="ignore", invalid="ignore"):
            return _finite_cubic(t, c1 + t * (2.0 * c2 + 3.0 * t * c3))

    def acceleration(self, t):
        _, _, c2, c3 = self.coefficients
        t = real_array("t", t)
        with np.errstate(over="ignore", invalid="ignore"):
            return _finite_cubic(t, 2.0 * c2 + 6.0 * c3 * t)


def _finite_cubic(t, value):
    """The cubic's value, or ValueError naming t where it overflows (|t| far beyond T0)."""
    if not np.all(np.isfinite(value)):
        raise ValueError(f"t: the swing cubic overflows at t = {t[~np.isfinite(value)].ravel()[0]:g} s "
                         "(the swing lasts T0)")
    return value


@arithmetic_errors_as_value_errors
def swing_trajectory(S, l, T):
    """The cubic of Appendix C, (A20)-(A21), for stride ``S``, leg length ``l``, period ``T``.

    Boundary conditions, with ``T0 = T/2``:
    theta(0) = S/(2l), theta'(0) = V_G/l = S/(l T0), theta(T0) = -theta(0), theta'(T0) = theta'(0).
    (The seed prints theta(0) = s/(2l) with a lower-case s, an extraction slip for the stride S.)
    The foot leaves the ground moving with it (backwards relative to the body at V_G) and
    lands the same way, so the swing reverses the angle against the end velocities.
    """
    S, l, T = positive("S", S), positive("l", l), positive("T", T)
    T0 = 0.5 * T
    th0, w = S / (2.0 * l), S / (l * T0)
    # theta = th0 + w t + c2 t^2 + c3 t^3 with theta(T0) = -th0, theta'(T0) = w:
    # c2 = -3 (2 th0 + w T0) / T0^2, c3 = 2 (2 th0 + w T0) / T0^3.
    q = 2.0 * th0 + w * T0
    c = np.array([th0, w, -3.0 * q / T0**2, 2.0 * q / T0**3])
    if not np.all(np.isfinite(c)):
        raise ValueError(f"S, l, T: the coefficients of the cubic overflow ({c.tolist()})")
    return SwingTrajectory(c, T0)


@arithmetic_errors_as_value_errors
def peak_swing_acceleration(S, l, T):
    """max |theta''| on [0, T0] = |6 (2 theta(0) + T0 theta'(0))| / T0^2 = 48 S / (l T^2) (A22).

    (The seed's last line reads 48S/(IT^2); the I is the leg length l.) theta'' of a cubic is
    linear in t, so the maximum is at t = 0 or t = T0, where it is -+6(2 theta(0) + T0 theta'(0))/T0^2.
    """
    S, l, T = positive("S", S), positive("l", l), positive("T", T)
    return 48.0 * S / (l * T**2)


@arithmetic_errors_as_value_errors
def swing_torque(J, S, l, T):
    """Peak inertial torque of the swing U_max = J max|theta''| = 48 J S / (l T^2) (12), (A19), (A23)."""
    return positive("J", J) * peak_swing_acceleration(S, l, T)


@arithmetic_errors_as_value_errors
def max_stride(U_limit, J, l, T):
    """Largest stride the swing actuator allows: S <= U_limit l T^2 / (48 J) (13); at T = T_max, (14)."""
    U, J, l = positive("U_limit", U_limit), positive("J", J), positive("l", l)
    T = positive_array("T", T)
    with np.errstate(over="ignore"):
        out = U * l * T**2 / (48.0 * J)
    if not np.all(np.isfinite(out)):
        raise ValueError(f"T: the stride bound U_limit l T^2 / (48 J) overflows for T = {show(T.tolist())} s")
    return float(out) if out.ndim == 0 else out


@arithmetic_errors_as_value_errors
def speed_bound(U_limit, J, l, T):
    """Largest speed at period T set by the torque limit: V_G <= U_limit l T / (24 J) (15)."""
    return 2.0 * max_stride(U_limit, J, l, T) / positive_array("T", T)


@arithmetic_errors_as_value_errors
def stride_limit(l):
    """Structural limit of the stride S_limit = 2 l (16)."""
    return 2.0 * positive("l", l)


@arithmetic_errors_as_value_errors
def type_b_period(U_limit, J):
    """The period maximising the speed when the stride is held at 2l: T = sqrt(96 J / U_limit) (18).

    With S = 2l, V_G = 4l/T falls with T, and the torque limit (13) at S = 2l requires
    T >= sqrt(96 J / U_limit); the speed is largest at that bound (point B of Fig 8).
    """
    return float(np.sqrt(96.0 * positive("J", J) / positive("U_limit", U_limit)))


@dataclass(frozen=True)
class MaxSpeed:
    """Result of :func:`max_speed`."""
    speed: float    #: V_Gmax (m/s), (17) or (19)
    case: str       #: 'a' (S_max < 2l, point A of Fig 8) or 'b' (S_max > 2l, point B)
    period: float   #: the period at which the maximum is reached: T_max ('a') or (18) ('b') (s)
    stride: float   #: the stride there: S_max ('a') or 2l ('b') (m)
    S_max: float    #: (14): the torque-limited stride at T_max (m)


@arithmetic_errors_as_value_errors
def max_speed(U_limit, J, l, T_max):
    """Maximum walking speed and its limiting case (seed 001, (14)-(19)).

    Type a, S_max = U_limit l T_max^2 / (48 J) <= 2l: V_Gmax = U_limit l T_max / (24 J) (17),
    reached at T = T_max. Type b, S_max > 2l: the stride is capped at 2l (16) and the speed is
    largest at T = sqrt(96 J / U_limit) (18) (< T_max), V_Gmax = l sqrt(U_limit / (6 J)) (19).
    At S_max = 2l both formulas give the same speed; the case is reported as 'a'.
    """
    U, J, l, T_max = positive("U_limit", U_limit), positive("J", J), positive("l", l), positive("T_max", T_max)
    S_max = max_stride(U, J, l, T_max)
    if S_max <= 2.0 * l:
        return MaxSpeed(U * l * T_max / (24.0 * J), "a", T_max, S_max, S_max)
    return MaxSpeed(float(l * np.sqrt(U / (6.0 * J))), "b", type_b_period(U, J), 2.0 * l, S_max)
