"""Seed 003 (Liu & Poulakakis) reproduced: the factored map and Theorem 2, the analytic
determinant (31)/(34), the closed loops of section IV and the continuation of the
passive family. Each assertion names its reason in a comment."""
import numpy as np
import pytest

import stridemap as sm
from stridemap.studies.bounding.closed_loop import closed_loop_map, iterate, perturb_at_energy, root_locus
from stridemap.studies.bounding.determinant import flight_map_determinant, flight_time, symmetric_law
from stridemap.studies.bounding.factored import G, FactoredMap, lemma1_residual
from tests.reference import scipy_models as ref

TIGHT = dict(rtol=1e-12, atol=1e-12)
MODEL = sm.models.Bounding()

# (speed, (gamma_a, gamma_p)): the gaits of gamma_a = 0.2 at 1.0-1.3 m/s (touchdown pitch
# -0.023 rad, pitch amplitude 0.15-0.31 rad), and the level-touchdown gaits of the
# gamma_p = 0.26 slice (touchdown pitch -0.006 and -0.009 rad, amplitude 0.38-0.40 rad)
# where (32)-(33) stabilises.
GAMMA02 = [(1.0, (0.2, 0.2063)), (1.2, (0.2, 0.26)), (1.3, (0.2, 0.2796))]
LEVEL_TD = (1.2, (0.165, 0.26))
FIG7 = (1.24, (0.172, 0.26))


@pytest.fixture(scope="module")
def gaits():
    out = {}
    for v, td in GAMMA02 + [LEVEL_TD, FIG7]:
        out[(v, td)] = sm.find_gait(MODEL, v, td, tol=1e-10, **TIGHT)
    return out


def posterior_liftoff_state(g):
    ev = [e for e in g.events if e["guard"] == "liftoff_posterior"][0]
    return np.array(ev["x"][1:])


# --- Theorem 2, Lemma 1, Theorem 1 ------------------------------------------------
def test_passive_gaits_are_symmetric(gaits):
    # eq. (16): G z_plo = z at every passive gait found (to integration accuracy)
    for g in gaits.values():
        assert g.symmetry_residual < 1e-8
        assert g.liftoff[0] == pytest.approx(-g.touchdown[1], abs=1e-8)   # (25)
        assert g.liftoff[1] == pytest.approx(-g.touchdown[0], abs=1e-8)


@pytest.mark.parametrize("key", [GAMMA02[1], LEVEL_TD])
def test_theorem2_involution_holds_under_25(gaits, key):
    g = gaits[key]
    F = FactoredMap(g)
    rng = np.random.default_rng(3)
    for _ in range(4):
        # a neighbourhood of the fixed point, inside the touchdown set
        z = g.z + rng.uniform(-1, 1, 5) * np.array([2e-4, 2e-3, 5e-3, 5e-3, 2e-2])
        assert F.involution_residual(z) < 1e-8          # eq. (24)


def test_theorem2_fails_when_25_is_violated(gaits):
    g = gaits[GAMMA02[1]]
    # hold gamma_p 0.01 rad off -gamma_a_lo: P1 is no longer an involution
    F = FactoredMap(g, posterior=g.touchdown[1] + 0.01)
    assert F.involution_residual(g.z) > 1e-3


def test_factors_compose_to_the_return_map(gaits):
    g = gaits[LEVEL_TD]
    for c in (0.0, 0.6):
        F = FactoredMap(g, c)
        P = sm.ReturnMap(MODEL, sm.policies.SymmetricTouchdown(g, c), **TIGHT)
        z = g.z + np.array([1e-4, -1e-3, 2e-3, 1e-3, 1e-2])
        z1, J = F.jacobian(z)
        z2, J2 = P.jacobian(z)
        # the same stride, cut at the posterior liftoff: equal to integration accuracy
        assert np.max(np.abs(z1 - z2)) < 1e-9
        assert np.max(np.abs(J - J2)) < 1e-7


def test_flight_factor_jacobian_with_the_law_against_finite_differences(gaits):
    g = gaits[LEVEL_TD]
    F = FactoredMap(g, 0.7)
    w = F.P1(g.z) + np.array([1e-3, 2e-3, 0.0, -5e-3, 3e-2])
    _, J = F.P2_jacobian(w)
    Jfd = np.zeros((5, 5))
    for i in range(5):
        h = 1e-6
        e = np.zeros(5)
        e[i] = h
        Jfd[:, i] = (F.P2(w + e) - F.P2(w - e)) / (2 * h)
    # central differences at h = 1e-6 of a map computed to 1e-12: error ~ 1e-6
    assert np.max(np.abs(J - Jfd)) < 1e-5 * max(1.0, np.max(np.abs(J)))


def test_theorem1_det_of_P1_is_unit_at_the_fixed_point(gaits):
    for key in [GAMMA02[0], LEVEL_TD]:
        g = gaits[key]
        _, J1 = FactoredMap(g).P1_jacobian(g.z)
        assert abs(abs(np.linalg.det(J1)) - 1.0) < 1e-8   # Theorem 1 (P1 an involution)


def test_lemma1_time_reversal_of_the_stance_flows(gaits):
    g = gaits[GAMMA02[1]]
    res, t_sp, t_sa = lemma1_residual(g)
    # eq. (26) on [0, T_sp], two different scipy integrators at rtol 1e-12
    assert res < 1e-8
    assert t_sp == pytest.approx(t_sa, abs=1e-9)          # T_sp(x0) = T_sa(G^ x0)
    # and the stance time equals the one of the core's stride
    ev = {e["guard"]: e for e in g.events}
    assert t_sp == pytest.approx(ev["liftoff_posterior"]["time"] - ev["touchdown_posterior"]["time"],
                                 abs=1e-8)


# --- the analytic determinant -------------------------------------------------------
C_VALUES = (-1.2, -0.5, 0.1, 0.5, 1.0)


@pytest.mark.parametrize("key", GAMMA02 + [LEVEL_TD])
def test_analytic_determinant_equals_the_full_map(gaits, key):
    g = gaits[key]
    w0 = posterior_liftoff_state(g)
    for c in C_VALUES:
        law = symmetric_law(MODEL, g.touchdown[0], g.liftoff[1], c)
        d_analytic = flight_map_determinant(MODEL, w0, law)[0]
        P = sm.ReturnMap(MODEL, sm.policies.SymmetricTouchdown(g, c), **TIGHT)
        d_numeric = np.linalg.det(P.jacobian(g.z)[1])
        assert abs(abs(d_analytic) - abs(d_numeric)) < 1e-8     # (31) = det DP at z_bar
        assert abs(abs(d_numeric) - abs(c)) < 1e-8              # (34)


def test_analytic_determinant_off_the_fixed_point(gaits):
    # (31) holds for any flight state and law, not only at symmetric gaits: compare
    # with the exact Jacobian of the flight factor at a generic state.
    g = gaits[GAMMA02[0]]
    F = FactoredMap(g, 0.7)
    w = F.P1(g.z) + np.array([1e-3, 2e-3, 0.0, 1e-2, 5e-2])
    law = symmetric_law(MODEL, g.touchdown[0], g.liftoff[1], 0.7)
    d = flight_map_determinant(MODEL, G @ w, law)[0]
    assert d == pytest.approx(np.linalg.det(F.P2_jacobian(w)[1]), abs=1e-9)
    # a constant angle: the flight lands on a level set, det = 0 (Delta_1 = 0)
    assert flight_map_determinant(MODEL, G @ w, 0.2)[0] == 0.0


def test_flight_time_solves_29(gaits):
    g = gaits[GAMMA02[1]]
    w0 = posterior_liftoff_state(g)
    T = flight_time(MODEL, w0, g.touchdown[0])
    ev = {e["guard"]: e for e in g.events}
    assert T == pytest.approx(g.period - ev["liftoff_posterior"]["time"], abs=1e-9)


# --- the closed loop (32)-(33): root locus, Fig 5, Fig 6 ----------------------------------
def _scipy_closed_loop(g, c):
    """The closed-loop map under (32)-(33) from the scipy reference: gamma_p is the
    negated anterior liftoff angle of the same stride, gamma_a follows (33) from its
    posterior liftoff angle (each angle is first used after the event that sets it)."""
    ga_bar, gp_lo_bar = g.touchdown[0], g.liftoff[1]

    def P(z):
        _, i1 = ref.bounding_return_map(z, ga_bar, g.touchdown[1], return_info=True)
        gp = -i1["gamma_a_lo"]
        _, i2 = ref.bounding_return_map(z, ga_bar, gp, return_info=True)
        ga = ga_bar + c * (gp_lo_bar - i2["gamma_p_lo"])
        return ref.bounding_return_map(z, ga, gp)

    return P


def _fd_jacobian(P, z, h=1e-6):
    J = np.zeros((5, 5))
    for i in range(5):
        e = np.zeros(5)
        e[i] = h
        J[:, i] = (P(z + e) - P(z - e)) / (2 * h)
    return J


@pytest.mark.parametrize("key", GAMMA02)
def test_gamma02_gaits_are_not_stabilised_by_any_c(gaits, key):
    g = gaits[key]
    rl = root_locus(g, np.linspace(-1.5, 1.5, 61))
    assert rl.affinity_error < 1e-8              # DP(c) is affine in c (exact Jacobians)
    assert np.all(np.abs(rl.abs_det - np.abs(rl.c)) < 1e-8)      # (34) along the locus
    # no c stabilises: for |c| < 1 a complex pair stays outside the unit circle, for
    # |c| > 1 a real eigenvalue does (|det| = |c| > 1 forces one outside)
    assert np.all(rl.spectral_radius > 1.0 - 1e-9)
    for c, w in zip(rl.c, rl.nontrivial):
        pair = w[np.abs(w.imag) > 1e-6]
        real = w[np.abs(w.imag) <= 1e-6]
        if abs(c) < 1 - 1e-9:
            assert len(pair) == 2 and np.all(np.abs(pair) > 1.0 + 1e-3)
        elif abs(c) > 1 + 1e-9:
            assert np.max(np.abs(real)) > 1.0


def test_gamma02_result_checked_on_the_scipy_reference(gaits):
    g = gaits[GAMMA02[1]]
    for c in (-0.5, 0.5):
        J = _fd_jacobian(_scipy_closed_loop(g, c), g.z)
        w = np.linalg.eigvals(J)
        w_core = np.linalg.eigvals(sm.studies.bounding.closed_loop.closed_loop_jacobian(g, c, **TIGHT))
        # independent model, integrator and derivative: moduli agree to FD accuracy
        assert np.sort(np.abs(w)) == pytest.approx(np.sort(np.abs(w_core)), abs=2e-4)
        pair = w[np.abs(w.imag) > 1e-3]
        assert len(pair) == 2 and np.all(np.abs(pair) > 1.0 + 1e-3)   # outside, beyond FD error


def test_level_touchdown_gait_is_stabilised_within_the_energy_level(gaits):
    g = gaits[LEVEL_TD]
    c = np.linspace(-1.5, 1.5, 61)
    rl = root_locus(g, c)
    inside = np.abs(c) < 1.0 - 1e-9
    assert np.all(rl.spectral_radius[inside] < 1.0)         # every |c| < 1 stabilises
    assert np.all(rl.spectral_radius[np.abs(c) > 1.0 + 1e-9] > 1.0)  # Fig 6: |c| > 1 unstable
    # two eigenvalues stay at 1 for every c (energy, the family of symmetric gaits);
    # at c = 1 exactly a third joins them (the correction (33) then vanishes on a
    # whole family of neighbouring gaits)
    for ci, w in zip(c, rl.eigenvalues):
        assert np.sum(np.abs(w - 1.0) < 1e-6) == (3 if abs(ci - 1) < 1e-9 else 2)


def test_fig5_discrete_evolution(gaits):
    g = gaits[LEVEL_TD]
    dev = {}
    for c in (0.5, 1.0, 1.2):
        P = closed_loop_map(g, c)
        z0 = perturb_at_energy(P, g.z, [0.0, 0.0, 0.0, 0.01, 0.0])
        assert P.energy(z0) == pytest.approx(g.energy, abs=1e-9)   # energy-preserving
        Z, err = iterate(P, z0, 100)
        dev[c] = (np.max(np.abs(Z - g.z), axis=1), err)
    d, err = dev[0.5]
    assert err is None and d[-1] < 0.01 and d[-10:].max() < 0.3 * d[20:30].max()   # converges
    d, err = dev[1.0]
    assert err is None and 0.005 < d[-20:].max() < 0.5      # neither converges nor diverges
    d, err = dev[1.2]
    assert err is not None or d.max() > 0.5                  # diverges (and falls)


# --- the combined controller of section IV-B, Fig 7 ---------------------------------------
def test_energy_controller_eigenvalue(gaits):
    g = gaits[FIG7]
    for K in (0.1, 0.3):
        w = np.linalg.eigvals(sm.studies.bounding.closed_loop.closed_loop_jacobian(g, 0.1, K, 0.0, **TIGHT))
        # (35) removes a fraction K of the energy error in each of the two stances
        assert np.min(np.abs(w - (1 - K) ** 2)) < 1e-6


def test_fig7_combined_controller(gaits):
    g = gaits[FIG7]
    w = np.linalg.eigvals(sm.studies.bounding.closed_loop.closed_loop_jacobian(g, 0.1, 0.1, -0.05, **TIGHT))
    assert np.max(np.abs(w)) < 0.96                       # stable: dominant |lambda| = 0.950
    # (36) as printed (K_vel = +0.05) pushes the family's unit eigenvalue out
    w_seed = np.linalg.eigvals(sm.studies.bounding.closed_loop.closed_loop_jacobian(g, 0.1, 0.1, 0.05, **TIGHT))
    assert np.max(np.abs(w_seed)) > 1.2
    P = closed_loop_map(g, 0.1, 0.1, -0.05)
    z0 = g.z + np.array([0, 0, 0.08, 0, 0])
    Z, err = iterate(P, z0, 150)
    assert err is None
    assert abs(Z[-1, 2] - g.z[2]) < 1e-3                  # xd back to nominal
    assert abs(P.energy(Z[-1]) - g.energy) < 1e-3         # and the energy (J)


# --- continuation ----------------------------------------------------------------------
@pytest.fixture(scope="module")
def family(gaits):
    return sm.continue_family(gaits[GAMMA02[1]], "touchdown_posterior", direction=-1,
                              max_points=60, step=0.01, max_step=0.05)


def test_family_stays_on_fixed_points(family):
    assert len(family) == 60
    assert np.all(family.residual < 1e-9)
    assert np.all(family.symmetry_residual < 1e-8)
    assert np.all(np.abs(family.speed - 1.2) < 1e-10)      # the held speed
    # re-evaluate a few points with a fresh map
    for i in (5, 30, 59):
        g = family.gaits[i]
        P = sm.ReturnMap(MODEL, sm.policies.FixedTouchdown(anterior=0.2, posterior=g.touchdown[1]),
                         **TIGHT)
        assert np.max(np.abs(P(g.z) - g.z)) < 1e-9


def test_family_fold(family):
    assert len(family.folds) == 1
    f = family.folds[0]
    # the fold is the minimum of gamma_p along the curve, where d gamma_p / ds changes sign
    assert f["parameter"] == pytest.approx(family.values.min(), abs=2e-4)
    i = f["index"]
    assert family.slope[i] * family.slope[i + 1] < 0


def test_family_stability_changes_agree_with_eigenvalues(family):
    assert len(family.stability_changes) >= 1
    for ch in family.stability_changes:
        i = ch["index"]
        a, b = family.nontrivial[i], family.nontrivial[i + 1]
        na, nb = (int(np.sum(np.abs(w) > 1 + 1e-9)) for w in (a, b))
        assert (na, nb) == ch["outside"] and na != nb
        # the named kind is the kind of an eigenvalue crossing between the two points
        x, y = ch["eigenvalues"]
        assert (abs(x) - 1) * (abs(y) - 1) < 0
        if ch["kind"] == "complex pair":
            assert abs(x.imag) > 1e-7 or abs(y.imag) > 1e-7
        else:
            s = 1 if ch["kind"] == "real +1" else -1
            assert min(abs(x - s), abs(y - s)) < 0.2
    # no change reported where the counts agree
    reported = {c["index"] for c in family.stability_changes}
    for i in range(len(family) - 1):
        if i not in reported:
            assert (np.sum(np.abs(family.nontrivial[i]) > 1 + 1e-9)
                    == np.sum(np.abs(family.nontrivial[i + 1]) > 1 + 1e-9))


def test_speed_continuation_in_energy_agrees(gaits):
    g = gaits[GAMMA02[1]]
    fs = sm.continue_family(g, "speed", direction=1, max_points=8, step=0.01)
    fe = sm.continue_family(g, "energy", direction=1, max_points=8, step=0.01)
    # the same slice (angles held), parametrised differently: energy grows with speed
    assert np.all(np.diff(fs.energy) > 0) and np.all(np.diff(fe.speed) > 0)
    # the parameter of the energy trace is the total energy at anterior touchdown, in closed
    # form m g y + m (xd^2 + yd^2) / 2 + J thetad^2 / 2 (anterior leg at rest length, posterior
    # leg in the air), to rounding
    q = sm.models.parameters(g.model)
    y, xd, yd, thd = fe.z[:, 0], fe.z[:, 2], fe.z[:, 3], fe.z[:, 4]
    E = q["mass"] * q["gravity"] * y + 0.5 * q["mass"] * (xd**2 + yd**2) + 0.5 * q["inertia"] * thd**2
    np.testing.assert_allclose(fe.values, E, rtol=1e-13)


def test_stiffness_continuation(gaits):
    g = gaits[GAMMA02[1]]
    f = sm.continue_family(g, "stiffness", direction=-1, max_points=6, step=0.01)
    assert np.all(np.diff(f.values) < 0) and np.all(f.residual < 1e-9)
    assert np.all(np.abs(f.speed - 1.2) < 1e-10)


def test_continuation_rejects_bad_input(gaits):
    g = gaits[GAMMA02[1]]
    with pytest.raises(ValueError, match="parameter"):
        sm.continue_family(g, "colour")
    with pytest.raises(ValueError, match="direction"):
        sm.continue_family(g, "speed", direction=0)
    with pytest.raises(ValueError, match="span"):
        sm.continue_family(g, "speed", span=(2.0, 1.0))
    with pytest.raises(TypeError, match="gait"):
        sm.continue_family(g.z, "speed")


def test_factored_map_refuses_strides_with_double_stance(gaits):
    # near the level-touchdown gait (second flight of a few ms) this perturbation gives a
    # double stance, outside Theorem 2's domain: a typed error, not a wrong number
    g = gaits[LEVEL_TD]
    z = g.z + np.array([2e-4, 1e-3, 5e-3, 5e-3, 2e-2])
    F = FactoredMap(g)
    assert "double_stance" in F.first.evaluate(z).phases
    with pytest.raises(sm.ConstraintViolationError, match="double"):
        F.P1(z)
