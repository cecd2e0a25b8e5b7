"""Bounding model (seed 003): symmetric gaits, energy, the controller's determinant law
(34), and the independent scipy implementation (tests/reference/scipy_models.py)."""
import numpy as np
import pytest

import stridemap as sm
from conftest import BOUNDING_TD, BOUNDING_Z, TIGHT
from fd import five_point_jacobian, relative_steps
from tests.reference import scipy_models as ref

#: Seed 003, eq. (16): the symmetry of a symmetric gait, G = diag(1, -1, 1, -1, 1) on
#: z = (y, theta, xd, yd, thetad).
G = np.array([1.0, -1.0, 1.0, -1.0, 1.0])

#: (forward speed, (gamma_a, gamma_p)) of the symmetric gaits under test.
GAITS = [(1.0, (0.20, 0.2033)), (1.2, (0.20, 0.26))]
GAIT_IDS = ["v1.0", "v1.2"]
#: find_gait at the user-facing defaults, and tight (Newton to 1e-11, integration 1e-12).
TIGHT_GAIT = dict(tol=1e-11, **TIGHT)

#: A full A -> F -> P -> F stride that is not periodic (tests/reference, STRIDE_Z).
_BP = ref.BoundingParams()
STRIDE_TD = (0.2, 0.2)
STRIDE_Z = np.array([_BP.l0 * np.cos(0.2) - _BP.L * np.sin(-0.15), -0.15, 1.2, -0.4, -3.0])

#: (touchdown angles, z): states with a complete stride, for the scipy comparisons.
STATES = [
    (BOUNDING_TD, BOUNDING_Z),
    (BOUNDING_TD, BOUNDING_Z + [2e-4, -4e-4, 2e-3, 1e-3, 5e-3]),
    (STRIDE_TD, STRIDE_Z),
]
STATE_IDS = ["fixed_point", "perturbed", "stride"]

#: Columns of alpha in the scipy parameter set (the last two are the touchdown angles).
SCIPY_NAMES = ("m", "J", "L", "l0", "k", "g")


def fixed_map(model, td, **options):
    return sm.ReturnMap(model, sm.policies.FixedTouchdown(anterior=td[0], posterior=td[1]), **options)


def scipy_map(z, alpha):
    """The scipy return map as a function of (z, alpha) with alpha laid out like
    ReturnMap.alpha_names: mass, inertia, hip_to_com, leg_length, stiffness, gravity,
    touchdown_anterior, touchdown_posterior."""
    params = ref.BoundingParams(**dict(zip(SCIPY_NAMES, alpha[:6])))
    return ref.bounding_return_map(z, alpha[6], alpha[7], params=params)


def events_by_guard(stride):
    out = {}
    for e in stride.events:
        out.setdefault(e["guard"], e)
    return out


@pytest.fixture(scope="module")
def gaits(bounding):
    """{(v, tight): Gait}, for both the default and the tight solve."""
    out = {}
    for v, td in GAITS:
        out[v, False] = sm.find_gait(bounding, forward_speed=v, touchdown=td)
        out[v, True] = sm.find_gait(bounding, forward_speed=v, touchdown=td, **TIGHT_GAIT)
    return out


# -- symmetric gaits ---------------------------------------------------------------------

@pytest.mark.parametrize("tight", [False, True], ids=["default", "tight"])
@pytest.mark.parametrize("v, td", GAITS, ids=GAIT_IDS)
def test_find_gait_returns_a_bound_at_the_requested_speed(gaits, bounding, v, td, tight):
    g = gaits[v, tight]
    assert g.touchdown == td
    # Seed equation of the search: P(z) = z with xd = v fixed (eqs 12-15 section).
    assert g.forward_speed == pytest.approx(v, abs=1e-8)
    assert g.residual <= (1e-11 if tight else 1e-8)
    P = fixed_map(bounding, td, **(TIGHT if tight else {}))
    np.testing.assert_allclose(P(g.z), g.z, atol=1e-10 if tight else 1e-8)
    # A bound: anterior stance, flight, posterior stance, flight (seed 003, Fig. 2).
    assert g.phases == ["stance_anterior", "flight", "stance_posterior", "flight"]
    # The image lies on the anterior touchdown section, y + L sin(theta) = l0 cos(gamma_a)
    # (touchdown guard, seed eq. 4), to the event location's rounding; z itself within
    # the fixed point's residual.
    z1 = P(g.z)
    assert z1[0] + 0.276 * np.sin(z1[1]) == pytest.approx(0.323 * np.cos(td[0]), abs=1e-12)
    assert g.z[0] + 0.276 * np.sin(g.z[1]) == pytest.approx(0.323 * np.cos(td[0]), abs=1e-8)


@pytest.mark.parametrize("tight", [False, True], ids=["default", "tight"])
@pytest.mark.parametrize("v, td", GAITS, ids=GAIT_IDS)
def test_symmetric_gait_swaps_touchdown_and_liftoff_angles(gaits, v, td, tight):
    g = gaits[v, tight]
    # Seed 003, symmetric gaits (consequence of eq. 16): gamma_p_td = -gamma_a_lo and
    # gamma_a_td = -gamma_p_lo. The liftoff angles inherit the gait's error: |P(z) - z|
    # <= tol times the O(1-10) sensitivity of a liftoff angle to z, so 1e-7 for the default
    # tol = 1e-8 and 1e-9 for the tight solve (tol 1e-11).
    atol = 1e-9 if tight else 1e-7
    (ga_td, gp_td), (ga_lo, gp_lo) = g.touchdown, g.liftoff
    assert gp_td == pytest.approx(-ga_lo, abs=atol)
    assert ga_td == pytest.approx(-gp_lo, abs=atol)
    # Liftoff angles: negative (seed eq. 25 convention); recomputed here from the events'
    # hip geometry, gamma = atan2(toe_x - H_x, H_y), H = C +- L (cos theta, sin theta).
    ev = events_by_guard(g.return_map.evaluate(g.z))
    for leg, sign, slot, value in (("anterior", 1.0, 10, ga_lo), ("posterior", -1.0, 11, gp_lo)):
        e = ev["liftoff_" + leg]
        x, p = e["x"], e["p"]
        hx, hy = x[0] + sign * 0.276 * np.cos(x[2]), x[1] + sign * 0.276 * np.sin(x[2])
        assert np.arctan2(p[slot] - hx, hy) == pytest.approx(value, abs=1e-14)
        assert value < 0


@pytest.mark.parametrize("tight", [False, True], ids=["default", "tight"])
@pytest.mark.parametrize("v, td", GAITS, ids=GAIT_IDS)
def test_symmetry_16_recomputed_from_the_stride_events(gaits, v, td, tight):
    g = gaits[v, tight]
    stride = g.return_map.evaluate(g.z)
    ev = events_by_guard(stride)
    # Seed 003, eq. (16): the state at posterior liftoff is G z.
    x_plo = ev["liftoff_posterior"]["x"]
    residual = np.max(np.abs(G * x_plo[1:] - g.z))
    assert g.symmetry_residual == pytest.approx(residual, abs=1e-15)
    # Same error budget as the angles above.
    assert residual <= (1e-9 if tight else 1e-7)
    # The flight between the stances is symmetric too: state at posterior touchdown =
    # G (state at anterior liftoff) (time reversal of a ballistic flight).
    np.testing.assert_allclose(G * ev["touchdown_posterior"]["x"][1:], ev["liftoff_anterior"]["x"][1:],
                               atol=1e-9 if tight else 1e-7)


@pytest.mark.parametrize("v, td", GAITS, ids=GAIT_IDS)
def test_symmetric_gait_is_level_at_the_flight_apex(bounding, v, td):
    # Consequence of (16): the flight from posterior liftoff G z to anterior touchdown z is
    # ballistic and time-symmetric, so at its apex (midpoint) the pitch theta is 0.
    g = sm.find_gait(bounding, forward_speed=v, touchdown=td, section="apex")
    assert g.return_map.coordinates == ["y", "theta", "xd", "thetad"]
    assert g.forward_speed == pytest.approx(v, abs=1e-8)
    assert g.z[1] == pytest.approx(0.0, abs=1e-8)


# -- energy ------------------------------------------------------------------------------

@pytest.mark.parametrize("td, z", STATES, ids=STATE_IDS)
def test_passive_map_conserves_energy(bounding, td, z):
    # Invariant: without hip torques the model is conservative (massless legs at rest
    # length at touchdown and liftoff, no impacts). Default rtol = 1e-10: drift ~1e-10.
    P = fixed_map(bounding, td)
    e0 = P.energy(z)
    stride = P.evaluate(z)
    assert P.energy(stride.z) == pytest.approx(e0, rel=1e-9)
    # ... and at every event of the stride (an event's x and p are those before its reset,
    # so its energy is that of the phase it ends, springs included).
    for e in stride.events:
        phase = bounding.phase_index(e["from"])
        assert bounding.energy(phase, e["x"], e["p"]) == pytest.approx(e0, rel=1e-9)
    # Independent closed form (scipy's energy of the lifted state, anterior leg at rest).
    x0, p0, phase0 = P.lift(z)
    assert phase0 == "stance_anterior"
    assert e0 == pytest.approx(ref.bounding_energy(x0, toes=(0.0, None)), rel=1e-14)


# -- the controller of seed 003 ----------------------------------------------------------

C_VALUES = (-1.2, -0.5, 0.3, 0.5, 1.0, 1.3)


@pytest.mark.parametrize("c", C_VALUES)
@pytest.mark.parametrize("v, td", GAITS, ids=GAIT_IDS)
def test_closed_loop_determinant_is_c(gaits, bounding, v, td, c):
    g = gaits[v, True]
    Pc = sm.ReturnMap(bounding, sm.policies.SymmetricTouchdown(g, c=c), **TIGHT)
    z1, A = Pc.jacobian(g.z)
    # The controller reproduces the nominal angles on the gait, so the gait is a fixed
    # point of the closed loop (to the gait's 1e-11 plus 1e-12 integration).
    np.testing.assert_allclose(z1, g.z, atol=1e-9)
    # Seed 003, eq. (34): |det DP| = |c| at a symmetric gait. DP's entries (up to ~80) are
    # exact to ~1e-10 relative at rtol 1e-12 and the gait to 1e-11; measured deviations
    # are ~1e-10 relative, 1e-7 leaves margin for the conditioning of det.
    assert abs(np.linalg.det(A)) == pytest.approx(abs(c), rel=1e-7)
    assert sm.stability(A).abs_determinant == pytest.approx(abs(c), rel=1e-7)


@pytest.mark.parametrize("c", (-1.2, 0.5))
@pytest.mark.parametrize("scale", (1e-3, 3e-3))
def test_closed_loop_applies_eqs_32_33_and_matches_scipy(gaits, bounding, c, scale):
    g = gaits[1.2, True]
    Pc = sm.ReturnMap(bounding, sm.policies.SymmetricTouchdown(g, c=c), **TIGHT)
    z = g.z + scale * np.array([0.1, -0.2, 1.0, 1.0, 5.0])
    stride = Pc.evaluate(z)
    assert stride.phases == ["stance_anterior", "flight", "stance_posterior", "flight"]
    ev = events_by_guard(stride)
    ga_lo = sm.models.Bounding.leg_angle("anterior", ev["liftoff_anterior"]["x"], ev["liftoff_anterior"]["p"])
    gp_lo = sm.models.Bounding.leg_angle("posterior", ev["liftoff_posterior"]["x"], ev["liftoff_posterior"]["p"])
    gp_td = ev["touchdown_posterior"]["p"][7]     # touchdown_posterior slot
    ga_td = stride.events[-1]["p"][6]             # touchdown_anterior slot, ending the stride
    # Seed 003, eq. (32): gamma_p_td = -gamma_a_lo; eq. (33): gamma_a_td = gamma_a_bar +
    # c (gamma_p_lo_bar - gamma_p_lo). Both are assignments: equal to rounding.
    assert gp_td == pytest.approx(-ga_lo, abs=1e-14)
    assert ga_td == pytest.approx(g.touchdown[0] + c * (g.liftoff[1] - gp_lo), abs=1e-14)
    # Independent implementation: the same stride with these angles held fixed.
    # Both integrate at 1e-12: agreement ~1e-10, asserted at the requested 1e-8.
    np.testing.assert_allclose(stride.z, ref.bounding_return_map(z, ga_td, gp_td), rtol=0, atol=1e-8)


# -- the scipy implementation ------------------------------------------------------------

def test_default_map_matches_scipy_at_the_fixed_point(bounding_map):
    # User-facing defaults (rtol = atol = 1e-10) against DOP853 at 1e-12. Error budget: the
    # global error of this stride is 30-60 rtol (measured at rtol 1e-8 to 1e-11: 5.6e-7,
    # 4.3e-8, 3.3e-9, 9.2e-11), so at most 6e-9 at the defaults, plus 1e-10 for the
    # reference; a different machine's rounding moves it by ~1e-15.
    np.testing.assert_allclose(bounding_map(BOUNDING_Z), ref.bounding_return_map(BOUNDING_Z, *BOUNDING_TD),
                               rtol=0, atol=1e-8)
    # The reference point is a fixed point of the scipy map to 1e-9
    # (tests/reference/test_scipy_models.py) and hence of stridemap's to 1e-8.
    np.testing.assert_allclose(bounding_map(BOUNDING_Z), BOUNDING_Z, atol=1e-8)


@pytest.mark.parametrize("v, td", GAITS, ids=GAIT_IDS)
def test_default_map_meets_its_error_target_on_many_states(bounding, gaits, v, td):
    # The default settings' error target is 3e-9 in P(z). 300 states around the gait:
    # (theta, xd, yd, thetad) + 1e-3 N(0, 1), y put back on the section (y + L sin theta =
    # l0 cos gamma_a; 1e-3 off it is another touchdown angle). Reference: CVODES at 1e-13, a
    # different method, within 1e-12 of heyoka in long double (benchmarks/bench_peers.py).
    # Measured: at most 2.0e-10 over 2000 such states at 1.2 m/s (benchmarks/bench_strides.py).
    par = dict(zip(bounding.parameter_names, bounding.parameter_values))
    rng = np.random.default_rng(3)
    Z = np.tile(gaits[v, True].z, (300, 1))
    Z[:, 1:] += 1e-3 * rng.standard_normal((300, 4))
    Z[:, 0] = par["leg_length"] * np.cos(td[0]) - par["hip_to_com"] * np.sin(Z[:, 1])
    Z1, status = fixed_map(bounding, td).batch(Z)
    R, status_ref = fixed_map(bounding, td, integrator="cvodes", rtol=1e-13, atol=1e-13).batch(Z)
    assert np.array_equal(status, status_ref) and np.all(status == 0)
    assert np.max(np.abs(Z1 - R)) < 3e-9


def test_the_default_integrators_stride_error_falls_with_its_tolerance(bounding):
    # The stride's error must fall as rtol = atol tighten (1e-10 ... 1e-13), against the
    # stride at 1e-14, itself within 1e-12 of the independent scipy stride at 1e-13 (scipy's
    # own error there: ~1e-12). Measured: 4.6e-11, 8.8e-12, 2.5e-12, 1.0e-12, 1.6e-13,
    # 5.7e-14, 9.8e-15. When the event states came from the 7th-order interpolant the error
    # grew from 1.8e-12 at 3e-12 to 1.2e-11 at 1e-12 (its interpolation error dominated).
    P = lambda tol: fixed_map(bounding, BOUNDING_TD, rtol=tol, atol=tol)
    ref = P(1e-14)(BOUNDING_Z)
    np.testing.assert_allclose(ref, ref_map_at(BOUNDING_Z, 1e-13), rtol=0, atol=1e-12)
    errors = [np.max(np.abs(P(tol)(BOUNDING_Z) - ref)) for tol in (1e-10, 3e-11, 1e-11, 3e-12, 1e-12, 3e-13, 1e-13)]
    assert all(b <= a for a, b in zip(errors, errors[1:])), errors
    assert errors[0] < 3e-9 and errors[4] < 1e-12, errors


def ref_map_at(z, tol):
    return ref.bounding_return_map(z, *BOUNDING_TD, rtol=tol, atol=tol)


@pytest.mark.parametrize("td, z", STATES, ids=STATE_IDS)
def test_map_matches_scipy(bounding, td, z):
    # Independent implementation, both at rtol = atol = 1e-12: the two integrations differ
    # by ~1e-11 x |DP| (|DP| <= ~80) after a stride; requested agreement 1e-8.
    P = fixed_map(bounding, td, **TIGHT)
    stride = P.evaluate(z)
    z1, info = ref.bounding_return_map(z, *td, return_info=True)
    np.testing.assert_allclose(stride.z, z1, rtol=0, atol=1e-8)
    assert stride.period == pytest.approx(info["period"], abs=1e-9)
    # Same transitions, in the same order (the C++ model also reports no-op apex events).
    short = {"liftoff_anterior": "lo_a", "touchdown_posterior": "td_p", "liftoff_posterior": "lo_p",
             "touchdown_anterior": "td_a"}
    names = [short[e["guard"]] for e in stride.events if e["guard"] != "apex"]
    assert names == [name for _, name in info["events"]]


@pytest.mark.parametrize("td, z", STATES, ids=STATE_IDS)
def test_exact_jacobian_matches_scipy_finite_differences(bounding, td, z):
    P = fixed_map(bounding, td, **TIGHT)
    z1, A = P.jacobian(z)
    # Fourth-order stencil on the scipy map, h = 1e-5 (relative): truncation O(h^4) is
    # negligible (plain central differences show a clean h^2 law, ~3e-5 at h = 1e-5);
    # the reference's integration noise delta ~ 1e-12 |P| (|P| ~ 5) contributes
    # ~1.5 delta / h ~ 1e-6 at worst. Measured: ~5e-9.
    A_fd = five_point_jacobian(lambda q: ref.bounding_return_map(q, *td), z, relative_steps(z, 1e-5))
    np.testing.assert_allclose(A, A_fd, rtol=1e-6, atol=1e-6)


@pytest.mark.parametrize("td, z", STATES[::2], ids=STATE_IDS[::2])
def test_parameter_jacobian_matches_finite_differences_in_alpha(bounding, td, z):
    P = fixed_map(bounding, td, **TIGHT)
    assert P.alpha_names == ["mass", "inertia", "hip_to_com", "leg_length", "stiffness", "gravity",
                             "touchdown_anterior", "touchdown_posterior"]
    alpha = P.alpha
    z1, A, B = P.parameter_jacobian(z)
    assert B.shape == (5, 8)
    # The state part and the image are those of the other entry points (to the integration
    # tolerance: the sensitivities take part in the step-size control, so the steps differ).
    np.testing.assert_allclose(z1, P(z), rtol=0, atol=1e-9)
    np.testing.assert_allclose(A, P.jacobian(z)[1], rtol=1e-9, atol=1e-9)
    # Independent implementation: fourth-order stencil of the scipy map in each
    # parameter, step 1e-5 |alpha_j| (same error budget as the state Jacobian).
    steps = 1e-5 * np.abs(alpha)
    B_fd = five_point_jacobian(lambda a: scipy_map(z, a), alpha, steps)
    np.testing.assert_allclose(B, B_fd, rtol=1e-6, atol=1e-6)
    # And of stridemap's own map through its alpha argument (the binding's alpha path).
    B_own = five_point_jacobian(lambda a: P(z, alpha=a), alpha, steps)
    np.testing.assert_allclose(B, B_own, rtol=1e-6, atol=1e-6)
