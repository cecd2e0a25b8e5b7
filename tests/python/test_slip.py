"""SLIP apex return map: closed forms, energy, periodic gaits, and the independent
scipy implementation (tests/reference/scipy_models.py)."""
import numpy as np
import pytest

import stridemap as sm
from conftest import TIGHT
from fd import five_point_jacobian, relative_steps
from tests.reference import scipy_models as ref

# Runs against an installed wheel too (tests/packaging/test_wheel.py).
pytestmark = pytest.mark.wheel_safe

GAMMA = 0.3
SPEEDS = (2.9, 3.0, 3.2)
#: Apex states (y, xd) with a complete flight-stance-flight stride at gamma = 0.3.
STATES = [(1.0, 3.0), (0.97, 2.5), (1.02, 4.0), (1.5, 3.2), (1.0, 1.0), (1.2, 2.0)]


def scipy_params(alpha):
    """SlipParams from the map's alpha = (mass, stiffness, leg_length, gravity, ...)."""
    return ref.SlipParams(m=alpha[0], k=alpha[1], l0=alpha[2], g=alpha[3])


@pytest.fixture(scope="module")
def gaits(slip):
    return {v: sm.find_gait(slip, forward_speed=v, touchdown=GAMMA) for v in SPEEDS}


@pytest.fixture(scope="module")
def tight_map(slip):
    return sm.ReturnMap(slip, sm.policies.FixedTouchdown(angle=GAMMA), **TIGHT)


def test_section_energy_is_the_apex_closed_form(slip_map):
    # At the apex yd = 0 and the leg is unloaded: E = m g y + m xd^2 / 2 (closed form).
    m, g = 80.0, 9.81
    for y, xd in STATES:
        assert slip_map.energy([y, xd]) == pytest.approx(m * g * y + 0.5 * m * xd * xd, rel=1e-14)


def test_flight_to_touchdown_is_ballistic(slip_map):
    # Closed form: from the apex (y, xd) the toe reaches the ground after
    # t = sqrt(2 (y - l0 cos gamma) / g), at x = xd t with yd = -g t. The flight is
    # integrated in closed form, so only root-finding rounding remains (1e-12).
    y, xd = 1.0, 3.0
    stride = slip_map.evaluate([y, xd])
    td = [e for e in stride.events if e["guard"] == "touchdown"][0]
    t = np.sqrt(2.0 * (y - np.cos(GAMMA)) / 9.81)
    assert td["time"] == pytest.approx(t, rel=1e-12)
    np.testing.assert_allclose(td["x"], [xd * t, np.cos(GAMMA), xd, -9.81 * t], rtol=1e-12, atol=1e-12)
    assert stride.phases == ["flight", "stance", "flight"]


@pytest.mark.parametrize("z", STATES)
def test_apex_map_conserves_energy(slip_map, z):
    # Invariant: the SLIP is conservative (lossless spring, no impacts: the leg is at
    # rest length at touchdown and liftoff). Integration at the default rtol = 1e-10
    # leaves a drift of ~1e-10 relative.
    z1 = slip_map(z)
    assert slip_map.energy(z1) == pytest.approx(slip_map.energy(z), rel=1e-9)


@pytest.mark.parametrize("v", SPEEDS)
def test_find_gait_is_a_fixed_point_at_the_requested_speed(gaits, slip_map, v):
    g = gaits[v]
    # Seed equation of the search: P(z) = z with xd = v, solved to max |P(z) - z| <= 1e-8.
    assert g.z[1] == pytest.approx(v, abs=1e-8)
    assert g.residual <= 1e-8
    np.testing.assert_allclose(slip_map(g.z), g.z, atol=1e-8)
    assert g.touchdown == (GAMMA,)
    # Invariant: a periodic SLIP stance is symmetric about mid-stance (time reversal
    # of a conservative system), so the liftoff angle is minus the touchdown angle; the
    # 1e-8 residual of the fixed point moves it by O(1e-8).
    assert g.liftoff[0] == pytest.approx(-GAMMA, abs=1e-7)
    assert g.phases == ["flight", "stance", "flight"]
    # At the apex the energy is m g y + m xd^2 / 2 (no vertical speed, no spring energy).
    q = sm.models.parameters(slip_map.model)
    assert g.energy == pytest.approx(q["mass"] * q["gravity"] * g.z[0] + 0.5 * q["mass"] * g.z[1] ** 2, rel=1e-14)


@pytest.mark.parametrize("v", SPEEDS)
def test_gait_eigenvalues_match_scipy_finite_differences(gaits, v):
    g = gaits[v]
    # Invariant: energy is conserved, so the gaits form a one-parameter family and DP
    # has the eigenvalue 1 along it (up to the 1e-10 integration error of DP).
    assert np.min(np.abs(g.eigenvalues - 1.0)) < 1e-7
    lam = g.eigenvalues[np.argmax(np.abs(g.eigenvalues - 1.0))]
    assert abs(lam.imag) == 0.0

    # Independent implementation: DP of the scipy apex map by the fourth-order stencil
    # with h = 1e-4 (relative). Truncation O(h^4) ~ 1e-16 |P^(5)|; the reference's
    # integration noise (rtol = 1e-12, |z| ~ 3) adds ~1.5 * 3e-12 / 1e-4 ~ 5e-8 per entry
    # at worst; the exact DP of stridemap carries its own ~1e-9 (rtol = 1e-10 amplified by
    # |DP| ~ 2). Since the other eigenvalue is 1, lambda = det DP = tr DP - 1 moves by at
    # most ~2 x the entry error: 1e-7 bounds both with margin.
    J = five_point_jacobian(lambda z: ref.slip_apex_map(z, GAMMA), g.z, relative_steps(g.z, 1e-4))
    ev = np.linalg.eigvals(J)
    lam_fd = ev[np.argmax(np.abs(ev - 1.0))]
    assert lam.real == pytest.approx(lam_fd.real, abs=1e-7)
    # The exact Jacobian of the gait is that of P at g.z.
    np.testing.assert_allclose(g.jacobian, J, rtol=1e-6, atol=1e-7)


@pytest.mark.parametrize("v", SPEEDS)
def test_gait_is_periodic_for_scipy(gaits, v):
    # Independent implementation: the C++ gait is a fixed point of the scipy map too. The
    # gait solves |P(z) - z| <= 1e-8 with rtol 1e-10; the two integrations differ by
    # ~1e-9 (see test_map_matches_scipy).
    g = gaits[v]
    np.testing.assert_allclose(ref.slip_apex_map(g.z, GAMMA), g.z, atol=1e-8)


@pytest.mark.parametrize("z", STATES)
def test_map_matches_scipy(tight_map, z):
    # Independent implementation (DOP853 at rtol = atol = 1e-12): with stridemap at the same
    # tolerances both are accurate to ~1e-11 after a stride (errors grow by |DP| <= 6), so
    # 1e-8 is the requested agreement with two orders of margin.
    np.testing.assert_allclose(tight_map(z), ref.slip_apex_map(z, GAMMA), rtol=0, atol=1e-8)


def test_default_tolerances_match_scipy_at_the_gait(gaits, slip_map):
    # User-facing defaults (rtol = atol = 1e-10): a stride's error is ~1e-10 x |DP| (<= 3
    # at these gaits), inside the requested 1e-8.
    for g in gaits.values():
        np.testing.assert_allclose(slip_map(g.z), ref.slip_apex_map(g.z, GAMMA), rtol=0, atol=1e-8)


@pytest.mark.parametrize("z", STATES)
def test_jacobians_match_scipy_finite_differences(tight_map, z):
    z = np.asarray(z, dtype=float)
    z1, A, B = tight_map.parameter_jacobian(z)
    alpha = tight_map.alpha
    assert tight_map.alpha_names == ["mass", "stiffness", "leg_length", "gravity", "touchdown_angle"]
    # Fourth-order stencil on the scipy map, h = 1e-4 relative: truncation ~1e-16 |P^(5)|,
    # noise ~1.5 * 1e-12 |P| / h <= 1e-7 relative to the entry scale; the exact
    # (variational) Jacobians at rtol 1e-12 are far more accurate than that.
    A_fd = five_point_jacobian(lambda q: ref.slip_apex_map(q, GAMMA), z, relative_steps(z, 1e-4))
    np.testing.assert_allclose(A, A_fd, rtol=1e-6, atol=1e-7)

    def scipy_of_alpha(a):
        return ref.slip_apex_map(z, a[4], params=scipy_params(a))

    B_fd = five_point_jacobian(scipy_of_alpha, alpha, 1e-4 * np.abs(alpha))
    np.testing.assert_allclose(B, B_fd, rtol=1e-6, atol=1e-7)
