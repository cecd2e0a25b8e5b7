"""Gait selection of seed 001, section 8.3.3, from the three criteria.

A gait can walk at speed V with period T when

- stability (section 4): T <= T_max of the gait at the stride S = V T / 2 (11);
- torque (13): S <= U_limit l T^2 / (48 J), i.e. T >= 24 J V / (U_limit l);
- structure (16): S <= 2 l, i.e. T <= 4 l / V.

Among its feasible periods a gait walks at the one minimising the energy per distance
(23); P is unimodal in T (one stationary point, :func:`~stridemap.studies.walking.optimal_period`),
so that is T_opt clipped to the feasible interval. The rule of 8.3.3: trot where both
gaits are possible (it needs less energy), pace where only the pace is possible.

Stability limits of Collie-2 (the defaults): trot T_max = 0.8 s at S = 0 and 0.6 s at
S = 6 cm (section 4.2, experiments), taken here as linear in S (the seed gives only the
two points; the line is extrapolated beyond 6 cm, a decision of this implementation);
pace T_max = 0.85 s at any stride (section 4.3).
"""
from dataclasses import dataclass, field

import numpy as np

from ._validate import arithmetic_errors_as_value_errors, choice, number, positive, real_array
from .energy import energy_per_distance, optimal_period

__all__ = ["StabilityLimit", "COLLIE2_LIMITS", "COLLIE2_SWING", "feasible_periods", "best_period",
           "GaitChoice", "choose_gait", "max_feasible_speed"]


@dataclass(frozen=True)
class StabilityLimit:
    """T_max(S) = T_max0 + slope S, clipped at 0 (s; slope in s/m, <= 0)."""
    T_max0: float
    slope: float = 0.0

    def __post_init__(self):
        positive("T_max0", self.T_max0)
        if number("slope", self.slope) > 0.0:
            raise ValueError(f"slope: must be <= 0 (longer strides are not more stable), got {self.slope}")

    def __call__(self, S):
        return np.maximum(self.T_max0 + self.slope * real_array("S", S), 0.0)

    def period_bound(self, V):
        """The largest T with T <= T_max(V T / 2): T = T_max0 / (1 - slope V / 2)."""
        return self.T_max0 / (1.0 - 0.5 * self.slope * positive("V", V))


#: Collie-2: trot 0.8 s at S = 0, 0.6 s at S = 0.06 m (section 4.2); pace 0.85 s (section 4.3).
COLLIE2_LIMITS = {"trot": StabilityLimit(0.8, (0.6 - 0.8) / 0.06), "pace": StabilityLimit(0.85)}
#: Collie-2 swing leg (section 5): U_limit (N m), J (kg m^2), l (m).
COLLIE2_SWING = {"U_limit": 1.15, "J": 0.0153, "l": 0.3}


@arithmetic_errors_as_value_errors
def feasible_periods(gait, V, limits=None, swing=None):
    """The interval (T_lo, T_hi) of periods at which ``gait`` can walk at speed V, or None."""
    V = positive("V", V)
    limits = COLLIE2_LIMITS if limits is None else limits
    swing = COLLIE2_SWING if swing is None else swing
    if not isinstance(limits, dict) or not all(isinstance(v, StabilityLimit) for v in limits.values()):
        raise TypeError(f"limits: expected a dict gait -> StabilityLimit, got {limits!r}")
    choice("gait", gait, sorted(limits))
    if not isinstance(swing, dict) or not {"U_limit", "J", "l"} <= set(swing):
        raise TypeError(f"swing: expected a dict with U_limit, J and l, got {swing!r}")
    U, J, l = (positive(k, swing[k]) for k in ("U_limit", "J", "l"))
    lo = 24.0 * J * V / (U * l)                               # torque (13) with (11)
    hi = min(limits[gait].period_bound(V), 4.0 * l / V)      # stability, structure (16)
    return (lo, hi) if lo <= hi else None


@arithmetic_errors_as_value_errors
def best_period(gait, V, limits=None, swing=None):
    """(T, P): the energy-optimal feasible period of ``gait`` at V and its P (J/m), or None."""
    interval = feasible_periods(gait, V, limits, swing)
    if interval is None:
        return None
    T = float(np.clip(optimal_period(gait, V), *interval))
    return T, float(energy_per_distance(gait, T, V))


@dataclass(frozen=True)
class GaitChoice:
    """Result of :func:`choose_gait`."""
    speed: float
    gait: object            #: 'trot', 'pace' or None (no gait can walk this fast)
    period: float           #: the chosen period (s), nan if gait is None
    energy: float           #: P at that period (J/m), nan if gait is None
    options: dict = field(default_factory=dict)  #: gait -> (T, P) or None, for every gait considered


@arithmetic_errors_as_value_errors
def choose_gait(V, limits=None, swing=None, preference=("trot", "pace")):
    """Section 8.3.3: the first gait of ``preference`` that is feasible at V (trot, else pace),
    at its energy-optimal feasible period. ``options`` holds every gait's (T, P) so the rule can
    be checked against the energies (8.3.1: trot needs less where both are possible)."""
    V = positive("V", V)
    options = {g: best_period(g, V, limits, swing) for g in preference}
    for g in preference:
        if options[g] is not None:
            return GaitChoice(V, g, options[g][0], options[g][1], options)
    return GaitChoice(V, None, float("nan"), float("nan"), options)


@arithmetic_errors_as_value_errors
def max_feasible_speed(gait, limits=None, swing=None, V_hi=10.0):
    """The largest speed at which ``gait`` has a feasible period (bisection, m/s)."""
    V_hi = positive("V_hi", V_hi)
    lo, hi = 1e-9, V_hi
    if feasible_periods(gait, lo, limits, swing) is None:
        return 0.0
    if feasible_periods(gait, hi, limits, swing) is not None:
        return hi
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if feasible_periods(gait, mid, limits, swing) is None:
            hi = mid
        else:
            lo = mid
        if hi - lo < 1e-13:
            break
    return lo

