"""Self-tests of the scipy reference models (not of the C++ library).

The hard-coded numbers (SLIP fixed point, bounding stride and bounding fixed
point) were produced by this reference with rtol = atol = 1e-12 and are the
values to cross-check stridemap against.
"""

import numpy as np
import pytest
from scipy.optimize import brentq, least_squares

from .scipy_models import (
    SIMULTANEOUS_DT,
    BoundingParams,
    Fell,
    NoEvent,
    SlipParams,
    bounding_energy,
    bounding_lift_anterior,
    bounding_return_map,
    bounding_rhs,
    bounding_simulate,
    hip_positions,
    leg_angle,
    slip_apex_map,
    slip_energy,
)
from .scipy_models import _integrate_phase

BP = BoundingParams()

# SLIP: apex height 1.0 m, gamma = 0.30 rad -> periodic forward speed.
SLIP_GAMMA = 0.30
SLIP_Y = 1.0
SLIP_FIXED_XD = 2.9907541507601008

# Bounding: a full A -> F -> P -> F stride (not periodic), gamma_a = gamma_p = 0.2.
STRIDE_GAMMAS = (0.2, 0.2)
STRIDE_Z = np.array([BP.l0 * np.cos(0.2) - BP.L * np.sin(-0.15), -0.15, 1.2, -0.4, -3.0])
STRIDE_Z1 = np.array([0.335438469160751, -0.068448234957686, 1.368779000751409,
                      -0.186226462768323, -3.310703326810259])

# Bounding: passive fixed point, gamma_a = 0.2, gamma_p = 0.26, xd = 1.2 (small-pitch branch).
FP_GAMMAS = (0.2, 0.26)
FP_Z = np.array([0.322965936451375, -0.023206545975564, 1.2,
                 -0.048585848929677, -4.685648620654215])


def flow_derivative(fun, x, xdot, step=1e-6):
    """d/dt fun(x(t)) along the vector field ``xdot`` (central difference)."""
    return (fun(x + step * xdot) - fun(x - step * xdot)) / (2.0 * step)


# ---------------------------------------------------------------------------
# Phase integration
# ---------------------------------------------------------------------------

def test_guard_at_zero_is_not_redetected_at_phase_start():
    """On s' = 1 from s = 0: h = -s sits at zero and falls, it must not fire at t0."""
    def rhs(t, s):
        return np.ones(1)

    t0 = 0.3
    guards = {"falling_at_start": lambda s: -s[0],
              "rising_then_falling": lambda s: s[0] * (1.0 - s[0]),
              "later": lambda s: 0.5 - s[0]}
    sol, fired = _integrate_phase(rhs, t0, np.zeros(1), guards, 1e-12, 1e-12)
    assert fired == ["later"] and sol.t[-1] == pytest.approx(t0 + 0.5, abs=1e-12)
    del guards["later"]
    sol, fired = _integrate_phase(rhs, t0, np.zeros(1), guards, 1e-12, 1e-12)
    assert fired == ["rising_then_falling"] and sol.t[-1] == pytest.approx(t0 + 1.0, abs=1e-12)


def test_simultaneous_guards_fire_together():
    def rhs(t, s):
        return np.ones(1)

    guards = {"first": lambda s: 1.0 - s[0],
              "close": lambda s: 1.0 + 0.5 * SIMULTANEOUS_DT - s[0],
              "apart": lambda s: 1.0 + 10.0 * SIMULTANEOUS_DT - s[0]}
    sol, fired = _integrate_phase(rhs, 0.0, np.zeros(1), guards, 1e-12, 1e-12)
    assert sorted(fired) == ["close", "first"]


# ---------------------------------------------------------------------------
# SLIP
# ---------------------------------------------------------------------------

def test_slip_flight_matches_closed_form():
    y0, xd0 = 1.0, 3.0
    p = SlipParams()
    _, info = slip_apex_map([y0, xd0], SLIP_GAMMA, return_info=True)
    y_td = p.l0 * np.cos(SLIP_GAMMA)
    t_td = np.sqrt(2.0 * (y0 - y_td) / p.g)
    assert info["t_td"] == pytest.approx(t_td, rel=1e-12)
    np.testing.assert_allclose(info["x_td"], [xd0 * t_td, y_td, xd0, -p.g * t_td],
                               rtol=1e-11, atol=1e-12)
    assert info["toe_x"] == pytest.approx(xd0 * t_td + p.l0 * np.sin(SLIP_GAMMA), rel=1e-11)


@pytest.mark.parametrize("z", [(1.0, 2.0), (1.0, 3.0), (1.02, 4.0), (0.97, 2.5)])
def test_slip_energy_conserved(z):
    z1, info = slip_apex_map(z, SLIP_GAMMA, return_info=True)
    e0 = slip_energy([0.0, z[0], z[1], 0.0])
    assert slip_energy(info["x_apex"]) == pytest.approx(e0, rel=1e-9)
    # Leg at rest length at touchdown and liftoff: the spring term vanishes there.
    for key in ("x_td", "x_lo"):
        e = slip_energy(info[key], stance=True, toe_x=info["toe_x"])
        assert e == pytest.approx(e0, rel=1e-9)
    assert z1[0] == info["x_apex"][1] and z1[1] == info["x_apex"][2]


def test_slip_fixed_point_and_symmetry():
    def height_error(xd):
        return slip_apex_map([SLIP_Y, xd], SLIP_GAMMA)[0] - SLIP_Y

    xd_star = brentq(height_error, 2.5, 3.5, xtol=1e-14)
    assert xd_star == pytest.approx(SLIP_FIXED_XD, abs=1e-9)
    z_star = np.array([SLIP_Y, xd_star])
    z1, info = slip_apex_map(z_star, SLIP_GAMMA, return_info=True)
    np.testing.assert_allclose(z1, z_star, atol=1e-9)
    # Stance symmetric about mid-stance.
    assert info["gamma_lo"] == pytest.approx(-SLIP_GAMMA, abs=1e-9)
    x_td, x_lo, toe = info["x_td"], info["x_lo"], info["toe_x"]
    assert toe - x_td[0] == pytest.approx(x_lo[0] - toe, abs=1e-9)
    assert x_lo[1] == pytest.approx(x_td[1], abs=1e-9)
    assert x_lo[2] == pytest.approx(x_td[2], abs=1e-9)
    assert x_lo[3] == pytest.approx(-x_td[3], abs=1e-9)


def test_slip_params_scaling():
    """Lengths x s, speeds x sqrt(s), k / s (same k l0 / (m g)): map scales alike."""
    s = 2.0
    z = np.array([1.0, 3.0])
    z1 = slip_apex_map(z, SLIP_GAMMA)
    scaled = {"m": 80.0, "k": 20000.0 / s, "l0": s, "g": 9.81}
    z1_s = slip_apex_map(z * [s, np.sqrt(s)], SLIP_GAMMA, params=scaled)
    np.testing.assert_allclose(z1_s, z1 * [s, np.sqrt(s)], rtol=1e-10)


def test_slip_failures():
    with pytest.raises(Fell):
        slip_apex_map([1.0, 7.0], SLIP_GAMMA)
    with pytest.raises(NoEvent):  # the flight from 200 m lasts about 6.4 s
        slip_apex_map([200.0, 1.0], SLIP_GAMMA)


# ---------------------------------------------------------------------------
# Bounding: vector field
# ---------------------------------------------------------------------------

def test_bounding_flight_is_ballistic():
    x = np.array([0.1, 0.4, 0.2, 1.0, -0.5, 2.0])
    np.testing.assert_array_equal(bounding_rhs(0.0, x, (None, None)),
                                  [1.0, -0.5, 2.0, 0.0, -BP.g, 0.0])


CONTACT_CASES = [("A", (True, False)), ("P", (False, True)), ("AP", (True, True))]


@pytest.mark.parametrize("label, contact", CONTACT_CASES)
def test_bounding_power_balance(label, contact):
    """dE/dt = 0 without torque and sum tau_i (dgamma_i/dt - thd) with torque."""
    rng = np.random.default_rng(3)
    for tau_a, tau_p in [(0.0, 0.0), (1.5, -2.0)]:
        p = BoundingParams(tau_a=tau_a, tau_p=tau_p)
        for _ in range(5):
            x = np.array([0.0, 0.30, 0.0, 1.2, 0.0, 0.0]) + rng.uniform(-0.1, 0.1, 6) * [
                1, 0.2, 1, 5, 5, 30]
            hips = hip_positions(x, p)
            toes = tuple(h[0] + rng.uniform(-0.08, 0.08) if on else None
                         for h, on in zip(hips, contact))
            xdot = bounding_rhs(0.0, x, toes, p)
            power = flow_derivative(lambda s: bounding_energy(s, p, toes), x, xdot)
            expected = 0.0
            for i, tau in enumerate((tau_a, tau_p)):
                if toes[i] is not None:
                    gamma_rate = flow_derivative(
                        lambda s, i=i: leg_angle(hip_positions(s, p)[i], toes[i]), x, xdot)
                    expected += tau * (gamma_rate - x[5])
            scale = BP.m * BP.g * abs(x[4]) + np.abs(xdot[3:] * x[3:] * [BP.m, BP.m, BP.J]).sum()
            assert abs(power - expected) < 1e-7 * scale


def test_bounding_lift_anterior():
    x = bounding_lift_anterior(FP_Z)
    hip_a = hip_positions(x)[0]
    np.testing.assert_array_equal(x[1:], FP_Z)
    assert np.hypot(hip_a[0], hip_a[1]) == pytest.approx(BP.l0, rel=1e-14)
    assert leg_angle(hip_a, 0.0) == pytest.approx(FP_GAMMAS[0], abs=1e-12)


# ---------------------------------------------------------------------------
# Bounding: return map
# ---------------------------------------------------------------------------

def test_bounding_stride_energy_and_section():
    z1, info = bounding_return_map(STRIDE_Z, *STRIDE_GAMMAS, return_info=True)
    assert info["phases"] == ["A", "F", "P", "F"]
    assert [name for _, name in info["events"]] == ["lo_a", "td_p", "lo_p", "td_a"]
    assert info["period"] == info["events"][-1][0]
    np.testing.assert_allclose(z1, STRIDE_Z1, atol=1e-9)
    e0 = bounding_energy(info["x0"], BP, (0.0, None))
    e1 = bounding_energy(info["x1"], BP, (info["toe_a"], None))
    assert e1 == pytest.approx(e0, rel=1e-9)
    # z1 lies on the anterior-touchdown section and Sigma_sa recovers x in the toe frame.
    assert z1[0] + BP.L * np.sin(z1[1]) == pytest.approx(BP.l0 * np.cos(STRIDE_GAMMAS[0]),
                                                         abs=1e-12)
    assert bounding_lift_anterior(z1)[0] == pytest.approx(info["x1"][0] - info["toe_a"],
                                                          abs=1e-12)


def test_bounding_fixed_point_and_symmetry():
    z1, info = bounding_return_map(FP_Z, *FP_GAMMAS, return_info=True)
    np.testing.assert_allclose(z1, FP_Z, atol=1e-9)
    assert info["phases"] == ["A", "F", "P", "F"]
    # Touchdown angle of one leg = - liftoff angle of the other.
    assert FP_GAMMAS[1] == pytest.approx(-info["gamma_a_lo"], abs=1e-9)
    assert FP_GAMMAS[0] == pytest.approx(-info["gamma_p_lo"], abs=1e-9)
    # Seed eq. (16): state at posterior liftoff = G z*, G = diag(1, -1, 1, -1, 1).
    states = dict(zip((name for _, name in info["events"]), info["event_states"]))
    g_sym = np.array([1.0, -1.0, 1.0, -1.0, 1.0])
    np.testing.assert_allclose(states["lo_p"][1:], g_sym * FP_Z, atol=1e-9)
    # The flight between the stances is symmetric as well.
    np.testing.assert_allclose(states["td_p"][1:], g_sym * states["lo_a"][1:], atol=1e-9)


def test_bounding_fixed_point_solve():
    """Least squares on (P(z) - z, xd - v) from a rounded guess recovers FP_Z."""
    speed = FP_Z[2]

    def residual(z):
        return np.append(bounding_return_map(z, *FP_GAMMAS) - z, z[2] - speed)

    sol = least_squares(residual, np.round(FP_Z, 2), xtol=1e-15, ftol=1e-15, gtol=1e-15,
                        diff_step=1e-8)
    assert np.abs(sol.fun).max() < 1e-10
    np.testing.assert_allclose(sol.x, FP_Z, atol=1e-8)


def test_bounding_fixed_point_jacobian():
    """DP(z*) has eigenvalue 1 (energy family) and 0 (P lands on the 4-D section)."""
    step = 1e-6
    jac = np.empty((5, 5))
    for j in range(5):
        dz = np.zeros(5)
        dz[j] = step
        jac[:, j] = (bounding_return_map(FP_Z + dz, *FP_GAMMAS)
                     - bounding_return_map(FP_Z - dz, *FP_GAMMAS)) / (2.0 * step)
    eig = np.linalg.eigvals(jac)
    assert np.min(np.abs(eig - 1.0)) < 1e-5
    assert np.min(np.abs(eig)) < 1e-5


def test_bounding_simulate_matches_return_map():
    _, info = bounding_return_map(STRIDE_Z, *STRIDE_GAMMAS, return_info=True)
    t, x, labels, events = bounding_simulate(info["x0"], *STRIDE_GAMMAS, info["period"] + 0.01,
                                             toes=(0.0, None))
    assert x.shape == (t.size, 6) and len(labels) == t.size
    assert np.all(np.diff(t) >= 0.0)
    assert labels[0] == "A" and labels[-1] == "A"
    np.testing.assert_allclose([te for te, _ in events[:4]],
                               [te for te, _ in info["events"]], atol=1e-12)
    # The section state is the last sample of the fourth phase (A, F, P, F), which ends at
    # the anterior touchdown. It is located by the phase labels, not by searching for the
    # period among the times: the two runs locate that event independently, so their event
    # times differ by rounding, and a search by time lands on either side of the reset.
    starts = [i for i in range(1, len(labels)) if labels[i] != labels[i - 1]]
    assert [labels[0]] + [labels[i] for i in starts] == ["A", "F", "P", "F", "A"]
    k = starts[3] - 1
    assert t[k] == events[3][0]                 # the segment ends at its event, sampled exactly
    # Same initial state, same integrator and tolerances: the two runs agree to rounding.
    assert t[k] == pytest.approx(info["period"], abs=1e-12)
    np.testing.assert_allclose(x[k], info["x1"], atol=1e-12)


def test_bounding_simultaneous_events():
    """Level, non-rotating drop with equal angles: both legs touch down and lift off together."""
    x0 = np.array([0.0, 0.40, 0.0, 1.0, 0.0, 0.0])
    t, x, labels, events = bounding_simulate(x0, 0.2, 0.2, 0.5)
    assert [name for _, name in events] == ["td_a", "td_p", "lo_a", "lo_p"]
    # Equal by construction: every guard that fires at the end of a solve_ivp segment is
    # reported at that segment's final time.
    assert events[0][0] == events[1][0] and events[2][0] == events[3][0]
    assert list(dict.fromkeys(labels)) == ["F", "AP"] and labels[-1] == "F"
    assert np.max(np.abs(x[:, 2])) < 1e-12
    e0 = bounding_energy(x0)
    assert bounding_energy(x[-1]) == pytest.approx(e0, rel=1e-9)


def test_bounding_fell():
    z = np.array([BP.l0 * np.cos(0.2) + BP.L * np.sin(0.15), -0.15, 1.2, -3.0, -3.0])
    with pytest.raises(Fell):
        bounding_return_map(z, 0.2, 0.2)
