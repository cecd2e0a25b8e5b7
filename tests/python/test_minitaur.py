"""The Minitaur model of seed 002 from Python: the thesis' fixed points (Tables 4.2 and
4.3), the five-bar kinematics against the thesis' numbers, an independent scipy
stride, the VPP policy, the DLQR of (3.23)-(3.26) and the per-stride diagnostics.

Tolerances: the tables are rounded to 4 decimals; one stride from a rounded state
moves by up to ~1e-3 rad in the angles and ~3e-2 rad/s in the rates (the map's
Lipschitz constant times the rounding, measured independently), which is what the
fixed-point test allows.
"""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import stridemap as sm
from stridemap.studies.minitaur import ALPHA_SETS, PHASE_ORDER, VppDlqr, stride_diagnostics, thesis_tables

DATA = thesis_tables()  # the seed's clean tables, shipped with the package

Z41 = np.array(DATA["passive_fixed_point_4_1"]["state"])


def alpha3_map(alpha, **kw):
    m = sm.models.Minitaur()
    k_p, k_a, d_p, d_a, l_p, th = alpha
    return sm.ReturnMap(m, sm.policies.VirtualPivot(k_p, k_a, d_p, d_a, l_p, th), **kw)


def passive_map(**kw):
    a = DATA["passive_fixed_point_4_1"]["alpha"]  # k_p, k_a, l_p, theta_td_p, l_a, theta_td_a
    pol = sm.policies.VirtualPivot(a[0], a[1], 0.0, 0.0, a[2], a[3], l_a=a[4], theta_td_a=a[5],
                                   symmetric=False)
    return sm.ReturnMap(sm.models.Minitaur(), pol, **kw)


# --- kinematics -------------------------------------------------------------------

def test_five_bar_at_the_thesis_state():
    # (4.1) with (4.7): l_v = l_p = 0.2 and theta_v = pi - theta_td^a at posterior liftoff.
    leg = sm.models.FiveBarLeg()
    lv, phi = leg.forward(Z41[0], Z41[1])
    assert abs(lv - 0.2) < 1e-4
    assert abs(phi + Z41[2] - (math.pi - 1.5632)) < 1e-4
    q = leg.inverse(lv, phi)
    np.testing.assert_allclose(q, Z41[:2], atol=1e-12)


def test_torso_state_round_trip():
    m = sm.models.Minitaur()
    x = m.torso_state(Z41, [0.0, 0.0], 0.4344)
    np.testing.assert_allclose(m.section_state(x, [0.0, 0.0], 0.4344), Z41, atol=1e-12)
    # the posterior hip is l_v e(theta_v) above the toe
    hp = x[:2] - 0.2172 * np.array([math.cos(x[2]), math.sin(x[2])])
    assert abs(np.linalg.norm(hp) - 0.2) < 1e-4


# --- the fixed points of Tables 4.2 / 4.3 -------------------------------------------

@pytest.mark.parametrize("row", DATA["rows"], ids=[f"vx={r['vx']}" for r in DATA["rows"]])
def test_table_rows_are_fixed_points(row):
    P = alpha3_map(row["alpha"], rtol=1e-12, atol=1e-12)
    z = np.array(row["state"])
    r = P(z) - z
    assert np.all(np.abs(r[:3]) <= 1e-3), r
    assert np.all(np.abs(r[3:]) <= 3e-2), r


@pytest.mark.parametrize("row", DATA["rows"], ids=[f"vx={r['vx']}" for r in DATA["rows"]])
def test_newton_polishes_table_rows(row):
    # The symmetric gaits of alpha_3 form a family only for k_a = k_p: with the table's
    # k_a (which differs from k_p by up to 5e-4 N/m at 1.6-2.25 m/s) Newton on z alone
    # stalls at ~1e-8, and with k_a free it returns k_a = k_p. So the polish sets
    # k_a = k_p (a change of at most 3e-7 relative) and solves for z alone.
    a = list(row["alpha"])
    assert abs(a[1] - a[0]) < 6e-4  # the largest difference in the table: 5e-4 N/m
    a[1] = a[0]
    P = alpha3_map(a, rtol=1e-13, atol=1e-13)
    z = np.array(row["state"])
    fp = sm.fixed_point(P, z, tol=1e-10)
    assert fp.residual <= 1e-10
    # the polished state is the table's to within what its rounding allows
    assert np.all(np.abs(fp.z - z)[:3] <= 5e-3) and np.all(np.abs(fp.z - z)[3:] <= 0.3)
    # every table gait bounds without double stance, in the phase order of Fig. 2.2
    s = P.evaluate(fp.z)
    assert s.phases == PHASE_ORDER


def test_passive_eigenvalues_structure():
    # (4.1)-(4.2). Our passive map has one eigenvalue 1 (energy: every input of (4.1) is
    # conservative; the thesis' 0.99999999) and two zeros (the invariant directions of
    # test_two_invariant_directions_give_the_zero_eigenvalues). The thesis lists three
    # eigenvalues, -0.92571 +- 0.13698i and 0.99999999; ours differ (docs/minitaur.md).
    P = passive_map(rtol=1e-12, atol=1e-12)
    fp = sm.fixed_point(P, Z41, tol=1e-10)
    ev = np.linalg.eigvals(fp.jacobian)
    assert np.min(np.abs(ev - 1.0)) < 1e-6
    assert np.sum(np.abs(ev) < 1e-6) == 2


def test_energy_is_conserved_by_the_passive_stride():
    P = passive_map()
    e0 = P.energy(Z41)
    assert abs(P.energy(P(Z41)) - e0) < 1e-7 * e0


# --- an independent scipy stride ---------------------------------------------------

def scipy_stride(z, alpha, M=2.3, I=0.027232, L=0.4344, g=9.8):
    """One passive stride, written from the thesis independently of the C++ code:
    flight, anterior spring stance, flight, posterior spring stance (solve_ivp)."""
    k_p, k_a, l_p, th_p, l_a, th_a = alpha
    m = sm.models.Minitaur()
    X = m.torso_state(z, [0.0, 0.0], L)  # the section conversion (tested above)
    e = lambda a: np.array([math.cos(a), math.sin(a)])
    hip = lambda X, s: X[:2] + s * 0.5 * L * e(X[2])

    def fly(X, t):
        Y = X.copy()
        Y[:3] += X[3:] * t
        Y[1] -= 0.5 * g * t * t
        Y[4] -= g * t
        return Y

    def stance(X, T, k, l0, s):
        def f(t, Y):
            H = hip(Y, s)
            d = H - T
            l = np.linalg.norm(d)
            F = k * (l0 - l) * d / l
            r = H - Y[:2]
            return [Y[3], Y[4], Y[5], F[0] / M, F[1] / M - g, (r[0] * F[1] - r[1] * F[0]) / I]
        ev = lambda t, Y: l0 - np.linalg.norm(hip(Y, s) - T) if t > 1e-6 else 1.0
        ev.terminal, ev.direction = True, -1
        sol = solve_ivp(f, (0, 1), X, events=ev, rtol=1e-12, atol=1e-12)
        return sol.y_events[0][-1]

    def touchdown(X, s, l, th):
        h = lambda t: hip(fly(X, t), s)[1] - l * math.sin(th)
        ts = np.linspace(0, 0.5, 5001)
        v = np.array([h(t) for t in ts])
        i = np.argmax(v < 0)
        t = brentq(h, ts[i - 1], ts[i], xtol=1e-15)
        Y = fly(X, t)
        return Y, hip(Y, s) - l * e(th)

    X, Ta = touchdown(X, +1, l_a, th_a)
    X = stance(X, Ta, k_a, l_a, +1)
    X, Tp = touchdown(X, -1, l_p, th_p)
    X = stance(X, Tp, k_p, l_p, -1)
    return m.section_state(X, Tp, L)


def test_passive_stride_against_scipy():
    a = DATA["passive_fixed_point_4_1"]["alpha"]
    P = passive_map(rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(P(Z41), scipy_stride(Z41, a), rtol=0, atol=1e-7)


# --- policy, diagnostics, DLQR ---------------------------------------------------------

def test_virtual_pivot_api():
    m = sm.models.Minitaur()
    pol = sm.policies.VirtualPivot(k_p=2300, k_a=2300, d_p=0, d_a=0, l_p=0.2, theta_td_p=1.8294,
                                   symmetric=True)
    P = sm.ReturnMap(m, pol)
    assert P.coordinates == ["q1p", "q2p", "q3", "dq1p", "dq2p", "dq3"]
    assert P.alpha_names[-6:] == list(ALPHA_SETS["alpha_3"])
    x1 = P(Z41)
    x1b, A = P.jacobian(Z41)
    _, _, B = P.parameter_jacobian(Z41)
    np.testing.assert_allclose(x1, x1b, atol=1e-12)
    assert A.shape == (6, 6) and B.shape == (6, len(P.alpha_names))
    with pytest.raises(ValueError, match="k_p"):
        sm.policies.VirtualPivot(k_p=-1.0)
    with pytest.raises(ValueError, match="l_a"):
        sm.policies.VirtualPivot(symmetric=False)
    with pytest.raises(TypeError):
        sm.ReturnMap(sm.models.Bounding(), pol)
    assert sm.models.Minitaur.full_torso().parameter_values[0] == 4.6


def test_double_stance_is_reported():
    P = alpha3_map([2300, 300, 0, 0, 0.2, 1.8294])
    with pytest.raises(sm.ConstraintViolationError) as e:
        P(Z41)
    assert e.value.phase == "double_stance"


def test_diagnostics_of_three_passive_strides():
    # Figs 4.1-4.3: torques from tau = J^T F, friction ratio, forward progress.
    P = passive_map()
    d = stride_diagnostics(P, Z41, strides=3, dense_dt=1e-3)
    assert d.phases == [PHASE_ORDER] * 3
    assert all(all(dx > 0 for dx in p) for p in d.progress)  # moves forward in each phase
    assert 0 < d.peak_friction_ratio < 0.9
    # energy is conserved along the passive strides (the sampled total energy)
    assert np.ptp(d.energy) < 1e-6 * d.energy[0]
    # power balance of the torque map: tau . dq = F_l ldot + F_theta phidot is checked in
    # C++; here the motor torques vanish in flight and not in stance
    st = np.array([leg is not None for leg in d.leg])
    assert np.all(d.tau[~st] == 0) and np.max(np.abs(d.tau[st])) > 0.1


def test_passive_stride_peaks_match_the_thesis():
    # Figs 4.1-4.3, to the agreement docs/minitaur.md and the README state: the thesis'
    # numbers are rounded to 4 decimals (a half unit: 5e-5). Ours: torque 2.18975 N m
    # against 2.1896 (1.5e-4 above), motor speed 24.5221 against 24.5164 rad/s (the same to
    # 2 decimals), friction ratio 0.26452 against 0.2642 (3e-4), progress 0.42626 against
    # 0.4263 m (the same to 4 decimals). The strides are integrated at rtol 1e-12, the peaks
    # sampled every 5e-4 s and at every integrator step and event (the same peaks at 1e-4 s):
    # errors far below these margins.
    P = passive_map(rtol=1e-12, atol=1e-12)
    fp = sm.fixed_point(P, Z41, tol=1e-10)
    d = stride_diagnostics(P, fp.z, strides=3, dense_dt=5e-4)
    assert d.phases == [PHASE_ORDER] * 3
    assert abs(d.peak_torque - 2.1896) < 2e-4
    assert abs(d.peak_speed - 24.5164) < 1e-2
    assert abs(d.peak_friction_ratio - 0.2642) < 5e-4
    assert abs(d.x[-1, 0] - d.x[0, 0] - 0.4263) < 5e-5     # the three strides of the figures


@pytest.fixture(scope="module")
def alpha3_controller():
    P = alpha3_map([2300, 2300, 0, 0, 0.2, 1.8294], rtol=1e-12, atol=1e-12)
    fp = sm.fixed_point(P, Z41, tol=1e-10)
    return VppDlqr(P, fp.z, inputs=ALPHA_SETS["alpha_3"])


def test_recovers_runs_the_controllers_own_map_on_the_step(alpha3_controller):
    # recovers(C, depth) is: the closed loop from z* on the controller's model and options
    # with the step added, |z_100 - z*| < 1e-3. Against that computation written out, at
    # no step, at the thesis' 4.1 cm and beyond the limit.
    C = alpha3_controller
    for depth, expected in ((0.0, True), (0.041, True), (0.05, False)):
        P = C.P
        ground = sm.models.Terrain.step(0.2, depth) if depth else sm.models.Terrain()
        Ps = sm.ReturnMap(sm.models.Minitaur(terrain=ground), P.policy, rtol=1e-12, atol=1e-12)
        try:
            z = C.run(C.z_star, 100, P=Ps)
            independent = bool(np.linalg.norm(z[-1] - C.z_star) < 1e-3)
        except sm.StrideError:
            independent = False
        assert sm.studies.minitaur.recovers(C, depth) is independent is expected, depth
    with pytest.raises(ValueError, match="depth"):
        sm.studies.minitaur.recovers(C, -0.01)
    with pytest.raises(TypeError, match="controller"):
        sm.studies.minitaur.recovers(C.P, 0.01)


def test_max_step_down_brackets_the_limit(alpha3_controller):
    # Table 4.1, ours for alpha_3: 4.2 cm (thesis 4.1). The bisection returns a depth the
    # loop recovers from, with a failing depth within its resolution (1 mm) above it.
    C = alpha3_controller
    depth = sm.studies.minitaur.max_step_down(C)
    assert round(100 * depth, 1) == 4.2
    assert sm.studies.minitaur.recovers(C, depth) and not sm.studies.minitaur.recovers(C, depth + 1e-3)
    with pytest.raises(ValueError, match="resolution"):
        sm.studies.minitaur.max_step_down(C, resolution=0.0)
    with pytest.raises(TypeError, match="unknown"):
        sm.studies.minitaur.max_step_down(C, strdies=10)


def test_dlqr_on_the_vpp_map_is_stabilising():
    # (3.23)-(3.26) with the weights (4.4), inputs alpha_2 (VPP). The thesis reports
    # max |eig| = 0.48602 (4.6); see docs/minitaur.md for ours.
    P = passive_map(rtol=1e-12, atol=1e-12)
    fp = sm.fixed_point(P, Z41, tol=1e-10)
    C = VppDlqr(P, fp.z, inputs=ALPHA_SETS["alpha_2"])
    assert C.spectral_radius < 1.0
    # the closed loop is A - B K (3.24)
    np.testing.assert_allclose(np.sort(np.abs(np.linalg.eigvals(C.A - C.B @ C.K))),
                               np.sort(np.abs(C.closed_loop_eigenvalues)), atol=1e-8)


def test_passive_inputs_cannot_regulate_energy():
    # Without the pivots every input of (4.1) is conservative: the energy mode (the
    # left eigenvector w of A for the eigenvalue 1) is uncontrollable, w' B = 0, so the
    # DLQR of (4.5) cannot move that eigenvalue; the pivots d_p, d_a do control it.
    P = passive_map(rtol=1e-12, atol=1e-12)
    fp = sm.fixed_point(P, Z41, tol=1e-10)
    _, A, B = P.parameter_jacobian(fp.z)
    lam, W = np.linalg.eig(A.T)
    w = np.real(W[:, np.argmin(np.abs(lam - 1.0))])
    names = P.alpha_names
    for n in ("k_p", "k_a", "l_p", "theta_td_p", "l_a", "theta_td_a"):
        b = B[:, names.index(n)]
        assert abs(w @ b) <= 1e-6 * np.linalg.norm(w) * np.linalg.norm(b), n
    for n in ("d_p", "d_a"):
        b = B[:, names.index(n)]
        assert abs(w @ b) >= 1e-3 * np.linalg.norm(w) * np.linalg.norm(b), n
    # So no feedback on the passive inputs moves the eigenvalue 1: w'(A - B K) = w' for any
    # K (here random ones). The DLQR on these inputs is at the edge of solvability (the
    # uncontrollable eigenvalue is 1 - 2e-11): rounding decides whether it reports the pair
    # non-stabilisable or returns a closed loop that keeps the eigenvalue 1 -- either is right.
    passive = ["k_p", "k_a", "l_p", "theta_td_p", "l_a", "theta_td_a"]
    Bp = B[:, [names.index(n) for n in passive]]
    rng = np.random.default_rng(0)
    for _ in range(5):
        K = 1e-3 * rng.standard_normal((Bp.shape[1], A.shape[0]))
        assert np.min(np.abs(np.linalg.eigvals(A - Bp @ K) - 1.0)) < 1e-6
    try:
        C = VppDlqr(P, fp.z, inputs=passive)
    except sm.ConvergenceError as e:
        assert "stabilis" in str(e)
    else:
        assert np.min(np.abs(C.closed_loop_eigenvalues - 1.0)) < 1e-6


def test_step_down_vpp_dlqr_recovers_and_passive_does_not():
    # Figs 4.4-4.8 at a 2 cm step down (10% of the leg length): VPP + DLQR (alpha_2)
    # returns to the gait within 1e-3 after 20 strides; the passive gait does not.
    # At the thesis' 4.1 cm our closed loop ends in double stance (docs/minitaur.md).
    P = passive_map(rtol=1e-12, atol=1e-12)
    fp = sm.fixed_point(P, Z41, tol=1e-10)
    C = VppDlqr(P, fp.z, inputs=ALPHA_SETS["alpha_2"])
    Ps = sm.ReturnMap(sm.models.Minitaur.step_down(0.02, at=0.2), P.policy)
    d = stride_diagnostics(Ps, fp.z, 20, alphas=C.alpha, dense_dt=1e-3)
    assert np.linalg.norm(d.z[-1] - fp.z) < 1e-3
    # Fig 4.7: torques, speeds and friction stay inside the limits (MOTOR_LIMITS).
    assert d.within(), (d.peak_torque, d.peak_speed, d.peak_friction_ratio)
    # The passive gait completes the 20 strides and drifts away (15.7 after 20 strides).
    dp = stride_diagnostics(Ps, fp.z, 20, dense_dt=0.0)
    assert np.linalg.norm(dp.z[-1] - fp.z) > 1.0


def test_thrust_ratio_energy_balance():
    # alpha_1 (4.8): with d = 0 the stride's energy changes only at maximum compression,
    # by (p - 1) k (l - l_min)^2 / 2 for each leg (the spring force is p times larger
    # in decompression).
    pol = sm.policies.VirtualPivot(2300, 2300, 0.0, 0.0, 0.2, 1.8294, l_a=0.2, theta_td_a=1.5632,
                                   symmetric=False, thrust=True, p_p=1.03, p_a=0.98)
    m = sm.models.Minitaur()
    P = sm.ReturnMap(m, pol, rtol=1e-12, atol=1e-12)
    s = P.evaluate(Z41)
    expected = 0.0
    for leg, ratio in (("anterior", 0.98), ("posterior", 1.03)):
        e = next(e for e in s.events if e["guard"] == f"max_compression_{leg}")
        p = e["p"]
        toe = np.array([p[m.internal_index(f"toe_{leg}_x")], p[m.internal_index(f"toe_{leg}_y")]])
        sgn = 1.0 if leg == "anterior" else -1.0
        hip = e["x"][:2] + sgn * 0.2172 * np.array([math.cos(e["x"][2]), math.sin(e["x"][2])])
        lmin = np.linalg.norm(hip - toe)
        expected += (ratio - 1.0) * 0.5 * 2300 * (0.2 - lmin) ** 2
    dE = P.energy(s.z) - P.energy(Z41)
    assert abs(dE - expected) < 1e-7 * abs(expected) + 1e-9
    assert s.phases == PHASE_ORDER


def test_step_down_of_4_1_cm_alpha3():
    # Figs 4.4-4.9 with the thesis' 4.1 cm step (20% of the leg length) under the reduced
    # set alpha_3 + DLQR (closed-loop rho = 0.837 here, 0.486 in the thesis): the loop
    # returns to the gait, more slowly than in the thesis (measured 2.2e-3 after 40
    # strides, 6.4e-5 after 60), while the passive gait stays away from it.
    P = alpha3_map([2300, 2300, 0, 0, 0.2, 1.8294], rtol=1e-12, atol=1e-12)
    fp = sm.fixed_point(P, Z41, tol=1e-10)
    C = VppDlqr(P, fp.z, inputs=ALPHA_SETS["alpha_3"])
    Ps = sm.ReturnMap(sm.models.Minitaur.step_down(0.041, at=0.2), P.policy)
    d = stride_diagnostics(Ps, fp.z, 60, alphas=C.alpha, dense_dt=0.0)
    assert np.linalg.norm(d.z[-1] - fp.z) < 1e-3
    assert all(ph == PHASE_ORDER for ph in d.phases)
    dp = stride_diagnostics(Ps, fp.z, 60, dense_dt=0.0)
    assert min(np.linalg.norm(z - fp.z) for z in dp.z[1:]) > 1.0


def test_two_invariant_directions_give_the_zero_eigenvalues():
    # The stride depends on z only through the torso's state at liftoff. Moving the torso
    # horizontally (flat ground), or along its ballistic flight, changes z but not P(z):
    # these are the two zero eigenvalues of DP.
    P = passive_map(rtol=1e-12, atol=1e-12)
    m = P.model
    x = m.torso_state(Z41, [0.0, 0.0], 0.4344)
    shifted = x.copy()
    shifted[0] += 2e-3
    t = 2e-3
    flown = x + np.array([x[3] * t, x[4] * t - 4.9 * t * t, x[5] * t, 0.0, -9.8 * t, 0.0])
    for y in (shifted, flown):
        zy = m.section_state(y, [0.0, 0.0], 0.4344)
        assert np.linalg.norm(zy - Z41) > 1e-3
        np.testing.assert_allclose(P(zy), P(Z41), atol=1e-8)


def test_bad_arguments_name_the_parameter():
    with pytest.raises(ValueError, match="mass"):
        sm.models.Minitaur(mass=-1.0)
    with pytest.raises(ValueError, match="hip_spacing"):
        sm.models.Minitaur(hip_spacing=float("nan"))
    with pytest.raises(ValueError, match="edges"):
        sm.models.Terrain([0.2, 0.1], [0.0, -0.01, -0.02])
    with pytest.raises(ValueError, match="heights"):
        sm.models.Terrain([0.2], [0.0])
    with pytest.raises(ValueError, match="d_p"):
        sm.policies.VirtualPivot(d_p=float("inf"))
    with pytest.raises(ValueError, match="upper_link"):
        sm.models.FiveBarLeg(upper=0.3, lower=0.2)
    with pytest.raises(ValueError, match="length"):
        sm.models.FiveBarLeg().inverse(0.5, 1.0)
    P = sm.ReturnMap(sm.models.Minitaur(), sm.policies.VirtualPivot())
    with pytest.raises(ValueError, match="z"):
        P([1.0, 2.0])
    # a state whose stride falls is a typed failure, not a crash
    with pytest.raises(sm.StrideError):
        P([3.1784, 0.1305, 0.0288, -16.6392, 12.4912, 60.0])


def test_batch_and_simulate():
    # The core's batch evaluation returns a status per sample (no exception), and
    # simulate() strings strides together; both agree with single strides.
    P = passive_map()
    rng = np.random.default_rng(1)
    Z = Z41 + 1e-3 * rng.standard_normal((6, 6))
    Z[5, 5] = 80.0  # a wildly spinning torso: the stride fails
    Z1, status = P.batch(Z, threads=1)
    assert status[5] != 0 and np.all(np.isnan(Z1[5]))
    for i in range(5):
        assert status[i] == 0
        np.testing.assert_allclose(Z1[i], P(Z[i]), atol=1e-12)
    traj = P.simulate(Z41, strides=2, dense_dt=1e-3)
    np.testing.assert_allclose(traj.z[2], P(P(Z41)), atol=1e-12)
    assert np.all(np.diff(traj.x[:, 0]) > -1e-12)  # the torso keeps moving forward
