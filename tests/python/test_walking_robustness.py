"""Hostile numbers through sm.studies.walking (same property and sandbox as test_robustness.py):
each call returns finite values that keep their contract, or raises ValueError/TypeError."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import stridemap as sm
from test_robustness import NO_SHRINK, SPECIAL, arguments, check

W = sm.studies.walking
#: Mostly working values (so that calls get past validation), sometimes hostile ones.
_HOSTILE = [st.sampled_from(SPECIAL), st.floats(allow_nan=True, allow_infinity=True), st.sampled_from(["x", None])]
number = st.integers(0, 12).flatmap(lambda i: st.floats(0.01, 3.0) if i < 10 else _HOSTILE[i - 10])
#: A working value (for arguments()), and a hostile one.
good = st.floats(0.01, 3.0)
bad = st.one_of(*_HOSTILE, st.floats(-3.0, 0.0))


def _finite(*values):
    for v in values:
        assert np.all(np.isfinite(v)), f"non-finite result {v!r}"


def call_speed(U, J, l, T):
    r = W.max_speed(U, J, l, T)
    _finite(r.speed, r.period, r.stride, r.S_max)
    assert r.case in ("a", "b") and r.speed >= 0.0
    s = W.max_stride(U, J, l, T)
    _finite(s)
    return True


def call_energy(gait, T, V):
    P = W.energy_per_distance(gait, T, V)
    _finite(P)
    T_opt = W.optimal_period(gait, V)
    _finite(T_opt)
    # the stationarity of (23) at T_opt, to rounding of its largest term
    terms = W.energy_terms(gait, T_opt, V)
    grad = W.energy_gradient(gait, T_opt, V)
    assert abs(grad) * T_opt <= 1e-8 * sum(terms.values()) + 1e-300, "T_opt is not stationary"
    return True


def call_choose(V):
    c = W.choose_gait(V)
    assert c.gait in ("trot", "pace", None)
    if c.gait:
        _finite(c.period, c.energy)
    return True


def call_roll(a, b, T, xi_limit):
    s = W.steady_walk((a, b), T)
    _finite(s.xi0, s.xid0, s.xi_max)
    if xi_limit is not None:
        _finite(W.max_period_pace(b, xi_limit))
    return True


@settings(max_examples=150, deadline=None, phases=NO_SHRINK)
@given(kw=arguments(dict(U=good, J=good, l=good, T=good), dict(U=bad, J=bad, l=bad, T=bad)))
def test_speed_limits(sandbox, kw):
    check(sandbox, call_speed, kw["U"], kw["J"], kw["l"], kw["T"])


@settings(max_examples=150, deadline=None, phases=NO_SHRINK)
@given(kw=arguments(dict(gait=st.sampled_from(["trot", "pace"]), T=good, V=good),
                    dict(gait=st.sampled_from(["crawl", None, 3]), T=bad, V=bad)))
def test_energy(sandbox, kw):
    check(sandbox, call_energy, kw["gait"], kw["T"], kw["V"])


@settings(max_examples=80, deadline=None, phases=NO_SHRINK)
@given(V=number)
def test_gait_choice(sandbox, V):
    check(sandbox, call_choose, V)


#: A roll limit: mostly valid (rad, below pi/2 where the legs lie flat), sometimes hostile.
roll_limit = st.integers(0, 12).flatmap(lambda i: st.floats(0.01, 1.5) if i < 10 else _HOSTILE[i - 10])


@settings(max_examples=80, deadline=None, phases=NO_SHRINK)
@given(a=number, b=number, T=number, xi_limit=roll_limit)
def test_pace_roll(sandbox, a, b, T, xi_limit):
    check(sandbox, call_roll, a, b, T, xi_limit, limit=30.0)


# -- the other functions of sm.studies.walking -----------------------------------------------------

def call_swing(S, l, T, J, U, t):
    tr = W.swing_trajectory(S, l, T)
    T0 = tr.T0
    # Returned: the boundary conditions of (A20)-(A21), theta(T0) = -theta(0) and equal end
    # rates, and the peak acceleration (A22) at the ends of the cubic.
    c0 = tr.coefficients[0]
    scale = 1.0 + abs(c0) + abs(tr.velocity(0.0)) * T0
    assert abs(tr.angle(T0) + c0) <= 1e-9 * scale and abs(tr.velocity(T0) - tr.velocity(0.0)) <= 1e-9 * scale / T0
    peak = W.peak_swing_acceleration(S, l, T)
    assert abs(max(abs(tr.acceleration(0.0)), abs(tr.acceleration(T0))) - peak) <= 1e-9 * peak
    _finite(tr.angle(t), tr.velocity(t), tr.acceleration(t), W.walking_speed(S, T), W.swing_torque(J, S, l, T),
            W.speed_bound(U, J, l, T), W.stride_limit(l), W.type_b_period(U, J))
    return True


@settings(max_examples=100, deadline=None, phases=NO_SHRINK)
@given(kw=arguments(dict(S=good, l=good, T=good, J=good, U=good, t=st.one_of(good, st.lists(good, max_size=3))),
                    dict(S=bad, l=bad, T=bad, J=bad, U=bad, t=st.sampled_from(["t", [1 + 1j], [True]]))))
def test_swing_and_speed(sandbox, kw):
    check(sandbox, call_swing, kw["S"], kw["l"], kw["T"], kw["J"], kw["U"], kw["t"])


def call_energy_more(gait, T, V, coeffs):
    c = W.EnergyCoefficients(*coeffs) if coeffs is not None else gait
    terms = W.energy_terms(c, T, V)
    # Returned: (22) E_e = P V T with P the sum of the four terms of (23).
    P = sum(np.asarray(v) for v in terms.values())
    Ee = W.energy_per_cycle(c, T, V)
    assert np.all(np.abs(np.asarray(Ee) - P * V * T) <= 1e-12 * np.abs(P * V * T) + 1e-300)
    return True


@settings(max_examples=100, deadline=None, phases=NO_SHRINK)
@given(kw=arguments(dict(gait=st.sampled_from(["trot", "pace"]), T=st.one_of(good, st.lists(good, max_size=3)), V=good,
                         coeffs=st.one_of(st.none(), st.tuples(good, good, good, good))),
                    dict(gait=st.sampled_from(["crawl", None, 3]), T=bad, V=bad,
                         coeffs=st.tuples(bad, good, good, good))))
def test_energy_terms(sandbox, kw):
    check(sandbox, call_energy_more, kw["gait"], kw["T"], kw["V"], kw["coeffs"])


def call_feasibility(gait, V, T_max0, slope, swing):
    limits = {"trot": W.StabilityLimit(T_max0, slope), "pace": W.StabilityLimit(0.85)}
    iv = W.feasible_periods(gait, V, limits, swing)
    best = W.best_period(gait, V, limits, swing)
    assert (iv is None) == (best is None)
    if iv is not None:
        # Returned: the best period lies in the feasible interval and is the energy optimum
        # clipped to it.
        lo, hi = iv
        assert lo <= best[0] <= hi
        assert best[0] == min(max(W.optimal_period(gait, V), lo), hi)
    v_max = W.max_feasible_speed(gait, limits, swing, V_hi=2.0)
    assert 0.0 <= v_max <= 2.0
    return True


@settings(max_examples=80, deadline=None, phases=NO_SHRINK)
@given(kw=arguments(dict(gait=st.sampled_from(["trot", "pace"]), V=st.floats(0.01, 1.0),
                         T_max0=st.one_of(st.just(0.8), good), slope=st.one_of(st.just(-3.3), st.floats(-10, 0)),
                         swing=st.one_of(st.none(), st.just({"U_limit": 1.15, "J": 0.0153, "l": 0.3}))),
                    dict(gait=st.sampled_from(["crawl", 1]), V=bad, T_max0=bad, slope=st.one_of(bad, st.floats(0.1, 3)),
                         swing=st.sampled_from([{"U_limit": 1.15}, {"U_limit": -1.0, "J": 0.0153, "l": 0.3}, "swing"]))))
def test_feasibility(sandbox, kw):
    check(sandbox, call_feasibility, kw["gait"], kw["V"], kw["T_max0"], kw["slope"], kw["swing"])


def call_roll_more(a, b, T, t, xi0, xid0, xi2_max):
    xi, xid = W.linear_steady_motion(a, b, T, t)
    _finite(xi, xid)
    # Returned: the steady solution of (8) starts and ends at xi1 = 0 (derived, (5)-(7)).
    z0, _ = W.linear_steady_motion(a, b, T, 0.0)
    z1, _ = W.linear_steady_motion(a, b, T, 0.5 * T)
    assert abs(z0) <= 1e-9 * (1 + b / max(a, 1e-300)) and abs(z1) <= 1e-9 * (1 + b / max(a, 1e-300))
    ph = W.simulate_support((a, b), xi0, xid0, T, n=5)
    assert ph.t.shape == (5,) and np.all(np.isfinite(ph.xi))
    xi2, xi2d, xi2dd = W.body_roll(t, T, xi2_max)
    _finite(xi2, xi2d, xi2dd)
    assert W.b_from_max_period(W.max_period_pace(b, 0.17), 0.17) == pytest.approx(b, rel=1e-12)
    return True


@settings(max_examples=80, deadline=None, phases=NO_SHRINK)
@given(kw=arguments(dict(a=st.floats(1.0, 60.0), b=st.floats(1.0, 20.0), T=st.floats(0.2, 1.5),
                         t=st.one_of(good, st.lists(good, max_size=3)), xi0=st.floats(-0.5, 0.5),
                         xid0=st.floats(-2, 2), xi2_max=st.one_of(st.just(0.0), st.floats(0, 0.1))),
                    dict(a=bad, b=bad, T=bad, t=st.sampled_from(["t", [1 + 1j]]), xi0=bad, xid0=bad,
                         xi2_max=st.one_of(bad, st.floats(0.11, 1.0)))))
def test_roll_functions(sandbox, kw):
    check(sandbox, call_roll_more, kw["a"], kw["b"], kw["T"], kw["t"], kw["xi0"], kw["xid0"], kw["xi2_max"], limit=30.0)


def call_pace_roll(params, T):
    roll = W.PaceRoll(**params)
    s = W.steady_walk(roll, T)
    # Returned: the steady walk satisfies (5)-(6), checked by another simulation.
    assert np.max(np.abs(W.steady_residual(roll, s.xi0, s.xid0, T))) < 1e-8
    return True


PACE_ROLL = dict(m1=1.02, p1=0.15, J1=0.00765, l1=0.3, m2=6.48, p2=0.0746, J2=0.027, gravity=9.81)


# Parameters: the nominal set or a physically plausible variation (each drawn entry scaled
# by 0.5-2), each twice as likely as arbitrary values (hostile ones included); the period
# mostly in the working range. Hypothesis favours the edges of integers, so `number` is
# hostile far more often than its nominal 2 in 13: with one nominal branch 20/40 inputs
# reached the walk, with these weights 26/40.
_SCALED = st.dictionaries(st.sampled_from(sorted(PACE_ROLL)), st.floats(0.5, 2.0)).map(
    lambda d: {**PACE_ROLL, **{k: PACE_ROLL[k] * f for k, f in d.items()}})


@settings(max_examples=40, deadline=None, phases=NO_SHRINK)
@given(params=st.one_of(st.just(PACE_ROLL), st.just(PACE_ROLL), _SCALED, _SCALED,
                        st.dictionaries(st.sampled_from(sorted(PACE_ROLL)), number).map(lambda d: {**PACE_ROLL, **d})),
       T=st.one_of(st.floats(0.3, 1.2), st.floats(0.3, 1.2), number))
def test_pace_roll_model(sandbox, params, T):
    check(sandbox, call_pace_roll, params, T, limit=30.0)


def test_most_inputs_reach_the_computation():
    from test_robustness import assert_reaches_computation
    assert_reaches_computation("tests/python/test_walking_robustness.py")
