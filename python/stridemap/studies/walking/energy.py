"""Energy consumption of the dynamic walk (seed 001, section 6.2.1 and Appendix D).

The Joule loss of one cycle is split into four terms (A24)-(A28) and divided by the
distance walked in one cycle, V_G T (22), giving the energy per distance (J/m)

    P(T, V) = C_sw V / T^2 + C_up / (V T^4) + C_sp T^2 V + C_body / V      (23) = (A29)

with T the period (s) and V = V_G the speed (m/s). The coefficients of Collie-2 are those
of Table A1, used as printed. The units follow from (A25)-(A28), where each term is an
energy per cycle (J): C_sw in J s^3/m^2, C_up in J s^3, C_sp in J/(m^2 s), C_body in J/s.
Table A1's labels agree for C_up and C_body; its "J/m^2 s" for C_sw and "J s^3/m^2" for
C_sp do not follow from (A25) and (A27) and are taken to be extraction or typesetting slips.
"""
from dataclasses import dataclass

import numpy as np

from ._validate import arithmetic_errors_as_value_errors, nonnegative, positive_array, show

__all__ = ["EnergyCoefficients", "TABLE_A1", "coefficients", "energy_terms", "energy_per_distance",
           "energy_per_cycle", "energy_gradient", "optimal_period"]


@dataclass(frozen=True)
class EnergyCoefficients:
    """The four coefficients of (A29)."""
    C_sw: float    #: swinging the legs forward, term C_sw V / T^2
    C_up: float    #: lifting the swing legs, term C_up / (V T^4)
    C_sp: float    #: holding the supporting legs against gravity, term C_sp T^2 V
    C_body: float  #: holding the body up (pace only), term C_body / V

    def __post_init__(self):
        for name in ("C_sw", "C_up", "C_sp", "C_body"):
            object.__setattr__(self, name, nonnegative(name, getattr(self, name)))


#: Table A1 of seed 001 (Collie-2, swing-up height 0.5 cm).
TABLE_A1 = {
    "trot": EnergyCoefficients(C_sw=80.0, C_up=0.18, C_sp=650.0, C_body=0.0),
    "pace": EnergyCoefficients(C_sw=80.0, C_up=0.0, C_sp=650.0, C_body=42.0),
}


@arithmetic_errors_as_value_errors
def coefficients(gait):
    """The coefficients of ``gait``: 'trot', 'pace' (Table A1) or an :class:`EnergyCoefficients`."""
    if isinstance(gait, EnergyCoefficients):
        return gait
    if isinstance(gait, str) and gait in TABLE_A1:
        return TABLE_A1[gait]
    raise ValueError(f"gait: expected 'trot', 'pace' or EnergyCoefficients, got {gait!r} "
                     "(Table A1 gives no coefficients for the crawl)")


def _scalar_or_array(x):
    return float(x) if np.ndim(x) == 0 else x


@arithmetic_errors_as_value_errors
def energy_terms(gait, T, V):
    """The four terms of (23) as a dict (J/m), broadcast over arrays T and V."""
    c = coefficients(gait)
    T, V = positive_array("T", T), positive_array("V", V)
    with np.errstate(over="ignore", under="ignore"):
        terms = {"swing": c.C_sw * V / T**2, "up": c.C_up / (V * T**4), "support": c.C_sp * T**2 * V,
                 "body": c.C_body / V + 0.0 * T}
    if not all(np.all(np.isfinite(v)) for v in terms.values()):
        raise ValueError(f"T, V: a term of (23) overflows for T = {show(T.tolist())} s, V = {show(V.tolist())} m/s")
    return {k: _scalar_or_array(v) for k, v in terms.items()}


@arithmetic_errors_as_value_errors
def energy_per_distance(gait, T, V):
    """Energy consumption P (J/m) of (23)/(A29) at period T (s) and speed V (m/s); broadcasts."""
    return _scalar_or_array(sum(np.asarray(v) for v in energy_terms(gait, T, V).values()))


@arithmetic_errors_as_value_errors
def energy_per_cycle(gait, T, V):
    """Joule loss of one cycle E_e = P V T (22) (J)."""
    T, V = positive_array("T", T), positive_array("V", V)
    return _scalar_or_array(np.asarray(energy_per_distance(gait, T, V)) * V * T)


@arithmetic_errors_as_value_errors
def energy_gradient(gait, T, V):
    """dP/dT = -2 C_sw V / T^3 - 4 C_up / (V T^5) + 2 C_sp T V (J/(m s)); broadcasts."""
    c = coefficients(gait)
    T, V = positive_array("T", T), positive_array("V", V)
    return _scalar_or_array(-2.0 * c.C_sw * V / T**3 - 4.0 * c.C_up / (V * T**5) + 2.0 * c.C_sp * T * V)


def _optimal_period_scalar(c, V):
    # dP/dT = 0, times T^5 / (2 V), in y = T^2:  f(y) = C_sp y^3 - C_sw y - q = 0 with
    # q = 2 C_up / V^2. With C_sp > 0 it has one sign change, so exactly one positive root
    # (Descartes), and dP/dT < 0 below it, > 0 above: the root is the global minimiser of P.
    # f is convex and increasing for y >= y0 = sqrt(C_sw / C_sp) >= the root's lower bound
    # (f(y0) = -q <= 0), and f(y0 + (q / C_sp)^(1/3)) >= 0, so Newton from that point
    # decreases monotonically to the root. It runs on z = y / s (s = the start) to avoid
    # overflow for extreme speeds.
    with np.errstate(over="ignore"):
        q = 2.0 * c.C_up / V**2
    if not np.isfinite(q):
        raise ValueError(f"V: {V} m/s is too small, 2 C_up / V^2 overflows")
    y0 = np.sqrt(c.C_sw / c.C_sp)
    s = y0 + np.cbrt(q / c.C_sp)
    c1, c0 = c.C_sw / s / s, q / s / s / s
    z = 1.0
    for _ in range(200):
        step = (c.C_sp * z**3 - c1 * z - c0) / (3.0 * c.C_sp * z**2 - c1)
        z -= step
        if abs(step) <= 1e-16 * z:
            break
    return float(np.sqrt(z * s))


@arithmetic_errors_as_value_errors
def optimal_period(gait, V):
    """Period T_opt (s) minimising P at speed V: the positive root of dP/dT = 0 (Fig 9).

    dP/dT = 0 is the cubic C_sp V^2 y^3 - C_sw V^2 y - 2 C_up = 0 in y = T^2; for the pace
    (C_up = 0) T_opt = (C_sw / C_sp)^(1/4) at every speed. Broadcasts over an array V.
    Raises ValueError when P has no minimum in T (C_sp = 0, or C_sw = C_up = 0).
    """
    c = coefficients(gait)
    if c.C_sp == 0.0:
        raise ValueError(f"gait: C_sp = 0, P decreases with T without bound and has no optimal period, got {c!r}")
    if c.C_sw == 0.0 and c.C_up == 0.0:
        raise ValueError(f"gait: C_sw = C_up = 0, P increases with T and has no optimal period > 0, got {c!r}")
    V = positive_array("V", V)
    out = np.vectorize(lambda v: _optimal_period_scalar(c, v), otypes=[float])(V)
    return _scalar_or_array(out)
