"""Seed 000 (Cherouvim & Papadopoulos): the pronking model, its pitch controller and the
body-inertia design rule. The model's derivatives are checked against finite differences
in C++ (tests/cpp/test_derivatives.cpp, tests/cpp/test_pronking.cpp); here: the design
rule, the seed's formulas against our derivations, the small-angle pitch dynamics (14)
against the full stance model, a0 and a1 against scipy, the stability of the controlled
pronk, speed tracking and the scenarios of Figs 4-7."""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import stridemap as sm
from stridemap import _core
from stridemap.studies.pronking import scenarios as ps

P_ = sm.models.Pronking().parameters
I_B, D, K, B, L = (P_[n] for n in ("body_inertia", "half_hip_spacing", "stiffness", "damping", "leg_length"))


# --- design rule (25)-(28) ------------------------------------------------------------

def test_design_inertia_is_081_for_section_v():
    # Section V: k = 14 kN/m, m = 13 kg, b = 20 N s/m, d = 0.25 m -> I_b = 0.81 kg m^2.
    assert round(sm.models.Pronking.design_inertia(14000, 13, 20, 0.25), 2) == 0.81


@pytest.mark.parametrize("k, m, b, d", [(14000, 13, 20, 0.25), (7000, 13, 20, 0.25), (5000, 20, 60, 0.3),
                                        (20000, 8, 0, 0.2)])
def test_design_inertia_equals_28_and_puts_omega_t_at_pi(k, m, b, d):
    Ib = sm.models.Pronking.design_inertia(k, m, b, d)
    eq28 = (1 + math.sqrt(1 - 2 * b * b / (m * k))) * m * d * d / 2
    assert Ib == pytest.approx(eq28, rel=1e-12)
    # (25) with n = 1: omega of (16) times T_st = pi sqrt(m / 2k) (the corrected (27)).
    omega = math.sqrt(-b * b * d ** 4 + 2 * d * d * Ib * k) / Ib
    assert omega * math.pi * math.sqrt(m / (2 * k)) == pytest.approx(math.pi, rel=1e-12)


def test_printed_26_is_the_n2_equation_not_28():
    # The seed's (26) as printed, with (27) corrected: it solves omega T = 2 pi (n = 2),
    # and its value is not (28) (documented as garbled in the code).
    k, m, b, d = 14000, 13, 20, 0.25
    T = math.pi * math.sqrt(m / (2 * k))
    printed = (d * d * k * T * T - math.sqrt(-4 * b * b * d ** 4 * math.pi ** 2 * T * T + d ** 4 * k * k * T ** 4)) / (4 * math.pi ** 2)
    omega = math.sqrt(-b * b * d ** 4 + 2 * d * d * printed * k) / printed
    assert omega * T == pytest.approx(2 * math.pi, rel=1e-9)
    assert abs(printed - sm.models.Pronking.design_inertia(k, m, b, d)) > 0.5


@pytest.mark.parametrize("args, name", [((-1, 13, 20, 0.25), "stiffness"), ((14000, 0, 20, 0.25), "mass"),
                                        ((14000, 13, -1, 0.25), "damping"), ((14000, 13, 20, float("nan")), "half_hip_spacing"),
                                        ((14000, 13, 1000, 0.25), "damping")])
def test_design_inertia_rejects_bad_input_naming_it(args, name):
    with pytest.raises(ValueError, match=name):
        sm.models.Pronking.design_inertia(*args)


# --- angular momentum coefficients (4)-(5) ----------------------------------------------

@pytest.mark.parametrize("th, gb, gf", [(0.0, 0.1, 0.1), (0.05, 0.2, -0.1), (-0.1, -0.3, 0.25)])
def test_D1_D3_equal_the_seed_and_D2_is_D1_mirrored(th, gb, gf):
    m = sm.models.Pronking()
    p = m.initial_p()
    ml, Il, l1 = P_["leg_mass"], P_["leg_inertia"], P_["leg_com"]
    M = P_["body_mass"] + 2 * ml
    D1, D2, D3 = m.angular_momentum_coefficients(th, gb, gf, p)
    seed_D1 = (Il * M ** 2 + l1 ** 2 * ml * M * (M - ml) - l1 ** 2 * ml ** 2 * M * math.cos(gb - gf)
               - D * l1 * M ** 2 * ml * math.sin(gb - th)) / M ** 2
    seed_D3 = I_B + 2 * D * D * ml - D * l1 * ml * math.sin(gb - th) + D * l1 * ml * math.sin(gf - th)
    assert D1 == pytest.approx(seed_D1, rel=1e-14)
    assert D3 == pytest.approx(seed_D3, rel=1e-14)
    # D2 is D1 with the legs exchanged: swapping gb and gf and mirroring the hip (s -> -s).
    mirrored = seed_D1 + D * l1 * ml * math.sin(gb - th) + D * l1 * ml * math.sin(gf - th)
    assert D2 == pytest.approx(mirrored, rel=1e-14)
    # H from its definition equals D1 gbd + D2 gfd + D3 thd (legs on their air trajectories).
    x = np.array([0.0, 0.3, th, 0.8, 0.1, 0.4, 0.01, 0.02])
    p[m.internal_index("touchdown_back")] = gb + 0.1
    p[m.internal_index("touchdown_front")] = gf + 0.1
    p[m.internal_index("swing_angle_back")] = gb - 0.05
    p[m.internal_index("swing_angle_front")] = gf - 0.05
    p[m.internal_index("swing_rate_back")] = -3.0
    p[m.internal_index("swing_rate_front")] = -2.0
    (g1, r1), (g2, r2) = m.air_leg_angle("back", x, p), m.air_leg_angle("front", x, p)
    E1, E2, E3 = m.angular_momentum_coefficients(th, g1, g2, p)
    assert m.angular_momentum(x, p) == pytest.approx(E1 * r1 + E2 * r2 + E3 * x[5], rel=1e-13)


# --- small-angle pitch dynamics (14) against the full stance (1)-(3) -----------------------

def _double_stance_state(eps):
    """A double-stance state whose angles, rates, compression and torques are O(eps)."""
    m = sm.models.Pronking()
    p = m.initial_p()
    th, gb, gf = 0.5 * eps, eps, 0.6 * eps
    y = L * (1 - 0.1 * eps)
    x = np.array([0.0, y, th, 0.0, eps, eps, 0.1, 0.1])
    for s, g, slot in ((-1, gb, "toe_back"), (1, gf, "toe_front")):
        hx, hy = s * D * math.cos(th), y + s * D * math.sin(th)
        p[m.internal_index(slot)] = hx + hy * math.tan(g)
    tau = 2.0 * eps
    p[m.internal_index("torque_back")] = p[m.internal_index("torque_front")] = tau
    return m, x, p, th, gb, gf, tau


def _pitch_error(eps):
    """(I thdd_full - rhs of (10)/(14), the dropped torque lever-arm term, size of rhs)."""
    m, x, p, th, gb, gf, tau = _double_stance_state(eps)
    f = np.array(m.vector_field(m.phase_index("double_stance"), x, p))
    # (10), i.e. (14) before substituting (11): I thdd = -2 d^2 k th - 2 b d^2 thd
    # - k L d (cos gb - cos gf) - tau_b - tau_f.
    rhs = -2 * D * D * K * th - 2 * B * D * D * x[5] - K * L * D * (math.cos(gb) - math.cos(gf)) - 2 * tau
    # The hip torques also act through the ground force tau / l normal to each leg, whose
    # moment about the CoM, -s d sin(gamma - theta) tau / l, (14) drops: d tau (gb - gf) / L
    # to leading order, a product of two small quantities.
    lever = D * tau * (gb - gf) / L
    return I_B * f[5] - rhs, lever, abs(rhs)


def test_small_angle_pitch_dynamics_match_the_full_stance_to_the_predicted_order():
    # With the angles, compression, rates and torques all O(eps) (and xd = 0) the terms
    # of (10)/(14) are O(eps); what they drop is O(eps^2): the torques' lever arm (above)
    # and O(eps^3): the rest (cos(gamma - theta) on the spring force, leg lengths to
    # second order in the angles). Bound: |I thdd_full - rhs_14| <= |d tau gamma_dif / L|
    # + C eps^3, and the remainder after the lever-arm term is eps^3 times a constant
    # (C = -222 N m here, converging as eps -> 0).
    rem = [(e, (_pitch_error(e)[0] - _pitch_error(e)[1]) / e ** 3) for e in (0.02, 0.01, 0.005, 0.0025)]
    for (_, a), (_, b) in zip(rem, rem[1:]):
        assert a == pytest.approx(b, rel=0.02)
    err, lever, size = _pitch_error(0.01)
    assert abs(err) <= abs(lever) + 250 * 0.01 ** 3
    assert abs(err) / size < 0.01 ** 2   # relative error O(eps^2) (measured 1.6e-5 at eps = 0.01)


# --- a0, a1 of (17) ---------------------------------------------------------------------

def _integrate_14(th0, thd0, tau_sum, xd, gsum, S, T):
    def f(t, y):
        return [y[1], (2 * K * L * D * math.sin(gsum / 2 - xd * t / L) * S - tau_sum
                       - 2 * D * D * B * y[1] - 2 * D * D * K * y[0]) / I_B]
    return solve_ivp(f, (0, T), [th0, thd0], method="DOP853", rtol=1e-13, atol=1e-15).y[1, -1]


@pytest.mark.parametrize("th0, thd0, tau_sum, xd, gsum, T", [
    (0.0, 0.0, -5.0, 0.8, 0.3, 0.0677), (0.02, -0.3, -3.0, 0.9, 0.3, 0.08), (-0.01, 0.5, 2.0, 1.3, 0.5, 0.072)])
def test_pitch_coefficients_equal_direct_integration_of_14(th0, thd0, tau_sum, xd, gsum, T):
    a0, a1 = _core.PronkPitchControl.pitch_coefficients(th0, thd0, tau_sum, xd, gsum, T, I_B, D, K, B, L)
    # scipy DOP853 at rtol 1e-13: its error is far below the 1e-10 asked.
    assert a0 == pytest.approx(_integrate_14(th0, thd0, tau_sum, xd, gsum, 0.0, T), abs=1e-10 * (1 + abs(a0)))
    assert a1 == pytest.approx(_integrate_14(0.0, 0.0, 0.0, xd, gsum, 1.0, T), abs=1e-10 * (1 + abs(a1)))
    S = math.sin(math.radians(3))
    assert a0 + a1 * S == pytest.approx(_integrate_14(th0, thd0, tau_sum, xd, gsum, S, T), abs=1e-10 * (1 + abs(a0)))
    # The legible parts of the Appendix: (A3) for a0, (23) in steady state, and the
    # denominator of (A1)-(A4), (15).
    r = math.sqrt(-B * B * D ** 4 + 2 * D * D * I_B * K)
    w = r / I_B
    A3 = math.exp(-B * D * D * T / I_B) / r * (math.cos(w * T) * r * thd0 - (B * D * D * thd0 + 2 * D * D * K * th0 + tau_sum) * math.sin(w * T))
    assert a0 == pytest.approx(A3, rel=1e-12)
    a0ss, _ = _core.PronkPitchControl.pitch_coefficients(0, 0, tau_sum, xd, gsum, T, I_B, D, K, B, L)
    assert a0ss == pytest.approx(-math.exp(-B * D * D * T / I_B) / r * tau_sum * math.sin(w * T), rel=1e-12)


def test_particular_part_of_15_matches_the_forced_response():
    # (15): the forced part of thetad is -(2 b d^2 L xd) 2 d k L^2 xd S / den * ((2 d^2 k L^2 -
    # I xd^2) / (2 b d^2 L xd) cos(phi) - sin(phi)), den = -4 d^2 I k L^2 xd^2 + I^2 xd^4 +
    # 4 d^4 (k^2 L^4 + b^2 L^2 xd^2). Its rate after the free response has decayed is what
    # a1 approaches for long T; check the identity on the particular solution itself:
    # a1(T) - free part = particular rate at T.
    xd, gsum, S = 0.9, 0.3, 1.0
    den = -4 * D * D * I_B * K * L * L * xd ** 2 + I_B ** 2 * xd ** 4 + 4 * D ** 4 * (K * K * L ** 4 + B * B * L * L * xd * xd)
    def part15(t):
        phi = gsum / 2 - xd * t / L
        return -(2 * B * D * D * L * xd) * 2 * D * K * L * L * xd * S / den * (
            (2 * D * D * K * L * L - I_B * xd ** 2) / (2 * B * D * D * L * xd) * math.cos(phi) - math.sin(phi))
    # Integrate (14) from the particular solution's own initial state: it stays on it.
    h = 1e-7
    th_p0 = -_integrate_thp(xd, gsum, den)
    thd_p0 = part15(0.0)
    T = 0.07
    assert _integrate_14(th_p0, thd_p0, 0.0, xd, gsum, S, T) == pytest.approx(part15(T), rel=1e-9, abs=1e-11)


def _integrate_thp(xd, gsum, den):
    """-theta_p(0) of the particular solution P cos(phi) + Q sin(phi) of (14) for S = 1."""
    Om, F, c, kap = xd / L, 2 * K * L * D, 2 * D * D * B, 2 * D * D * K
    Dk = kap - I_B * Om ** 2
    N = Dk * Dk + c * c * Om * Om
    assert N * L ** 4 == pytest.approx(den, rel=1e-12)   # the seed's denominator
    Pc, Qc = F * c * Om / N, F * Dk / N
    return -(Pc * math.cos(gsum / 2) + Qc * math.sin(gsum / 2))


# --- the controlled pronk ---------------------------------------------------------------

@pytest.fixture(scope="module")
def steady():
    return ps.steady_gait(sm.models.Pronking(), sm.policies.PronkPitchControl(0.8, 0.29),
                          [0.29, 0, 0.8, 0, 0.15, 0.15], strides=150)


def test_controlled_pronk_has_a_stable_fixed_point(steady):
    z, eig, P = steady
    assert np.max(np.abs(P(z) - z)) < 1e-8
    # The exact Jacobian's eigenvalues: all inside the unit circle (measured 0.49).
    assert np.max(np.abs(eig)) < 0.6
    assert abs(math.degrees(z[1])) < 2.0 and abs(math.degrees(z[4] - z[5])) < 10.0


def test_simultaneous_touchdown_enters_double_stance():
    P = sm.ReturnMap(sm.models.Pronking(), None)
    s = P.evaluate([0.29, 0.0, 0.8, 0.0, 0.12, 0.12])
    assert s.phases[:3] == ["flight", "stance_back", "double_stance"]
    # Equal as floats by construction, not by rounding luck: a guard within guard_tol of
    # zero when its phase is entered fires at the entry time itself (simulator.hpp).
    assert s.events[1]["time"] == s.events[2]["time"]


@pytest.mark.parametrize("v", [0.6, 0.8, 1.0])
def test_forward_speed_tracks_a_constant_command(v):
    r = ps.run_scenario(sm.models.Pronking(), np.full(50, v), speed_integral_gain=0.3)
    assert not r.fell
    assert np.max(np.abs(r.z[-10:, 2] - v)) < 0.05


def test_scenario_k14_reduced_speed_range_meets_the_seed_bounds():
    # 0.6 -> 1.0 m/s, 64 strides: no fall, apex pitch within 2 deg, |gamma_dif| <= 10 deg,
    # speed within 0.05 m/s of the command at steady state (8 strides after each step).
    r = ps.run_scenario(sm.models.Pronking(stiffness=14000.0), ps.speed_profile(0.6, 1.0), speed_integral_gain=0.3)
    s = r.summary()
    assert s["strides"] >= 60 and not s["fell"]
    assert s["max_abs_apex_pitch_deg"] <= 2.0
    assert s["max_abs_gamma_dif_deg"] <= 10.0 + 1e-9
    assert s["max_steady_speed_error_m_s"] <= 0.05


class SeedBoundNotMet(AssertionError):
    """The seed's bound is not met (the expected failure of a strict xfail); any other
    failed assertion in the same test is a real failure."""


@pytest.mark.xfail(strict=True, raises=SeedBoundNotMet,
                   reason="seed disagreement: over the full 0.35-1.3 m/s range our model under the seed's law "
                          "(15)-(21) exceeds 2 deg of apex pitch (k = 14 kN/m) or falls (k = 7 kN/m); the tuned "
                          "leg-positioning law meets the bounds (test_pronk_tuning.py); see docs/pronking.md")
@pytest.mark.parametrize("k", [14000.0, 7000.0])
def test_scenario_full_speed_range_meets_the_seed_bounds(k):
    full = ps.speed_profile(0.35, 1.3)
    r = ps.run_scenario(sm.models.Pronking(stiffness=k), full, speed_integral_gain=0.3)
    s = r.summary()
    # How far from the seed we are (docs/pronking.md), so that a further degradation fails:
    # k = 14 kN/m runs all 64 strides with 10.4 deg of apex pitch; k = 7 kN/m falls when the
    # command reaches 1.3 m/s (stride 55). The margins cover changes of the integrator's
    # rounding, not of the dynamics.
    if k == 14000.0:
        assert not s["fell"] and s["strides"] == len(full) and s["max_abs_apex_pitch_deg"] < 11.0
    else:
        assert s["fell"] and full[s["strides"]] == 1.3 and s["max_abs_apex_pitch_deg"] < 4.0
    if s["fell"] or s["max_abs_apex_pitch_deg"] > 2.0 or s["max_steady_speed_error_m_s"] > 0.05:
        raise SeedBoundNotMet(f"k = {k}: {s}")


def test_without_pitch_control_the_pronk_fails():
    # The seed: without pitch control the pronk cannot be executed. Ours: gamma_dif = 0
    # with the same speed and height law fails within a few strides.
    r = ps.run_scenario(sm.models.Pronking(), ps.speed_profile(0.35, 1.3), speed_integral_gain=0.3, pitch_control=False)
    assert r.fell and r.strides < 20


def test_ten_percent_model_error_k7_reduced_range_is_chaotic_and_falls_in_a_fraction_of_runs():
    # Fig 7: body mass, stiffness and damping overestimated by 10 % in the controller, on the
    # reduced range 0.6-1.0 m/s at k = 7 kN/m. The closed loop is chaotic: two runs 1e-14
    # apart in the initial pitch separate by a factor of about 2 per stride, so one run's
    # outcome beyond about 30 strides is set by rounding (it stayed up on one machine and
    # fell at stride 47 on another). The claim that holds on every machine is statistical:
    # over 200 initial states perturbed by 1e-9 (seeded) about a quarter fall (52/200
    # measured), none in the first 15 strides (the earliest at stride 21), and the median
    # of the peak apex pitch is about 4.3 deg.
    wrong = {"body_mass": 13 * 1.1, "stiffness": 7000 * 1.1, "damping": 22.0}
    model = sm.models.Pronking(stiffness=7000.0)
    speeds = ps.speed_profile(0.6, 1.0)
    q = dict(zip(model.parameter_names, model.parameter_values))
    g = float(np.arcsin(speeds[0] * np.pi * np.sqrt(q["body_mass"] / (2 * q["stiffness"])) / (2 * q["leg_length"])))
    z0 = np.array([0.29, 0.0, speeds[0], 0.0, g, g])

    # The chaos itself: the separation of two runs 1e-14 apart grows by more than 1e4 over
    # the first 20 strides (measured: 1.2e-13 after one stride, 1.7e-7 after 21, about 2x
    # per stride).
    a = ps.run_scenario(model, speeds[:25], z0, speed_integral_gain=0.3, controller_model=wrong)
    z1 = z0.copy()
    z1[1] += 1e-14
    b = ps.run_scenario(model, speeds[:25], z1, speed_integral_gain=0.3, controller_model=wrong)
    sep = np.max(np.abs(a.z - b.z), axis=1)
    assert sep[20] > 1e4 * sep[0], sep[::5]

    rng = np.random.default_rng(0)
    fell, first, peak = 0, len(speeds), []
    n = 200
    for _ in range(n):
        z = z0.copy()
        z[1:4] += 1e-9 * rng.standard_normal(3)
        s = ps.run_scenario(model, speeds, z, speed_integral_gain=0.3, controller_model=wrong).summary()
        if s["fell"]:
            fell += 1
            first = min(first, s["strides"])
        peak.append(s["max_abs_apex_pitch_deg"])
    # Binomial error budget: at p = 0.26 the standard deviation of the fraction over 200
    # runs is 0.031, so [0.10, 0.45] is more than 5 standard deviations either side.
    assert 0.10 <= fell / n <= 0.45, fell
    assert first > 15, first
    assert 3.5 < np.median(peak) < 5.0, np.median(peak)


# --- binding surface --------------------------------------------------------------------

def test_bad_parameters_raise_value_error_naming_them():
    with pytest.raises(ValueError, match="body_mass"):
        sm.models.Pronking(body_mass=-1.0)
    with pytest.raises(ValueError, match="damping"):
        sm.models.Pronking(damping=float("nan"))
    with pytest.raises(TypeError, match="unknown"):
        sm.models.Pronking(mass=3.0)
    with pytest.raises(ValueError, match="apex_height"):
        sm.ReturnMap(sm.models.Pronking(), sm.policies.PronkPitchControl(0.8, -0.1))
    with pytest.raises(TypeError, match="Pronking"):
        sm.ReturnMap(sm.models.Bounding(), sm.policies.PronkPitchControl())


def test_lift_rejects_toes_below_ground():
    P = sm.ReturnMap(sm.models.Pronking(), None)
    with pytest.raises(sm.InvalidStateError):
        P([0.2, 0.0, 0.8, 0.0, 0.1, 0.1])


def test_mass_form_switch_changes_only_the_stance():
    a, b = sm.models.Pronking(), sm.models.Pronking(seed_mass_form=False)
    assert a.seed_mass_form and not b.seed_mass_form
    x = np.array([0.0, 0.23, 0.0, 0.8, -0.3, 0.0, 0.1, 0.1])
    p = a.initial_p()
    p[a.internal_index("toe_back")], p[a.internal_index("toe_front")] = -0.25, 0.25
    fa = np.array(a.vector_field(a.phase_index("double_stance"), x, p))
    fb = np.array(b.vector_field(b.phase_index("double_stance"), x, p))
    m_b, m = P_["body_mass"], P_["body_mass"] + 2 * P_["leg_mass"]
    # The same leg forces: m_b ydd (seed form) + m g = m ydd (lumped form) + m g.
    assert fa[4] != pytest.approx(fb[4], rel=1e-3)
    Fy = m_b * fa[4] + m * P_["gravity"]
    assert m * fb[4] + m * P_["gravity"] == pytest.approx(Fy, rel=1e-12)
    fa_f = np.array(a.vector_field(a.phase_index("flight"), x, p))
    fb_f = np.array(b.vector_field(b.phase_index("flight"), x, p))
    assert np.array_equal(fa_f, fb_f)


@pytest.mark.parametrize("z", [[np.nan, 0, 0.8, 0, 0.1, 0.1], [0.29, np.inf, 0.8, 0, 0.1, 0.1]])
def test_non_finite_section_states_raise_value_error(z):
    P = sm.ReturnMap(sm.models.Pronking(), sm.policies.PronkPitchControl())
    with pytest.raises(ValueError):
        P(z)


@pytest.mark.parametrize("z", [[0.29, 0.0, 0.8, 0.0, 2.0, 0.1], [5.0, 0.0, 0.8, 0.0, 0.1, 0.1],
                               [0.29, 1.2, -3.0, 40.0, 0.1, -0.1], [0.2, 0.0, 0.8, 0.0, 0.1, 0.1]])
def test_failing_strides_raise_typed_errors_and_batch_reports_them(z):
    # A state off the section or a stride that fails raises a StrideError subclass; the
    # batch call gives the same sample a nonzero status and a NaN row, and the good
    # sample next to it completes.
    P = sm.ReturnMap(sm.models.Pronking(), sm.policies.PronkPitchControl(), max_phase_time=2.0)
    with pytest.raises(sm.StrideError):
        P(z)
    Z1, status = P.batch(np.array([z, [0.2864, -0.0012, 0.7003, 0.0325, 0.1492, 0.1956]]), threads=1)
    assert status[0] != 0 and np.all(np.isnan(Z1[0]))
    assert status[1] == 0 and np.all(np.isfinite(Z1[1]))
