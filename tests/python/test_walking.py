"""sm.studies.walking (seed 001, sections 4-6, 8.3 and Appendices B-D): each check compares with a
closed form, a seed number, an independent scipy computation or a finite difference."""
import numpy as np
import pytest
from scipy.optimize import minimize_scalar

import stridemap as sm

W = sm.studies.walking
#: Collie-2, seed section 5: U_limit (N m), J (kg m^2), l (m), T_max (s); section 4.3: 10 deg.
U_LIMIT, J_SWING, LEG, T_MAX = 1.15, 0.0153, 0.3, 0.8
XI_LIMIT = np.radians(10.0)


# -- swing leg and maximum speed (section 5, Appendix C) --------------------------------

@pytest.mark.parametrize("S, l, T", [(0.3, 0.3, 0.8), (0.05, 0.25, 0.4), (0.6, 0.3, 1.3)])
def test_cubic_swing_peak_acceleration_is_48S_over_lT2(S, l, T):
    tr = W.swing_trajectory(S, l, T)
    T0 = T / 2
    # the boundary conditions (A20)-(A21)
    assert tr.angle(0.0) == pytest.approx(S / (2 * l), abs=1e-14)
    assert tr.angle(T0) == pytest.approx(-S / (2 * l), abs=1e-13)
    assert tr.velocity(0.0) == pytest.approx(S / (l * T0), rel=1e-13)
    assert tr.velocity(T0) == pytest.approx(S / (l * T0), rel=1e-12)
    # direct differentiation: central second differences of the angle alone on a dense grid
    # (step 1e-4 s: truncation of the cubic's second difference is exactly zero, rounding ~1e-8 rel)
    t = np.linspace(0.0, T0, 2001)
    d = 1e-4
    acc = (tr.angle(t + d) - 2 * tr.angle(t) + tr.angle(t - d)) / d**2
    assert np.abs(acc).max() == pytest.approx(48 * S / (l * T**2), rel=1e-7)       # (A22)
    assert W.peak_swing_acceleration(S, l, T) == pytest.approx(np.abs(acc).max(), rel=1e-7)
    assert W.swing_torque(J_SWING, S, l, T) == pytest.approx(J_SWING * 48 * S / (l * T**2), rel=1e-15)


def test_collie2_max_stride_and_speed():
    # Section 5: S_max = 0.3 m for T_max = 0.8 s, type a.
    S_max = W.max_stride(U_LIMIT, J_SWING, LEG, T_MAX)
    assert round(S_max, 2) == 0.30
    # the stride is the torque limit: the swing torque (12) at S_max equals U_limit
    assert W.swing_torque(J_SWING, S_max, LEG, T_MAX) == pytest.approx(U_LIMIT, rel=1e-14)
    r = W.max_speed(U_LIMIT, J_SWING, LEG, T_MAX)
    assert r.case == "a" and r.period == T_MAX and r.S_max == S_max
    assert r.speed == pytest.approx(W.walking_speed(S_max, T_MAX), rel=1e-14)      # (11) at point A
    assert r.speed == pytest.approx(U_LIMIT * LEG * T_MAX / (24 * J_SWING), rel=1e-14)  # (17)


def _speed_bound(U, J, l, T):
    """V(T) = min over the two stride limits (13) and (16), with (11)."""
    return min(W.speed_bound(U, J, l, T), W.walking_speed(2 * l, T))


def test_type_b_optimum_maximises_the_speed_bound():
    U, T_max = 4.0, 0.8   # S_max = 1.05 m > 2l: type b
    r = W.max_speed(U, J_SWING, LEG, T_max)
    assert r.case == "b" and r.stride == 2 * LEG
    best = minimize_scalar(lambda T: -_speed_bound(U, J_SWING, LEG, T), bounds=(0.05, T_max),
                           method="bounded", options={"xatol": 1e-10})
    assert best.x == pytest.approx(np.sqrt(96 * J_SWING / U), abs=1e-6)           # (18)
    assert r.period == pytest.approx(best.x, abs=1e-6)
    assert r.speed == pytest.approx(-best.fun, rel=1e-8)
    assert r.speed == pytest.approx(LEG * np.sqrt(U / (6 * J_SWING)), rel=1e-14)  # (19)
    assert r.period < T_max


def test_type_a_and_b_meet_at_S_max_equal_2l():
    U_edge = 96 * J_SWING / T_MAX**2          # S_max = 2l
    a = W.max_speed(U_edge * (1 - 1e-9), J_SWING, LEG, T_MAX)
    b = W.max_speed(U_edge * (1 + 1e-9), J_SWING, LEG, T_MAX)
    assert (a.case, b.case) == ("a", "b")
    assert a.speed == pytest.approx(b.speed, rel=1e-8)
    # and for Collie-2 (type a) the maximum of the speed bound over a grid of (0, T_max] is at T_max
    T = np.linspace(0.05, T_MAX, 10001)
    V = np.minimum(W.speed_bound(U_LIMIT, J_SWING, LEG, T), W.walking_speed(2 * LEG, T))
    assert T[np.argmax(V)] == T_MAX
    assert V.max() == pytest.approx(W.max_speed(U_LIMIT, J_SWING, LEG, T_MAX).speed, rel=1e-14)


# -- energy (section 6.2.1, Appendix D) -------------------------------------------------

def test_table_a1_coefficients():
    assert W.TABLE_A1["trot"] == W.EnergyCoefficients(80, 0.18, 650, 0)
    assert W.TABLE_A1["pace"] == W.EnergyCoefficients(80, 0, 650, 42)


@pytest.mark.parametrize("gait", ["trot", "pace"])
@pytest.mark.parametrize("V", [0.05, 0.25, 0.5, 0.8])
def test_optimal_period_agrees_with_brute_force_minimisation(gait, V):
    brute = minimize_scalar(lambda T: W.energy_per_distance(gait, T, V), bounds=(0.05, 3.0),
                            method="bounded", options={"xatol": 1e-12})
    assert W.optimal_period(gait, V) == pytest.approx(brute.x, abs=1e-6)
    assert W.energy_gradient(gait, W.optimal_period(gait, V), V) == pytest.approx(0.0, abs=1e-9)


def test_energy_gradient_against_central_differences():
    for gait in ("trot", "pace"):
        for T, V in [(0.4, 0.1), (0.63, 0.25), (1.0, 0.7)]:
            d = 1e-6
            fd = (W.energy_per_distance(gait, T + d, V) - W.energy_per_distance(gait, T - d, V)) / (2 * d)
            assert W.energy_gradient(gait, T, V) == pytest.approx(fd, rel=1e-7, abs=1e-6)


def test_pace_optimum_matches_table_2():
    # C_up = 0: T_opt = (C_sw / C_sp)^(1/4) at every speed; Table 2 lists the pace at 0.59 s.
    for V in (0.1, 0.25, 0.6):
        assert W.optimal_period("pace", V) == pytest.approx((80 / 650) ** 0.25, rel=1e-14)
    assert round(W.optimal_period("pace", 0.25), 2) == 0.59


def test_energy_terms_sum_and_broadcast():
    T = np.linspace(0.3, 1.0, 5)[:, None]
    V = np.array([0.1, 0.25, 0.5])[None, :]
    P = W.energy_per_distance("trot", T, V)
    assert P.shape == (5, 3)
    terms = W.energy_terms("trot", 0.63, 0.25)
    assert terms["swing"] == pytest.approx(80 * 0.25 / 0.63**2)
    assert sum(terms.values()) == pytest.approx(W.energy_per_distance("trot", 0.63, 0.25), rel=1e-15)
    assert W.energy_per_cycle("pace", 0.59, 0.25) == pytest.approx(W.energy_per_distance("pace", 0.59, 0.25) * 0.25 * 0.59)
    np.testing.assert_allclose(W.optimal_period("trot", [0.1, 0.25]),
                               [W.optimal_period("trot", 0.1), W.optimal_period("trot", 0.25)])


# -- roll of the pace (section 4.3, Appendix B) -----------------------------------------

def test_linearisation_gives_a_and_b():
    r = W.PaceRoll.collie2()
    assert r.J == pytest.approx(r.J1 + r.m1 * r.p1**2 + r.m2 * r.l1**2)
    # (A17): xi1'' = a xi1 - b about xi1 = 0, level body. The constant is b of (A18); the
    # slope (central difference) is a_linearised = a - b m2 l1 p2 / J: the coupling term
    # m2 l1 p2 cos(xi1 - xi2) xi1'' = -m2 l1 p2 sin(xi1) xi1'' is first order because
    # xi1'' = -b is not small, and (A18) drops it (a seed deviation, see docs/walking.md).
    f = lambda x: r.support_acceleration(x, 1.5 * np.pi, 0.0)
    assert f(0.0) == pytest.approx(-r.b, rel=1e-14)
    d = 1e-6
    slope = (f(d) - f(-d)) / (2 * d)
    assert slope == pytest.approx(r.a_linearised, rel=1e-8)
    assert r.a_linearised == pytest.approx(r.a - r.b * r.m2 * r.l1 * r.p2 / r.J, rel=1e-15)
    # the balance angle is where the nonlinear acceleration vanishes; (9) requires xi_limit < b/a
    assert f(r.balance_angle()) == pytest.approx(0.0, abs=1e-12)
    assert XI_LIMIT < r.b / r.a


def test_hip_torque_is_the_same_from_both_rows():
    r = W.PaceRoll.collie2()
    T, t = 0.7, 0.1
    xi2, _, xi2dd = W.body_roll(t, T, 0.05)
    xi1 = 0.08
    xi1dd = r.support_acceleration(xi1, xi2, xi2dd)
    M, G = r.mass_matrix(xi1, xi2), r.gravity_torques(xi1, xi2)
    u2 = r.hip_torque(xi1, xi2, xi1dd, xi2dd)
    # first row of (A14): M11 xi1'' + M12 xi2'' = -u2 + G1
    assert M[0, 0] * xi1dd + M[0, 1] * xi2dd == pytest.approx(-u2 + G[0], rel=1e-13)


def test_body_roll_derivatives_by_central_differences():
    T, xm, d = 0.8, 0.07, 1e-5
    for t in (0.0, 0.13, 0.31):
        x, xd, xdd = W.body_roll(t, T, xm)
        assert xd == pytest.approx((W.body_roll(t + d, T, xm)[0] - W.body_roll(t - d, T, xm)[0]) / (2 * d), rel=1e-7, abs=1e-9)
        assert xdd == pytest.approx((W.body_roll(t + d, T, xm)[1] - W.body_roll(t - d, T, xm)[1]) / (2 * d), rel=1e-7, abs=1e-7)


def test_linear_support_phase_against_closed_form():
    a, b, T = 33.5, 7.73, 0.8
    s = W.steady_walk((a, b), T)
    x, v = W.linear_steady_motion(a, b, T, s.phase.t)
    np.testing.assert_allclose(s.phase.xi, x, atol=1e-10)
    np.testing.assert_allclose(s.phase.xid, v, atol=1e-9)
    assert s.xid0 == pytest.approx(b / np.sqrt(a) * np.tanh(np.sqrt(a) * T / 4), rel=1e-10)
    np.testing.assert_allclose(W.steady_residual((a, b), s.xi0, s.xid0, T), 0.0, atol=1e-10)  # (5)-(6)
    assert s.xi_max == pytest.approx(b / a * (1 - 1 / np.cosh(np.sqrt(a) * T / 4)), rel=1e-9)


def test_max_period_10_is_the_small_a_limit():
    # (10) drops a xi1: the simulated steady motion with a -> 0 peaks at b T^2 / 32 ...
    b, T = 7.73, 0.85
    s = W.steady_walk((1e-10, b), T)
    assert s.xi_max == pytest.approx(b * T**2 / 32, rel=1e-7)
    # ... so the simulated maximum period is sqrt(32 xi_limit / b)
    assert W.max_period_pace_simulated((1e-10, b), XI_LIMIT) == pytest.approx(W.max_period_pace(b, XI_LIMIT), rel=1e-6)
    # and with a > 0 the exact linear limit (derived) agrees with the simulation
    a = 33.5
    assert W.max_period_pace_simulated((a, b), XI_LIMIT) == pytest.approx(W.max_period_pace_linear(a, b, XI_LIMIT), rel=1e-8)


def test_collie2_pace_periods():
    r = W.PaceRoll.collie2()
    assert W.max_period_pace(r.b, XI_LIMIT) == pytest.approx(0.85, rel=1e-12)   # by construction of p2
    # the nonlinear steady motion satisfies (5)-(6)
    s = W.steady_walk(r, 0.85)
    np.testing.assert_allclose(W.steady_residual(r, s.xi0, s.xid0, 0.85), 0.0, atol=1e-9)
    assert s.xi_max == pytest.approx(s.phase.xi[200], rel=1e-12)   # peak at T0/2 (sample 200 of 401)


def test_nonlinear_support_phase_conserves_its_first_integral():
    # With the body level (xi2_max = 0) the u2-free equation is xi1'' = F(xi1), autonomous,
    # so H = xi1'^2 / 2 - int_0^xi1 F conserves along the simulated phase (F by scipy quad).
    from scipy.integrate import quad
    r = W.PaceRoll.collie2()
    F = lambda x: r.support_acceleration(x, 1.5 * np.pi, 0.0)
    ph = W.simulate_support(r, 0.0, 1.2, 1.0, n=21)
    H = [0.5 * v**2 - quad(F, 0.0, x, epsabs=1e-13, epsrel=1e-13)[0] for x, v in zip(ph.xi, ph.xid)]
    assert np.ptp(H) < 1e-9 * max(1.0, abs(H[0]))


def test_nonlinear_steady_walk_with_body_roll():
    # (A15) with xi2_max = 0.05 rad: the steady motion still satisfies (5)-(6), and the
    # hip torque that realises it (row 2 of (A14)) is finite and symmetric about T0/2.
    r = W.PaceRoll.collie2()
    T = 0.8
    s = W.steady_walk(r, T, xi2_max=0.05)
    np.testing.assert_allclose(W.steady_residual(r, s.xi0, s.xid0, T, 0.05), 0.0, atol=1e-9)
    t = s.phase.t
    xi2, _, xi2dd = W.body_roll(t, T, 0.05)
    xi1dd = np.array([r.support_acceleration(x, y, z) for x, y, z in zip(s.phase.xi, xi2, xi2dd)])
    u2 = np.array([r.hip_torque(x, y, a, z) for x, y, a, z in zip(s.phase.xi, xi2, xi1dd, xi2dd)])
    assert np.all(np.isfinite(u2))
    np.testing.assert_allclose(u2, u2[::-1], atol=1e-7 * np.abs(u2).max())


def test_large_amplitude_falls():
    # Fig 6, line b: starting above the separatrix speed b / sqrt(a), the legs do not return.
    a, b = 33.5, 7.73
    ph = W.simulate_support((a, b), 0.0, 1.05 * b / np.sqrt(a), 0.8, duration=3.0)
    assert ph.fell and ph.xi[-1] == pytest.approx(np.pi / 2, rel=1e-6)
    assert np.all(np.diff(ph.xi) > 0)      # monotonically outwards
    # Below it the legs swing back through xi1 = 0 (line a); without the change of legs at
    # T0 they then fall inwards.
    ph = W.simulate_support((a, b), 0.0, 0.95 * b / np.sqrt(a), 0.8, duration=3.0)
    assert ph.fell and ph.xi[-1] == pytest.approx(-np.pi / 2, rel=1e-6)
    assert ph.xi.max() < b / a


# -- gait selection (section 8.3) -------------------------------------------------------

def test_feasible_interval_endpoints_are_the_limits():
    V = 0.3
    lo, hi = W.feasible_periods("trot", V)
    assert W.max_stride(U_LIMIT, J_SWING, LEG, lo) == pytest.approx(V * lo / 2, rel=1e-12)   # (13) active
    assert W.COLLIE2_LIMITS["trot"](V * hi / 2) == pytest.approx(hi, rel=1e-12)              # stability active


def test_gait_rule_of_8_3_3_agrees_with_the_energies():
    v_trot, v_pace = W.max_feasible_speed("trot"), W.max_feasible_speed("pace")
    assert v_trot < v_pace
    assert v_pace == pytest.approx(W.max_speed(U_LIMIT, J_SWING, LEG, 0.85).speed, rel=1e-9)
    for V in np.linspace(0.02, 0.95, 48):
        c = W.choose_gait(V)
        if V < v_trot:
            assert c.gait == "trot"
            # 8.3.1: where both are possible the trot needs less energy
            assert c.options["pace"] is not None and c.energy < c.options["pace"][1]
        elif V < v_pace:
            assert c.gait == "pace" and c.options["trot"] is None
        else:
            assert c.gait is None


def test_errors_name_the_argument():
    with pytest.raises(ValueError, match="^U_limit:"):
        W.max_stride(-1.0, J_SWING, LEG, 0.8)
    with pytest.raises(ValueError, match="^T:"):
        W.max_stride(U_LIMIT, J_SWING, LEG, [0.5, 0.0])
    with pytest.raises(ValueError, match="^gait:"):
        W.energy_per_distance("crawl", 0.5, 0.2)
    with pytest.raises(ValueError, match="^V:"):
        W.optimal_period("trot", 0.0)
    with pytest.raises(ValueError, match="^xi_limit:"):
        W.max_period_pace_linear(33.5, 7.73, 0.3)
    with pytest.raises(ValueError, match="^xi2_max:"):
        W.body_roll(0.1, 0.8, 0.2)
    with pytest.raises(ValueError, match="^p2:"):
        W.PaceRoll(m1=1, p1=0.1, J1=0, l1=0.3, m2=5, p2=-0.1, J2=0)
    with pytest.raises(ValueError, match="^gait:"):
        W.optimal_period(W.EnergyCoefficients(80, 0, 0, 0), 0.2)
    with pytest.raises(ValueError, match="^n:"):
        W.simulate_support((33.5, 7.73), 0.0, 1.0, 0.8, n=1)
    with pytest.raises(TypeError, match="^model:"):
        W.steady_walk("pace", 0.8)


def test_a_support_phase_through_a_singular_configuration_is_an_error():
    # Found by hypothesis (it hung for minutes): with a large lateral offset p2 the
    # coefficient of xi1'' in the summed rows of (A14) vanishes at xi1 = 0.116 rad. The phase
    # stops there with a ValueError, quickly, instead of shrinking the steps without end or
    # returning the truncated phase as complete.
    import time
    roll = W.PaceRoll(m1=1.02, p1=0.15, J1=0.00765, l1=0.3, m2=6.48, p2=2.7384437248057676, J2=0.027)
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match="model"):
        W.simulate_support(roll, 0.0, 100.0, 1.03, duration=0.25)
    with pytest.raises(ValueError, match="model"):
        W.steady_walk(roll, 1.030854538700881)
    assert time.perf_counter() - t0 < 5.0
