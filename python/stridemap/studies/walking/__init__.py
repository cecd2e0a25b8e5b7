"""Criteria of the dynamic walk of a quadruped: stability, maximum speed and energy
(seed 001, Kimura, Shimoyama & Miura, *Dynamics in the dynamic walk of a quadruped robot*).

- :mod:`.roll` -- roll of the pace as a double inverted pendulum (A14)-(A18), one support
  phase, the steady-walk conditions (4)-(7) and the maximum period (10);
- :mod:`.speed` -- the cubic swing (A20)-(A22), swing torque (12), stride and speed limits
  (13)-(19);
- :mod:`.energy` -- the energy model (23)/(A29) with Table A1 and the optimal period (Fig 9);
- :mod:`.gait_choice` -- feasible periods under the three limits and the gait rule of 8.3.3.

Units are SI; angles in rad. Example::

    import stridemap as sm
    sm.studies.walking.max_stride(1.15, 0.0153, 0.3, 0.8)     # 0.30 m (section 5)
    sm.studies.walking.max_speed(1.15, 0.0153, 0.3, 0.8)      # MaxSpeed(speed=0.75, case='a', ...)
    sm.studies.walking.optimal_period("trot", 0.25)           # 0.618 s (Table 2 lists 0.63 s)
"""
from .energy import (TABLE_A1, EnergyCoefficients, coefficients, energy_gradient, energy_per_cycle,
                     energy_per_distance, energy_terms, optimal_period)
from .gait_choice import (COLLIE2_LIMITS, COLLIE2_SWING, GaitChoice, StabilityLimit, best_period,
                          choose_gait, feasible_periods, max_feasible_speed)
from .roll import (PaceRoll, SteadyWalk, SupportPhase, b_from_max_period, body_roll, linear_steady_motion,
                   max_period_pace, max_period_pace_linear, max_period_pace_simulated, simulate_support,
                   steady_residual, steady_walk)
from .speed import (MaxSpeed, SwingTrajectory, max_speed, max_stride, peak_swing_acceleration, speed_bound,
                    stride_limit, swing_torque, swing_trajectory, type_b_period, walking_speed)

__all__ = [
    "PaceRoll", "body_roll", "SupportPhase", "simulate_support", "steady_residual", "SteadyWalk", "steady_walk",
    "linear_steady_motion", "max_period_pace", "max_period_pace_linear", "max_period_pace_simulated",
    "b_from_max_period",
    "walking_speed", "SwingTrajectory", "swing_trajectory", "peak_swing_acceleration", "swing_torque",
    "max_stride", "speed_bound", "stride_limit", "type_b_period", "MaxSpeed", "max_speed",
    "EnergyCoefficients", "TABLE_A1", "coefficients", "energy_terms", "energy_per_distance",
    "energy_per_cycle", "energy_gradient", "optimal_period",
    "StabilityLimit", "COLLIE2_LIMITS", "COLLIE2_SWING", "feasible_periods", "best_period", "GaitChoice",
    "choose_gait", "max_feasible_speed",
]
