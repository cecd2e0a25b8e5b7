"""Tuning the Minitaur's VPP + DLQR loop (seed 002) for the largest step down it recovers
from within the motor limits: 3.5 N m of motor torque and the friction cone mu = 0.9
(:data:`stridemap.studies.minitaur.MOTOR_LIMITS`).

- :func:`step_down_trial` simulates one step down (section 4.1.3) with the per-stride
  diagnostics and reports whether the loop recovers, the peak torque and friction ratio
  and where (stride and phase) they occur;
- :func:`max_step_down_within_limits` is Table 4.1's bisection with the limits added:
  the largest depth recovered with the peaks inside the limits;
- :class:`StepDownDesign` maps a parameter vector x (the nominal VPP stiffness and leg
  length, and log10 scalings of the DLQR weights (4.4)) to a :class:`VppDlqr` on the
  alpha_3 gait;
- :class:`StepDownObjective` is ``x -> -(largest step down within the limits)`` for
  :func:`stridemap.tune` (derivative-free), or the limit margin at a fixed depth.

Quick start::

    import stridemap as sm
    from stridemap.studies.minitaur import tuning as mt
    design = mt.StepDownDesign()
    C = design.controller(mt.TUNED_X)
    print(mt.max_step_down_within_limits(C))            # 0.064 m (untuned: 0.022 m)
    print(mt.step_down_trial(C, 0.041).peak_torque)      # 3.116 N m (untuned: 4.910 N m)
    f = mt.StepDownObjective(design)                     # x -> -(largest step within the limits)
    r = sm.tune(f, mt.TUNED_X, design.bounds, max_evaluations=12)
"""
import math
from dataclasses import dataclass

import numpy as np

from ... import _core
from ..._util import validate as check
from ...control.tuning import Scenarios
from ...gaits.gait import fixed_point
from ...maps.return_map import ReturnMap
from ...models.minitaur import Minitaur
from ...policies.minitaur import VirtualPivot
from .control import ALPHA_SETS, DLQR_Q_4_4, DLQR_R_4_4, VppDlqr, as_controller, stepped_map
from .diagnostics import MOTOR_LIMITS, MotorLimits, stride_diagnostics
from .tables import thesis_tables

__all__ = ["StepDownTrial", "step_down_trial", "max_step_down_within_limits", "StepDownDesign",
           "StepDownObjective", "UNTUNED_X", "TUNED_X", "TUNED_STEP_DOWN", "MARGIN_LIMITS", "TRAINING_STEP_AT",
           "HELD_OUT_STEP_AT", "robust_step_down_objective", "ROBUST_X", "ROBUST_STEP_DOWN"]


@dataclass(frozen=True)
class StepDownTrial:
    """One step-down test of a closed loop (:func:`step_down_trial`)."""

    depth: float                 #: m
    recovered: bool              #: no failure and |z_N - z*| < tol
    distance: float              #: |z_N - z*| (inf when a stride failed)
    failure: str                 #: the StrideError's message, or "" when every stride ran
    peak_torque: float           #: N m, over every stride (NaN when a stride failed)
    peak_friction_ratio: float   #: |GRF_h / GRF_v|
    peak_speed: float            #: rad/s
    torque_at: tuple             #: (stride, phase) of the peak torque (stride 0 is the first)
    friction_at: tuple           #: (stride, phase) of the peak friction ratio

    def within(self, limits=MOTOR_LIMITS):
        """Recovered, with the peak torque and friction ratio inside ``limits``."""
        return (self.recovered and self.peak_torque <= limits.torque
                and self.peak_friction_ratio <= limits.friction)

    def margin(self, limits=MOTOR_LIMITS):
        """max(peak torque / torque limit, peak friction ratio / mu): <= 1 is inside."""
        return max(self.peak_torque / limits.torque, self.peak_friction_ratio / limits.friction)


def _peak_at(values, stride_index, phases):
    i = int(np.argmax(values))
    return int(stride_index[i]), phases[i]


def step_down_trial(controller, depth, *, at=0.2, strides=100, tol=1e-3, dense_dt=1e-3):
    """Runs ``controller`` (a :class:`~stridemap.studies.minitaur.VppDlqr`) from its fixed point
    for ``strides`` strides over a step down of ``depth`` (m, >= 0) at x = ``at`` (m), as
    :func:`stridemap.studies.minitaur.recovers` does, and evaluates the motor torques and friction
    ratio of every stride (:func:`stridemap.studies.minitaur.stride_diagnostics`, sampled every
    ``dense_dt`` s and at every event). A stride that fails (fall, double stance, phase
    order) ends the trial: it does not recover, ``failure`` holds the error's message and
    the peaks are NaN."""
    Ps = stepped_map(controller, depth, at)
    depth = float(depth)
    strides = check.count("strides", strides)
    tol = check.positive("tol", tol)
    dense_dt = check.nonnegative("dense_dt", dense_dt)
    try:
        d = stride_diagnostics(Ps, controller.z_star, strides, alphas=controller.alpha, dense_dt=dense_dt)
    except _core.StrideError as e:
        nan = math.nan
        return StepDownTrial(depth=depth, recovered=False, distance=math.inf, failure=str(e), peak_torque=nan,
                             peak_friction_ratio=nan, peak_speed=nan, torque_at=(-1, ""), friction_at=(-1, ""))
    # The stride of each sample: a stride starts where flight_1 begins.
    starts = np.array([p == "flight_1" and (i == 0 or d.phase[i - 1] != "flight_1") for i, p in enumerate(d.phase)])
    stride_index = np.cumsum(starts) - 1
    distance = float(np.linalg.norm(d.z[-1] - controller.z_star))
    return StepDownTrial(depth=depth, recovered=distance < tol, distance=distance, failure="",
                         peak_torque=d.peak_torque, peak_friction_ratio=d.peak_friction_ratio,
                         peak_speed=d.peak_speed, torque_at=_peak_at(np.max(np.abs(d.tau), axis=1), stride_index, d.phase),
                         friction_at=_peak_at(d.friction_ratio, stride_index, d.phase))


def _limits(limits):
    if not isinstance(limits, MotorLimits):
        raise TypeError(f"limits: expected a minitaur.MotorLimits, got {type(limits).__name__}")
    return limits


def _bisect(controller, upper, resolution, limits, trial_kwargs):
    """(lo, trial at lo, hi, trial at hi): lo the largest depth seen inside the limits, hi
    the smallest above it seen outside, hi - lo <= resolution (hi = None when ``upper``
    itself is inside)."""
    t0 = step_down_trial(controller, 0.0, **trial_kwargs)
    if not t0.within(limits):
        return 0.0, t0, 0.0, t0
    top = step_down_trial(controller, upper, **trial_kwargs)
    if top.within(limits):
        return upper, top, None, None
    lo, t_lo, hi, t_hi = 0.0, t0, upper, top
    while hi - lo > resolution:
        mid = 0.5 * (lo + hi)
        t = step_down_trial(controller, mid, **trial_kwargs)
        if t.within(limits):
            lo, t_lo = mid, t
        else:
            hi, t_hi = mid, t
    return lo, t_lo, hi, t_hi


def max_step_down_within_limits(controller, *, upper=0.1, resolution=1e-3, limits=MOTOR_LIMITS, **kwargs):
    """The largest step down (m) that ``controller`` recovers from with the peak motor
    torque and friction ratio inside ``limits`` (:meth:`StepDownTrial.within`), by
    bisection on the depth in [0, ``upper``] to ``resolution``. Like
    :func:`stridemap.studies.minitaur.max_step_down` it assumes that this is monotone in the
    depth and returns the largest depth seen inside the limits. ``kwargs`` (``at``,
    ``strides``, ``tol``, ``dense_dt``) go to :func:`step_down_trial`."""
    as_controller(controller)
    unknown = set(kwargs) - {"at", "strides", "tol", "dense_dt"}
    if unknown:
        raise TypeError(f"max_step_down_within_limits: unknown arguments {sorted(unknown)} "
                        "(known: at, strides, tol, dense_dt)")
    upper = check.positive("upper", upper)
    resolution = check.positive("resolution", resolution)
    return _bisect(controller, upper, resolution, _limits(limits), kwargs)[0]


#: The passive fixed point (4.1) as the thesis gives it (4 decimals): the start of the gait solve.
_Z_4_1 = np.array(thesis_tables()["passive_fixed_point_4_1"]["state"])


class StepDownDesign:
    """The alpha_3 VPP + DLQR loop as a function of a parameter vector x (see ``names``):

    - ``k`` (N/m) and ``l`` (m): the nominal stiffness of both legs (k_p = k_a, which
      the alpha_3 gaits need, docs/minitaur.md) and leg length of the symmetric
      :class:`~stridemap.studies.minitaur.VirtualPivot` (d_p = d_a = 0 and theta_td_p = 1.8294 at
      the gait, as in (4.1)); the gait is the fixed point solved from (4.1)'s;
    - ``log10_q_velocity``: scales the rate weights of Q (4.4) (0.01 each) by 10**x
      (only the ratio of Q to R shapes K, so the angle weights stay at 4);
    - ``log10_r_stiffness``, ``log10_r_pivot``, ``log10_r_length``, ``log10_r_angle``:
      scale the weights of R (4.4) on (k_p, k_a), (d_p, d_a), l_p, theta_td_p by 10**x.

    x = :data:`UNTUNED_X` is the thesis' controller: (4.1)'s gait with the weights (4.4).
    ``rtol`` is the map's relative and absolute tolerance.
    """

    names = ("k", "l", "log10_q_velocity", "log10_r_stiffness", "log10_r_pivot", "log10_r_length",
             "log10_r_angle")
    #: Bounds of each parameter for the tuner.
    bounds = ((1900.0, 2700.0), (0.19, 0.21), (-2.0, 2.0), (-2.0, 2.0), (-2.0, 2.0), (-2.0, 2.0), (-2.0, 2.0))

    def __init__(self, *, rtol=1e-12):
        self.rtol = check.positive("rtol", rtol)
        self.model = Minitaur()

    def validate(self, x):
        """x as a vector of the design's parameters; ValueError when it is not one."""
        x = check.vector("x", x, len(self.names))
        if not x[0] > 0:
            raise ValueError(f"x: the stiffness k = x[0] must be > 0, got {x[0]:g}")
        if not x[1] > 0:
            raise ValueError(f"x: the leg length l = x[1] must be > 0, got {x[1]:g}")
        return x

    def controller(self, x):
        """The :class:`~stridemap.studies.minitaur.VppDlqr` of x. Raises ConvergenceError when the
        gait cannot be solved for, StrideError when a stride fails."""
        x = self.validate(x)
        k, l = float(x[0]), float(x[1])
        P = ReturnMap(self.model, VirtualPivot(k, k, 0.0, 0.0, l, 1.8294), rtol=self.rtol, atol=self.rtol)
        fp = fixed_point(P, _Z_4_1, tol=1e-10)
        inputs = ALPHA_SETS["alpha_3"]
        Q = DLQR_Q_4_4.copy()
        Q[3:, 3:] *= 10.0 ** x[2]
        r = 10.0 ** np.array([x[3], x[3], x[4], x[4], x[5], x[6]])
        return VppDlqr(P, fp.z, inputs=inputs, Q=Q, R=DLQR_R_4_4(inputs) * r)

    def forward_speed(self, controller):
        """The gait's forward speed: the torso's xd at posterior liftoff (m/s)."""
        return float(controller.P.lift(controller.z_star)[0][3])


#: The thesis' controller in :class:`StepDownDesign`'s parameters: (4.1)'s gait
#: (k = 2300 N/m, l = 0.2 m) and the weights (4.4).
UNTUNED_X = (2300.0, 0.2, 0.0, 0.0, 0.0, 0.0, 0.0)


class StepDownObjective:
    """The objective for :func:`stridemap.tune` over a :class:`StepDownDesign`'s x
    (derivative-free only: it is a simulated scenario).

    - ``depth=None``: ``-delta``, delta the largest step down (m) recovered within
      ``limits``, by the bisection of :func:`max_step_down_within_limits` to
      ``resolution``. Between the last depth inside (margin m_lo <= 1) and the first
      outside, when that one recovers with a margin m_hi > 1 (only a limit is broken),
      delta is interpolated linearly to margin 1, which makes the objective continuous
      where a limit binds; otherwise delta is the last depth inside.
    - ``depth=d``: the margin :meth:`StepDownTrial.margin` of the step of d (m) when the
      loop recovers from it; ``penalty`` when it does not.

    A gait whose forward speed is more than ``speed_band`` (relative) away from (4.1)'s
    1.064 m/s, a gait that cannot be solved for or a failing stride is infeasible: 0
    (no step) or ``penalty``. ``kwargs`` (``at``, ``strides``, ``tol``, ``dense_dt``) go to
    :func:`step_down_trial` (default dense_dt=0: every integrator step and event; the peak
    torque lies at an event, the peak friction ratio is under-estimated by < 0.2%).
    """

    def __init__(self, design=None, *, depth=None, upper=0.1, resolution=5e-4, limits=MOTOR_LIMITS,
                 speed_band=0.1, penalty=10.0, **kwargs):
        if design is None:
            design = StepDownDesign()
        if not isinstance(design, StepDownDesign):
            raise TypeError(f"design: expected a minitaur_tuning.StepDownDesign, got {type(design).__name__}")
        self.design = design
        self.depth = None if depth is None else check.positive("depth", depth)
        self.upper = check.positive("upper", upper)
        self.resolution = check.positive("resolution", resolution)
        self.limits = _limits(limits)
        self.speed_band = check.positive("speed_band", speed_band)
        self.penalty = check.finite("penalty", penalty)
        unknown = set(kwargs) - {"at", "strides", "tol", "dense_dt"}
        if unknown:
            raise TypeError(f"StepDownObjective: unknown arguments {sorted(unknown)} "
                            "(known: at, strides, tol, dense_dt)")
        self.trial_kwargs = {"dense_dt": 0.0, **kwargs}
        self.speed = design.forward_speed(design.controller(UNTUNED_X))

    def _feasibleas_controller(self, x):
        try:
            C = self.design.controller(x)
        except (_core.StrideError, _core.ConvergenceError):
            return None
        if abs(self.design.forward_speed(C) / self.speed - 1.0) > self.speed_band:
            return None
        return C

    def __call__(self, x):
        infeasible = 0.0 if self.depth is None else self.penalty
        C = self._feasibleas_controller(self.design.validate(x))
        if C is None:
            return infeasible
        if self.depth is not None:
            t = step_down_trial(C, self.depth, **self.trial_kwargs)
            return t.margin(self.limits) if t.recovered else self.penalty
        lo, t_lo, hi, t_hi = _bisect(C, self.upper, self.resolution, self.limits, self.trial_kwargs)
        if hi is None:
            return -lo
        if lo > 0.0 and t_hi.recovered:
            m_lo, m_hi = t_lo.margin(self.limits), t_hi.margin(self.limits)
            if m_hi > 1.0 >= m_lo:
                lo += (hi - lo) * (1.0 - m_lo) / (m_hi - m_lo)
        return -lo


#: The tuned parameters of :class:`StepDownDesign` (k, l, log10_q_velocity,
#: log10_r_stiffness, log10_r_pivot, log10_r_length, log10_r_angle). Found by
#: ``sm.tune(StepDownObjective(), UNTUNED_X, StepDownDesign.bounds, ...)``: GN_CRS2_LM (with
#: the bisection then capped at 6 cm; a 200-evaluation run, stopped after 165 once it had
#: reached the cap at evaluation 129) at
#: (1970.23509, 0.20623, 1.35096, 1.29023, 2.0, 1.83309, -0.2931); LN_BOBYQA from there (100
#: evaluations, 290 s on 2 shared cores, code 5: the evaluation budget) with the cap at
#: 10 cm gave this x, objective -0.06456 (6.46 cm interpolated to margin 1). NLopt's CRS2
#: is not seeded: another run (CRS2 200 evaluations, 4.82 cm, then BOBYQA 100) ended at
#: 6.6 cm (to 1 mm) on a gait 8% faster than (4.1)'s; this x is a local optimum.
TUNED_X = (1961.5596468579115, 0.20654981593151192, 1.2508992296939576, 1.3468031467498411, 2.0,
           1.6767741653146853, -0.4286177264728786)

#: The largest step down (m) :data:`TUNED_X` recovers from within the limits, to 1 mm
#: (:func:`max_step_down_within_limits` with dense_dt = 5e-4 gives 0.06406): at 6.4 cm the
#: peak torque is 3.4975 N m (stride 3, posterior stance), at 6.5 cm 3.518 N m (stride 2).
TUNED_STEP_DOWN = 0.064


# --- robust tuning: a 5 % torque margin, over the step's position --------------------------------

#: The motor limits with a 5 % margin on the torque: 0.95 x 3.5 = 3.325 N m (mu = 0.9 kept).
MARGIN_LIMITS = MotorLimits(torque=0.95 * MOTOR_LIMITS.torque)

#: Where the step is (x, m) in the training scenarios of :func:`robust_step_down_objective`
#: (a stride covers about 0.43 m: the step meets the gait at different phases) ...
TRAINING_STEP_AT = (0.1, 0.2, 0.3, 0.4)
#: ... and in its held-out scenarios.
HELD_OUT_STEP_AT = (0.05, 0.15, 0.25, 0.35, 0.45)


def robust_step_down_objective(design=None, *, limits=MARGIN_LIMITS, training=TRAINING_STEP_AT,
                               held_out=HELD_OUT_STEP_AT, **kwargs):
    """``x -> -(the smallest over the step positions of the largest step down recovered
    within limits)``: a :class:`stridemap.tuning.Scenarios` of :class:`StepDownObjective`
    (one per position ``at`` in m; ``kwargs`` go to each) over ``training``, worst case,
    with the positions ``held_out`` reported apart."""
    design = StepDownDesign() if design is None else design
    training = tuple(check.vector("training", training))
    held_out = tuple(check.vector("held_out", held_out))
    objectives = {at: StepDownObjective(design, limits=_limits(limits), at=at, **kwargs)
                  for at in training + held_out}
    return Scenarios(lambda x, at: objectives[at](x), list(training), held_out=list(held_out))


#: The robust tuned parameters of :class:`StepDownDesign`: ``sm.tune(robust_step_down_objective(),
#: TUNED_X, StepDownDesign.bounds)`` (LN_BOBYQA, code 4 after 86 evaluations, 440 s on 2
#: shared cores): the largest step down within :data:`MARGIN_LIMITS` is 5.31 cm at every
#: training position and 5.31-5.34 cm at the held-out ones (bisection to 0.5 mm).
ROBUST_X = (1963.4419094091907, 0.20652886304224094, 1.7951865004187053, 1.3135880405273723, 1.914699192963686,
            1.7243540313588104, -0.48069065736865246)

#: The largest step down (m) :data:`ROBUST_X` recovers from within :data:`MARGIN_LIMITS` at the
#: step position of Table 4.1 (x = 0.2 m), to 1 mm: at 5.3 cm the peak torque is 3.207 N m
#: (8 % under 3.5 N m); 1 mm deeper the loop ends in double stance (the torque does not bind).
ROBUST_STEP_DOWN = 0.053
