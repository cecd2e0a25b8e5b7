"""The Minitaur's VPP + DLQR loop tuned for the largest step down within the motor limits
(seed 002, Table 4.1 with 3.5 N m and mu = 0.9; stridemap.studies.minitaur.tuning): the tuned
controller's claim checked by simulation, against the untuned (thesis') controller, a
short tune that reproduces it, and the errors of the new API."""
import os

import numpy as np
import pytest

import stridemap as sm
from stridemap.studies.minitaur import tuning as mt
from stridemap.studies.minitaur import MOTOR_LIMITS, MotorLimits


@pytest.fixture(scope="module")
def design():
    return mt.StepDownDesign()


@pytest.fixture(scope="module")
def tuned(design):
    return design.controller(mt.TUNED_X)


@pytest.fixture(scope="module")
def untuned(design):
    return design.controller(mt.UNTUNED_X)


def test_untuned_design_is_the_thesis_controller(untuned):
    # UNTUNED_X is (4.1)'s alpha_3 gait with the weights (4.4): rho = 0.837 (docs/minitaur.md).
    assert round(untuned.spectral_radius, 3) == 0.837
    np.testing.assert_allclose(untuned.Q, sm.studies.minitaur.DLQR_Q_4_4)
    np.testing.assert_allclose(untuned.R, sm.studies.minitaur.DLQR_R_4_4(sm.studies.minitaur.ALPHA_SETS["alpha_3"]))


def test_tuned_controller_recovers_the_claimed_step_within_the_limits(design, tuned):
    # The claim: the tuned loop recovers from a step down of TUNED_STEP_DOWN (Table 4.1's
    # criterion: no failure, |z - z*| < 1e-3 after 100 strides) with the peak motor torque
    # <= 3.5 N m and the friction ratio <= 0.9, sampled every 0.5 ms and at every event
    # (finer than the tuner's integrator steps).
    t = mt.step_down_trial(tuned, mt.TUNED_STEP_DOWN, dense_dt=5e-4)
    assert t.recovered and t.within(), t
    assert t.peak_torque <= MOTOR_LIMITS.torque and t.peak_friction_ratio <= MOTOR_LIMITS.friction
    # ... which is more than Table 4.1's 4.1 cm, on a gait within 10% of (4.1)'s speed.
    assert mt.TUNED_STEP_DOWN > 0.041
    assert abs(design.forward_speed(tuned) / 1.0643 - 1.0) < 0.1
    # 1 mm deeper a limit breaks or the loop does not return: the claim is the largest
    # step to the bisection's resolution.
    assert not mt.step_down_trial(tuned, mt.TUNED_STEP_DOWN + 1e-3, dense_dt=5e-4).within()


def test_tuned_beats_the_untuned_controller(untuned, tuned):
    # The thesis' controller recovers from 4.1 cm, but with 4.91 N m (docs/minitaur.md);
    # within the limits it recovers only up to 2.2 cm: the tuned loop adds >= 4 cm.
    t41 = mt.step_down_trial(untuned, 0.041)
    assert t41.recovered and t41.peak_torque > 4.8 and not t41.within()
    d_untuned = mt.max_step_down_within_limits(untuned)
    assert round(100 * d_untuned, 1) == 2.2
    assert mt.TUNED_STEP_DOWN - d_untuned >= 0.04
    # At 4.1 cm the tuned loop's margin (largest of torque / 3.5 N m and friction / 0.9) is
    # below 1, the untuned loop's 4.91 / 3.5 = 1.40.
    assert mt.step_down_trial(tuned, 0.041).margin() < 1.0 < 1.35 < t41.margin()


def test_short_tune_reproduces_the_tuned_result(design):
    # From a start near TUNED_X (each log-weight 0.1 away, k 20 N/m, l 0.5 mm), 12
    # evaluations of BOBYQA find a loop recovering >= 5.5 cm within the limits (measured
    # 6.01 cm; the start itself 5.45 cm).
    f = mt.StepDownObjective(design)
    x0 = np.array(mt.TUNED_X) + [-20.0, -5e-4, -0.1, 0.1, -0.1, 0.1, -0.1]
    r = sm.tune(f, x0, design.bounds, max_evaluations=12)
    assert r.evaluations == 12 and r.code == 5
    assert -r.fun >= 0.055, r.fun
    assert r.history[0] == pytest.approx(f(x0))


def test_margin_objective_at_a_fixed_depth(design):
    f = mt.StepDownObjective(design, depth=0.041)
    assert f(mt.TUNED_X) < 1.0 < f(mt.UNTUNED_X)
    # a gait too far from (4.1)'s speed is infeasible: the penalty
    assert f([2300.0, 0.21, 0, 0, 0, 0, 0]) == 10.0


def test_bad_arguments_name_the_parameter(design, untuned):
    C = untuned
    with pytest.raises(ValueError, match="depth"):
        mt.step_down_trial(C, -0.01)
    with pytest.raises(ValueError, match="strides"):
        mt.step_down_trial(C, 0.01, strides=0)
    with pytest.raises(ValueError, match="dense_dt"):
        mt.step_down_trial(C, 0.01, dense_dt=-1.0)
    with pytest.raises(TypeError, match="controller"):
        mt.step_down_trial(C.P, 0.01)
    with pytest.raises(ValueError, match="resolution"):
        mt.max_step_down_within_limits(C, resolution=0.0)
    with pytest.raises(ValueError, match="upper"):
        mt.max_step_down_within_limits(C, upper=-0.01)
    with pytest.raises(TypeError, match="limits"):
        mt.max_step_down_within_limits(C, limits=3.5)
    with pytest.raises(TypeError, match="unknown"):
        mt.max_step_down_within_limits(C, strdies=10)
    with pytest.raises(ValueError, match="x"):
        design.controller([2300.0, 0.2])
    with pytest.raises(ValueError, match="stiffness"):
        design.controller([-1.0, 0.2, 0, 0, 0, 0, 0])
    with pytest.raises(ValueError, match="leg length"):
        design.controller([2300.0, 0.0, 0, 0, 0, 0, 0])
    with pytest.raises(ValueError, match="rtol"):
        mt.StepDownDesign(rtol=0.0)
    with pytest.raises(ValueError, match="depth"):
        mt.StepDownObjective(design, depth=0.0)
    with pytest.raises(ValueError, match="speed_band"):
        mt.StepDownObjective(design, speed_band=-0.1)
    with pytest.raises(ValueError, match="resolution"):
        mt.StepDownObjective(design, resolution=0.0)
    with pytest.raises(TypeError, match="design"):
        mt.StepDownObjective(design="alpha_3")
    with pytest.raises(TypeError, match="limits"):
        mt.StepDownObjective(design, limits=MotorLimits)
    with pytest.raises(TypeError, match="unknown"):
        mt.StepDownObjective(design, stride=10)


# --- the numbers of docs/minitaur.md's tuning table and of docs/tuning.md, each with its reason ---
#
# The trials are deterministic simulations at rtol 1e-12 (StepDownDesign), sampled every 0.5 ms
# and at every event; a number printed to d decimals is asserted to half a unit of its last
# decimal (the rounding), depths to the bisection's or the table's 1 mm.

QUICK = os.environ.get("STRIDEMAP_QUICK") == "1"
long = pytest.mark.skipif(QUICK, reason="long (10-100 s): runs without STRIDEMAP_QUICK=1")


@pytest.fixture(scope="module")
def robust(design):
    return design.controller(mt.ROBUST_X)


@pytest.mark.parametrize("which, depth, torque, friction, margin", [
    ("untuned", 0.041, 4.910, 0.519, 1.40), ("tuned", 0.041, 3.116, 0.462, 0.89),
    ("untuned", 0.022, 3.489, 0.347, None), ("tuned", 0.064, 3.4975, 0.686, None),
    ("untuned", 0.023, 3.553, None, None), ("tuned", 0.065, 3.518, None, None),
    ("robust", 0.053, 3.201, 0.691, None), ("robust", 0.041, 2.912, None, None)])
def test_table_peaks(request, which, depth, torque, friction, margin):
    # docs/minitaur.md, "Tuning for the step down": peak torque (N m), friction ratio and
    # margin at the given step, as printed (tolerance: half a unit of the last decimal).
    C = request.getfixturevalue(which)
    t = mt.step_down_trial(C, depth, dense_dt=5e-4)
    assert t.recovered
    digits = len(f"{torque}".split(".")[1])
    assert t.peak_torque == pytest.approx(torque, abs=0.5 * 10.0 ** -digits)
    if friction is not None:
        assert t.peak_friction_ratio == pytest.approx(friction, abs=5e-4)
    if margin is not None:
        assert t.margin() == pytest.approx(margin, abs=5e-3)


def test_table_radii_and_speeds(design, untuned, tuned, robust):
    # rho 0.837 / 0.931 / 0.923 and the gait speeds 1.064 / 1.125 / 1.124 m/s (k = 1962 N/m,
    # l = 0.2065 m for the tuned gait): three decimals (5e-4).
    assert untuned.spectral_radius == pytest.approx(0.837, abs=5e-4)
    assert tuned.spectral_radius == pytest.approx(0.931, abs=5e-4)
    assert robust.spectral_radius == pytest.approx(0.923, abs=5e-4)
    assert design.forward_speed(untuned) == pytest.approx(1.064, abs=5e-4)
    assert design.forward_speed(tuned) == pytest.approx(1.125, abs=5e-4)
    assert design.forward_speed(robust) == pytest.approx(1.124, abs=5e-4)
    assert round(mt.TUNED_X[0]) == 1962 and round(mt.TUNED_X[1], 4) == 0.2065
    # ROBUST_X: k = 1963 N/m, l = 0.2065 m, the rate weights of Q 62 x those of (4.4)
    assert round(mt.ROBUST_X[0]) == 1963 and round(mt.ROBUST_X[1], 4) == 0.2065
    assert round(10.0 ** mt.ROBUST_X[2]) == 62


def test_largest_steps_without_limits(untuned, tuned, robust):
    # Without the limits: untuned 4.2 cm (double stance at 4.3 cm), tuned 6.95 cm (double
    # stance at 7.05 cm), robust 5.3 cm (double stance at 5.4 cm): the step just below
    # recovers and the one above ends in double stance.
    for C, ok, bad in ((untuned, 0.042, 0.043), (tuned, 0.0695, 0.0705), (robust, 0.053, 0.054)):
        assert mt.step_down_trial(C, ok).recovered
        t = mt.step_down_trial(C, bad)
        assert not t.recovered and "double_stance" in t.failure, t.failure


@long
def test_the_peak_torque_is_an_event_sample(tuned):
    # docs/minitaur.md: the peak torque at 6.4 cm is the same at the integrator steps and at
    # 0.5 ms and 0.1 ms sampling (it lies at an event, a sample in every mode): bitwise.
    peaks = {dt: mt.step_down_trial(tuned, mt.TUNED_STEP_DOWN, dense_dt=dt).peak_torque for dt in (0.0, 5e-4, 1e-4)}
    assert peaks[0.0] == peaks[5e-4] == peaks[1e-4], peaks


def test_five_percent_torque_margin(untuned, tuned, robust):
    # docs/tuning.md, demonstration 3 with a 5 % margin on the torque (3.325 N m): the largest
    # step recovered within MARGIN_LIMITS at x = 0.2 m, to 1 mm (the bisection of
    # max_step_down_within_limits lands on 1.875, 4.92 and 5.31 cm): untuned 1.9 cm, tuned
    # (TUNED_X) 4.9 cm, robust (ROBUST_X) 5.3 cm; 1 mm more breaks the margin (torque) or the
    # recovery (double stance, robust). TUNED_X's 6.4 cm needs 3.4975 N m, 0.07 % under the
    # limit; ROBUST_X's 5.3 cm needs 3.201 N m, 8.5 % under it.
    assert mt.MARGIN_LIMITS.torque == pytest.approx(3.325)
    for C, ok, torque in ((untuned, 0.019, 3.322), (tuned, 0.049, 3.317), (robust, mt.ROBUST_STEP_DOWN, 3.201)):
        t = mt.step_down_trial(C, ok, dense_dt=5e-4)
        assert t.within(mt.MARGIN_LIMITS) and t.peak_torque == pytest.approx(torque, abs=5e-4), (ok, t)
        deeper = mt.step_down_trial(C, ok + 1e-3, dense_dt=5e-4)
        assert not deeper.within(mt.MARGIN_LIMITS), ok
        if C is not robust:
            assert deeper.recovered and deeper.peak_torque > mt.MARGIN_LIMITS.torque      # the torque breaks
    assert mt.step_down_trial(tuned, 0.050, dense_dt=5e-4).peak_torque == pytest.approx(3.339, abs=5e-4)
    t = mt.step_down_trial(robust, mt.ROBUST_STEP_DOWN, dense_dt=5e-4)
    assert t.peak_torque < 0.92 * 3.5
    assert not mt.step_down_trial(robust, mt.ROBUST_STEP_DOWN + 1e-3).recovered


@long
def test_robust_step_down_holds_at_the_held_out_step_positions(robust, tuned):
    # The robust tuning's held-out set: the step at x = 0.05, 0.15, ..., 0.45 m (the training
    # set: 0.1-0.4 m). ROBUST_X recovers 5.3 cm within the 5 % margin at each of them
    # (measured 5.31-5.34 cm by the objective's 0.5 mm bisection); TUNED_X, tuned at x = 0.2 m
    # only, recovers between 4.0 and 5.0 cm there (measured 4.06 cm at 0.4 m, 4.30 cm at 0.05-0.15 m).
    for at in mt.HELD_OUT_STEP_AT:
        assert mt.max_step_down_within_limits(robust, limits=mt.MARGIN_LIMITS, at=at) >= mt.ROBUST_STEP_DOWN, at
    worst_tuned = min(mt.max_step_down_within_limits(tuned, limits=mt.MARGIN_LIMITS, at=at)
                      for at in mt.TRAINING_STEP_AT + mt.HELD_OUT_STEP_AT)
    assert 0.040 <= worst_tuned < 0.050


def test_robust_objective_reports_the_held_out_positions(design):
    f = mt.robust_step_down_objective(design, training=(0.2,), held_out=(0.25,))
    v = f(mt.ROBUST_X)
    assert v == pytest.approx(-0.053125, abs=5e-4)          # the bisection's grid value (0.5 mm)
    rep = f.report(mt.ROBUST_X, "held_out")
    assert rep.scenarios == [0.25] and rep.values[0] <= -0.053
    with pytest.raises(TypeError, match="limits"):
        mt.robust_step_down_objective(design, limits=3.3)
