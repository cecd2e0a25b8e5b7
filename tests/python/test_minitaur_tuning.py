"""The Minitaur's VPP + DLQR loop tuned for the largest step down within the motor limits
(seed 002, Table 4.1 with 3.5 N m and mu = 0.9; stridemap.minitaur_tuning): the tuned
controller's claim checked by simulation, against the untuned (thesis') controller, a
short tune that reproduces it, and the errors of the new API."""
import numpy as np
import pytest

import stridemap as sm
from stridemap import minitaur_tuning as mt
from stridemap.minitaur import MOTOR_LIMITS, MotorLimits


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
    np.testing.assert_allclose(untuned.Q, sm.minitaur.DLQR_Q_4_4)
    np.testing.assert_allclose(untuned.R, sm.minitaur.DLQR_R_4_4(sm.minitaur.ALPHA_SETS["alpha_3"]))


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
