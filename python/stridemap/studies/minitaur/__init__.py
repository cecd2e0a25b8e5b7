"""Seed 002 (a thesis: the Minitaur bounding with a virtual pivot point policy and DLQR):

- :mod:`.tables` -- the thesis' data: Tables 4.1-4.4 and Appendix B, citing them;
- :mod:`.diagnostics` -- per-stride motor torques and speeds, forces, friction, energy;
- :mod:`.control` -- discrete LQR on the return map (3.23)-(3.26) with the weights (4.4),
  the controllers of the thesis' gaits, recovery from a step down (Table 4.1);
- :mod:`.basins` -- the stride's domain constraint and the SOS basin with it;
- :mod:`.transitions` -- safe gait transitions (Figs 4.10-4.11);
- :mod:`.tuning` -- the step-down tuning within the motor limits.

The model is :class:`stridemap.models.Minitaur`, the policy
:class:`stridemap.policies.VirtualPivot`; both are re-exported here.

Quick start::

    import stridemap as sm
    m = sm.models.Minitaur()
    pol = sm.policies.VirtualPivot(k_p=2300, k_a=2300, d_p=0, d_a=0, l_p=0.2, theta_td_p=1.8294)
    P = sm.ReturnMap(m, pol)
    x1, A = P.jacobian([3.1784, 0.1305, 0.0288, -16.6392, 12.4912, -6.7321])
"""
from ...models.minitaur import PASSIVE_LEGS, FiveBarLeg, Minitaur, Terrain
from ...policies.minitaur import VirtualPivot
from . import basins, control, diagnostics, tables, transitions, tuning
from .tables import APPENDIX_B, TABLE_4_2_SPEEDS, TABLE_4_4, appendix_b_quadratic, thesis_tables
from .diagnostics import MOTOR_LIMITS, PHASE_ORDER, MotorLimits, StrideDiagnostics, stride_diagnostics
from .control import (ALPHA_SETS, DLQR_Q_4_4, DLQR_R_4_4, VppDlqr, max_step_down, recovers, stepped_map,
                      table_controller)
from .basins import minitaur_estimate, touchdown_clearance
from .transitions import TransitionResult, simulated_transition_matrix, transition_simulation

__all__ = [
    "Minitaur", "VirtualPivot", "FiveBarLeg", "Terrain", "PASSIVE_LEGS", "MotorLimits", "MOTOR_LIMITS",
    "DLQR_Q_4_4", "DLQR_R_4_4", "StrideDiagnostics", "stride_diagnostics", "VppDlqr", "ALPHA_SETS", "PHASE_ORDER",
    "stepped_map", "recovers", "max_step_down", "thesis_tables", "table_controller", "TABLE_4_2_SPEEDS",
    "TABLE_4_4", "APPENDIX_B", "appendix_b_quadratic", "minitaur_estimate", "touchdown_clearance",
    "TransitionResult", "transition_simulation", "simulated_transition_matrix", "basins", "control",
    "diagnostics", "tables", "transitions", "tuning",
]
