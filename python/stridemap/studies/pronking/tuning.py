"""Tuning the pronk's leg-positioning pitch feedback (seed 000) with :func:`stridemap.tune`.

The policy :class:`~stridemap.policies.PronkPitchControl` commands

    gamma_dif = seed_law_gain * (18) + pitch_gain * theta_td + pitch_rate_gain * thetad_td,

limited to ``|gamma_dif| <= 10 deg``, with the touchdown pitch state (theta_td, thetad_td)
predicted at liftoff from the conserved angular momentum (the seed's own prediction). The
touchdown angles stay the only pitch input: no hip torque acts on the pitch.

The objective (:class:`StaircasePitch`) simulates the seed's speed staircase, stride by stride
on the exact apex map, for every scenario of :func:`tuning_scenarios` (k = 14 kN/m, k = 7 kN/m,
and k = 7 kN/m with the controller's 10 % overestimates of Fig 7; each with the example's
staircase and with its quick one, whose steps come twice as often), and returns the worst
peak |apex pitch| in degrees. A scenario that falls is infeasible: it scores ``fall_penalty_deg``
plus the strides it did not run (finite, so NLopt goes on, and ordered so that a run that
lasts longer scores better). The objective is a max of peaks, not smooth: tune it with a
derivative-free algorithm.

Robust tuning (:func:`robust_objective`, :func:`tune_robust`): the same staircase over a
scenario set, starts x plant errors (the initial pitch, and the plant's stiffness 0.9, 1 or
1.1 times what the controller believes), for all three cases, with a held-out set (the
initial pitches every 0.1 deg in [-1, 1] deg x the three stiffness factors, 189 staircases)
that the tuner never sees, and the dense pitch between the apexes in the reports. Its
parameters may include the policy's speed and energy gains and the outer speed loop's gain
(:data:`ROBUST_NAMES`); a steady speed error above a bound can be penalised.
"""
import numpy as np

from ..._util import validate as check
from . import scenarios as ps
from ...policies.pronking import PronkPitchControl
from ...models.pronking import Pronking
from ...control.tuning import Scenarios, tune

__all__ = ["GAINS", "TUNED_X", "TUNED_GAINS", "tuning_scenarios", "StaircasePitch", "steady_spectral_radius",
           "tune_pitch_feedback", "start_state", "CASES", "HELD_OUT_PITCH_DEG", "HELD_OUT_STIFFNESS_FACTORS",
           "TRAINING_PITCH_DEG", "TRAINING_STIFFNESS_FACTORS", "scenario_set", "ROBUST_NAMES", "ROBUST_DEFAULTS",
           "robust_parameters", "run_robust_scenario", "scenario_peak", "robust_objective", "ROBUST_BOUNDS",
           "ROBUST_STEP", "ROBUST_START", "ROBUST_X", "TRADEOFF", "tune_robust"]

#: The tuned parameters, in the order of x.
GAINS = ("seed_law_gain", "pitch_gain", "pitch_rate_gain")

#: The tuned gains (seed_law_gain, pitch_gain, pitch_rate_gain): tune_pitch_feedback() with
#: its defaults. Stage 1: 48 grid points, best (0.5, 0, 0.03) at 2.21 deg, then LN_BOBYQA,
#: code 1 after 73 evaluations, 1.398 deg. Stage 2: LN_BOBYQA, code 1 after 70 evaluations,
#: 2.259 deg worst over the six staircases from initial pitches of -0.5, 0 and 0.5 deg (2.2595 deg
#: with event states from full-order steps; a re-run now ends elsewhere: docs/pronking.md). At
#: these gains the nominal runs (initial pitch 0) peak at 1.74 deg on the seed's staircase.
#: tests/python/test_pronk_tuning.py re-runs a quick version of stage 1.
TUNED_X = (0.4994578405760039, 0.20192049729307396, 0.019910952983102165)
TUNED_GAINS = dict(zip(GAINS, TUNED_X))

#: The controller's 10 % overestimates of Fig 7 (for the k = 7 kN/m plant).
MODEL_ERROR_K7 = {"body_mass": 13.0 * 1.1, "stiffness": 7000.0 * 1.1, "damping": 20.0 * 1.1}


def tuning_scenarios(steps="both"):
    """``{name: (model, speeds, run_scenario kwargs)}``: the 0.35 -> 1.3 m/s staircase at
    k = 14 kN/m, at k = 7 kN/m and at k = 7 kN/m with the 10 % model error. ``steps``:
    ``"seed"``, the staircase of Fig 4 as the example runs it (12 strides at each end, a step
    every 8 strides, 64 strides); ``"fast"``, the example's quick staircase (6 strides at each
    end, a step every 4 strides, 32 strides; names end in ``_fast_steps``); ``"both"``."""
    check.choice("steps", steps, ("seed", "fast", "both"))
    profiles = {"seed": ("", 12, 40), "fast": ("_fast_steps", 6, 20)}
    chosen = ("seed", "fast") if steps == "both" else (steps,)
    k14 = Pronking(stiffness=14000.0)
    k7 = Pronking(stiffness=7000.0)
    out = {}
    for key in chosen:
        suffix, hold, ramp = profiles[key]
        speeds = ps.speed_profile(0.35, 1.3, hold=hold, ramp_strides=ramp, steps=5)
        out["k14_full_range" + suffix] = (k14, speeds, {})
        out["k7_full_range" + suffix] = (k7, speeds, {})
        out["k7_full_range_10pct_model_error" + suffix] = (k7, speeds, {"controller_model": dict(MODEL_ERROR_K7)})
    return out


class StaircasePitch:
    """``x = (seed_law_gain, pitch_gain, pitch_rate_gain) -> worst peak |apex pitch|`` (deg)
    over the scenarios (see the module). ``last`` holds the summaries of the last call."""

    def __init__(self, scenarios=None, *, initial_pitch_deg=(0.0,), fall_penalty_deg=90.0,
                 speed_integral_gain=0.3):
        self.scenarios = tuning_scenarios() if scenarios is None else dict(scenarios)
        if not self.scenarios:
            raise ValueError("scenarios: expected at least one")
        self.initial_pitch_deg = tuple(check.vector("initial_pitch_deg", initial_pitch_deg))
        if not self.initial_pitch_deg:
            raise ValueError("initial_pitch_deg: expected at least one initial pitch")
        self.fall_penalty_deg = check.positive("fall_penalty_deg", fall_penalty_deg)
        self.speed_integral_gain = check.finite("speed_integral_gain", speed_integral_gain)
        self.last = {}

    def gains(self, x):
        x = check.vector("x", x, len(GAINS))
        return dict(zip(GAINS, (float(v) for v in x)))

    def run(self, x):
        """``{(name, initial pitch in deg): ScenarioResult}`` at the gains x."""
        g = self.gains(x)
        out = {}
        for name, (model, speeds, kw) in self.scenarios.items():
            for th0 in self.initial_pitch_deg:
                z0 = start_state(model, speeds[0], np.radians(th0))
                out[name, th0] = ps.run_scenario(model, speeds, z0, speed_integral_gain=self.speed_integral_gain,
                                                 **kw, **g)
        return out

    def __call__(self, x):
        worst = 0.0
        self.last = {}
        for key, r in self.run(x).items():
            s = r.summary()
            self.last[key] = s
            if r.fell:
                v = self.fall_penalty_deg + (len(self.scenarios[key[0]][1]) - r.strides)
            else:
                v = s["max_abs_apex_pitch_deg"]
            worst = max(worst, v)
        return float(worst)


def start_state(model, speed, pitch=0.0):
    """The apex state a scenario starts from (as :func:`~stridemap.studies.pronking.scenarios.run_scenario`
    by default, with the initial pitch ``pitch`` in rad): apex 0.29 m, the command's speed, both
    legs at the neutral angle of (27)."""
    q = dict(zip(model.parameter_names, model.parameter_values))
    gam = float(np.arcsin(min(0.9, speed * np.pi * np.sqrt(q["body_mass"] / (2 * q["stiffness"]))
                              / (2 * q["leg_length"]))))
    return [0.29, float(pitch), float(speed), 0.0, gam, gam]


def steady_spectral_radius(model, speed, x, *, controller_model=None, z0=None, strides=120):
    """Spectral radius of the exact ``DP`` of the controlled apex map at the steady pronk for
    the constant command ``speed`` and the gains x (the steady state found by iterating the
    map, as :func:`~stridemap.studies.pronking.scenarios.steady_gait`). Returns (radius, z)."""
    g = dict(zip(GAINS, (float(v) for v in check.vector("x", x, len(GAINS)))))
    pol = PronkPitchControl(speed, 0.29, controller_model=controller_model, **g)
    if z0 is None:
        z0 = start_state(model, speed)
    z, eig, _ = ps.steady_gait(model, pol, z0, strides=strides)
    return float(np.max(np.abs(eig))), z


#: The coarse grid that starts the search: from the seed's gains (1, 0, 0) every scenario
#: falls, so a local method has no slope to follow (the objective is the fall penalty).
GRID = ((0.0, 0.5, 1.0), (-1.0, 0.0, 0.5, 1.0), (-0.03, 0.0, 0.03, 0.1))

#: The box of the search.
BOUNDS = ((0.0, 1.5), (-2.0, 2.0), (-0.15, 0.15))


def tune_pitch_feedback(*, max_evaluations=300, grid=GRID, bounds=BOUNDS, robust=True):
    """Tunes (seed_law_gain, pitch_gain, pitch_rate_gain) in two stages with
    :func:`stridemap.tune` (LN_BOBYQA, initial step (0.1, 0.2, 0.01), within ``bounds``):

    1. the best point of the coarse ``grid``, then BOBYQA, on the seed's staircase
       (``StaircasePitch(tuning_scenarios("seed"))``);
    2. if ``robust``, BOBYQA from there on both staircases, each started at the initial
       pitches -0.5, 0 and +0.5 deg (``StaircasePitch(initial_pitch_deg=(-0.5, 0, 0.5))``).
       Stage 1 fits the one staircase: its gains fail the quicker one, and tuned on both
       from the level start only, the gains sit on a fragile (chaotic) model-error
       trajectory (see docs/pronking.md). Stage 2 trades a little of the nominal peak for
       gains whose runs do not depend on rounding.

    Returns ``(results, grid_best_x, grid_best_value, grid_evaluations)`` with ``results``
    the TuneResult of each stage."""
    nominal = StaircasePitch(tuning_scenarios("seed"))
    pts = np.array(np.meshgrid(*grid, indexing="ij")).reshape(len(grid), -1).T
    vals = np.array([nominal(p) for p in pts])
    i = int(np.argmin(vals))
    step = [0.1, 0.2, 0.01]
    results = [tune(nominal, pts[i], bounds, max_evaluations=max_evaluations, initial_step=step)]
    if robust:
        wide = StaircasePitch(initial_pitch_deg=(-0.5, 0.0, 0.5))
        results.append(tune(wide, results[0].x, bounds, max_evaluations=max_evaluations, initial_step=step))
    return results, pts[i], float(vals[i]), len(pts)


# --- robust tuning: starts x plant errors, a held-out set ------------------------------------

#: The three cases of the seed's claim: (nominal plant stiffness in N/m, what the controller
#: believes: None for the nominal plant, or parameter overrides).
CASES = {"k14": (14000.0, None), "k7": (7000.0, None), "k7_model_error": (7000.0, MODEL_ERROR_K7)}

#: The held-out set's initial pitches (deg): every 0.1 deg in [-1, 1].
HELD_OUT_PITCH_DEG = tuple(round(0.1 * i, 1) for i in range(-10, 11))

#: The held-out set's plant stiffness errors: the plant's stiffness is the nominal one times
#: these factors, while the controller keeps its belief (the nominal plant, or the 10 %
#: overestimates of Fig 7).
HELD_OUT_STIFFNESS_FACTORS = (0.9, 1.0, 1.1)

#: The training set of the robust tuning (:func:`robust_objective`): initial pitches (deg)
#: midway between those of the held-out grid (every 0.1 deg from -1.05 to 1.05), and the
#: held-out set's stiffness factors (the model errors the controller must take; the starts
#: are what is held out).
TRAINING_PITCH_DEG = tuple(round(-1.05 + 0.1 * i, 2) for i in range(22))
TRAINING_STIFFNESS_FACTORS = (0.9, 1.0, 1.1)


def scenario_set(cases=tuple(CASES), pitches_deg=HELD_OUT_PITCH_DEG, stiffness_factors=HELD_OUT_STIFFNESS_FACTORS):
    """The scenarios ``(case, initial pitch in deg, stiffness factor)`` of the product."""
    cases = tuple(cases)
    for c in cases:
        check.choice("cases", c, tuple(CASES))
    pitches = check.vector("pitches_deg", pitches_deg)
    factors = check.vector("stiffness_factors", stiffness_factors)
    if not np.all(factors > 0):
        raise ValueError(f"stiffness_factors: every factor must be > 0, got {factors.tolist()}")
    return [(c, float(p), float(f)) for c in cases for p in pitches for f in factors]


#: The parameters the robust tuning may set: the pitch law's three gains, the policy's speed
#: and energy gains (its law for gamma_sum and the stance torque) and the scenario driver's
#: outer speed loop gain.
ROBUST_NAMES = GAINS + ("speed_gain", "energy_gain", "speed_integral_gain")

#: The defaults of the names beyond GAINS (PronkPitchControl's, and the driver's 0.3).
ROBUST_DEFAULTS = {"speed_gain": 0.15, "energy_gain": 0.5, "speed_integral_gain": 0.3}


def robust_parameters(x, names=GAINS):
    """``{name: value}`` for the parameter vector x over ``names`` (a subset of
    :data:`ROBUST_NAMES`), the other names at their defaults."""
    if isinstance(names, str):
        names = (names,)
    names = tuple(names)
    for n in names:
        check.choice("names", n, ROBUST_NAMES)
    x = check.vector("x", x, len(names))
    out = dict(ROBUST_DEFAULTS)
    out.update(zip(GAINS, (1.0, 0.0, 0.0)))
    out.update(zip(names, (float(v) for v in x)))
    return out


def run_robust_scenario(x, scenario, *, names=GAINS, speeds=None, dense_dt=None):
    """Runs one scenario ``(case, initial pitch in deg, stiffness factor)`` at the parameters
    x (over ``names``, see :func:`robust_parameters`): the plant of ``CASES[case]`` with its
    stiffness times the factor, the controller's belief unchanged, from :func:`start_state`
    tilted by the initial pitch, over ``speeds`` (default: the seed's staircase). Returns the
    :class:`~stridemap.studies.pronking.scenarios.ScenarioResult`."""
    case, pitch_deg, factor = scenario
    check.choice("case", case, tuple(CASES))
    factor = check.positive("stiffness factor", factor)
    k, belief = CASES[case]
    plant = Pronking(stiffness=k * factor)
    nominal = {"stiffness": k} if belief is None else dict(belief)
    if speeds is None:
        speeds = ps.speed_profile(0.35, 1.3, hold=12, ramp_strides=40, steps=5)
    g = robust_parameters(x, names)
    z0 = start_state(plant, speeds[0], np.radians(check.finite("initial pitch", pitch_deg)))
    return ps.run_scenario(plant, speeds, z0, controller_model=nominal, dense_dt=dense_dt, **g)


#: The penalty per m/s of steady speed error (:meth:`ScenarioResult.summary`) above the bound
#: of :func:`scenario_peak`, deg: 0.01 m/s over the bound costs 1 deg of pitch (an exact
#: penalty: a point that tracks within the bound is scored by its pitch alone). The seed's law
#: misses the staircase by 0.22-0.43 m/s, the nominal tuned law by 0.035-0.05 m/s.
SPEED_ERROR_WEIGHT = 100.0


def scenario_peak(x, scenario, *, names=GAINS, dense_dt=None, fall_penalty_deg=90.0, speeds=None,
                  speed_error_bound=None, speed_error_weight=SPEED_ERROR_WEIGHT):
    """``(value, details)`` of one robust scenario for :class:`stridemap.tuning.Scenarios`:
    the peak |apex pitch| in deg, plus ``speed_error_weight`` times the steady speed error
    above ``speed_error_bound`` (m/s; None: no penalty), or for a fall ``fall_penalty_deg``
    plus the strides not run (finite and ordered, as :class:`StaircasePitch`). ``details``:
    the apex peak, the dense peak (with ``dense_dt``), the steady speed error, strides, fell
    and the failure."""
    if speeds is None:
        speeds = ps.speed_profile(0.35, 1.3, hold=12, ramp_strides=40, steps=5)
    bound = np.inf if speed_error_bound is None else check.positive("speed_error_bound", speed_error_bound)
    weight = check.nonnegative("speed_error_weight", speed_error_weight)
    r = run_robust_scenario(x, scenario, names=names, speeds=speeds, dense_dt=dense_dt)
    s = r.summary()
    err = s["max_steady_speed_error_m_s"]
    if r.fell:
        value = fall_penalty_deg + (len(speeds) - r.strides)
    else:
        value = s["max_abs_apex_pitch_deg"] + (weight * (err - bound) if err > bound else 0.0)
    details = dict(apex_peak_deg=s["max_abs_apex_pitch_deg"], strides=r.strides, fell=r.fell, failure=r.failure,
                   max_abs_gamma_dif_deg=s["max_abs_gamma_dif_deg"], steady_speed_error_m_s=err)
    if dense_dt is not None:
        details["dense_peak_deg"] = s["max_abs_dense_pitch_deg"]
    return value, details


def robust_objective(*, names=GAINS, training=None, held_out=None, aggregate="max", q=0.9, dense_dt=None,
                     speed_error_bound=None, threads=1):
    """The robust pronk objective, a :class:`stridemap.tuning.Scenarios`: the worst
    (``aggregate="max"``) value of :func:`scenario_peak` (the peak |apex pitch| in deg, a
    fall 90 deg plus the strides not run, a steady speed error above ``speed_error_bound``
    penalised) over the ``training`` scenarios (default: the three cases x
    :data:`TRAINING_PITCH_DEG` x :data:`TRAINING_STIFFNESS_FACTORS`, 198 staircases), with
    the held-out set of the claim (default: the three cases x :data:`HELD_OUT_PITCH_DEG` x
    :data:`HELD_OUT_STIFFNESS_FACTORS`, 189 staircases) reported apart. With ``dense_dt``
    every stride is also sampled densely and the reports hold the dense peak pitch."""
    if training is None:
        training = scenario_set(pitches_deg=TRAINING_PITCH_DEG, stiffness_factors=TRAINING_STIFFNESS_FACTORS)
    if held_out is None:
        held_out = scenario_set()
    dense_dt = check.optional(check.positive, "dense_dt", dense_dt)
    robust_parameters([ROBUST_DEFAULTS.get(n, 0.0) for n in ((names,) if isinstance(names, str) else names)],
                      names)   # checks the names
    if speed_error_bound is not None:
        check.positive("speed_error_bound", speed_error_bound)
    return Scenarios(lambda x, s: scenario_peak(x, s, names=names, dense_dt=dense_dt,
                                                speed_error_bound=speed_error_bound),
                     training, held_out, aggregate=aggregate, q=q, threads=threads)


#: The box of the robust tuning over :data:`ROBUST_NAMES`.
ROBUST_BOUNDS = ((0.0, 1.5), (-2.0, 2.0), (-0.15, 0.15), (0.0, 0.5), (0.05, 1.5), (0.0, 1.0))

#: BOBYQA's initial step over :data:`ROBUST_NAMES`.
ROBUST_STEP = (0.05, 0.1, 0.01, 0.02, 0.05, 0.05)

#: Where :func:`tune_robust` starts (over :data:`ROBUST_NAMES`): the end of preliminary
#: searches on a coarser training set (the three cases x 7 initial pitches from -1.05 to
#: 1.05 deg x the three stiffness factors, 63 staircases): a random search about TUNED_X
#: on the 14 hardest of them (k = 7 kN/m x 0.9), then BOBYQA on the mean and on the worst
#: case. Its worst held-out peak was 1.875 deg, none falling.
ROBUST_START = (0.3042051691091205, 0.31227015237309946, 0.03680613574290924, 0.08949037982414272,
                0.332371589915718, 0.00024939028175755245)

#: The robust gains over :data:`ROBUST_NAMES` (seed_law_gain, pitch_gain, pitch_rate_gain,
#: speed_gain, energy_gain, speed_integral_gain): ``tune_robust()`` (BOBYQA on the 198
#: training staircases, worst case, no speed penalty; code 5 after 100 evaluations): the
#: worst training peak is 1.844 deg, and so is the worst held-out one, none falling. The outer
#: speed loop is nearly off (0.0027) and the speed gain 0.088: the pronk keeps its pitch by
#: lagging the staircase (a steady speed error up to 0.42 m/s).
ROBUST_X = (0.30524880535316123, 0.3022262816400018, 0.03609153469230409, 0.08789759403815407,
            0.33728399619952615, 0.002743817131338567)


#: The trade-off between pitch and speed tracking (docs/tuning.md): ``(speed_error_bound, x)``
#: over :data:`ROBUST_NAMES`, each ``tune_robust(x_previous, speed_error_bound=bound)`` (100
#: evaluations; the first, without a bound, is ROBUST_X). Worst held-out steady speed error /
#: apex pitch: 0.425 m/s / 1.844 deg, 0.270 / 2.890, 0.236 / 3.973, and for the bound 0.1 the
#: search stays at the 0.2 point (code 1): no point tracking better was found from there.
TRADEOFF = ((None, ROBUST_X),
            (0.3, (0.35410372212435914, 0.3015771298877687, 0.03592976906461779, 0.08803157458648407,
                   0.33616007553790545, 0.04523831243708247)),
            (0.2, (0.3539537962299375, 0.3010356381961584, 0.03599762561798346, 0.1079354750852681,
                   0.3357714472328452, 0.05034159767810387)),
            (0.1, (0.3539535343686738, 0.30103530120835686, 0.03599764297739566, 0.1079353416179941,
                   0.3357715018154653, 0.05034197769904042)))


def tune_robust(x0=ROBUST_START, *, speed_error_bound=None, max_evaluations=100, objective=None):
    """BOBYQA on :func:`robust_objective` over :data:`ROBUST_NAMES` (within
    :data:`ROBUST_BOUNDS`, initial step :data:`ROBUST_STEP`) from ``x0``; the TuneResult
    holds the training and held-out reports. ``speed_error_bound`` (m/s) penalises a steady
    speed error above it (the trade-off of docs/tuning.md)."""
    if objective is None:
        objective = robust_objective(names=ROBUST_NAMES, speed_error_bound=speed_error_bound)
    return tune(objective, x0, ROBUST_BOUNDS, max_evaluations=max_evaluations, initial_step=ROBUST_STEP)
