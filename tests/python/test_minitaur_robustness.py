"""Hostile inputs through the Minitaur's public calls (the property and the sandbox of
test_robustness.py): each call returns -- with finite values of the right shape -- or
raises a documented exception, and never crashes or hangs."""
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import stridemap as sm
from test_robustness import (NO_SHRINK, RARELY, arguments, around, check, hostile_angle, hostile_coordinate,
                             hostile_number, near, not_a_number, parameters, vector)

MINITAUR_DEFAULTS = dict(mass=2.3, inertia=0.027232, hip_spacing=0.4344, gravity=9.8)
Z41 = (3.1784, 0.1305, 0.0288, -16.6392, 12.4912, -6.7321)
Z_SCALE = (0.01, 0.01, 0.01, 1.0, 1.0, 0.5)


@st.composite
def policy_case(draw):
    """kwargs of VirtualPivot: near the passive values, now and then hostile."""
    kw = dict(k_p=draw(around(2300.0, 0.2)), k_a=draw(around(2300.0, 0.2)),
              d_p=draw(st.floats(-0.02, 0.02)), d_a=draw(st.floats(-0.02, 0.02)),
              l_p=draw(around(0.2, 0.05)), theta_td_p=draw(around(1.8294, 0.03)))
    if draw(RARELY):
        kw.update(symmetric=False, l_a=draw(around(0.2, 0.05)), theta_td_a=draw(around(1.5632, 0.03)))
    if draw(RARELY):
        kw.update(thrust=True, p_p=draw(around(1.0, 0.1)), p_a=draw(around(1.0, 0.1)))
    if draw(RARELY):
        k = draw(st.sampled_from(["k_p", "k_a", "d_p", "d_a", "l_p", "theta_td_p"]))
        kw[k] = draw(st.one_of(hostile_number(kw[k] or 1.0), hostile_angle, not_a_number))
    return kw


def call_minitaur(params, policy, z, what):
    P = sm.ReturnMap(sm.models.Minitaur(**params), sm.policies.VirtualPivot(**policy))
    if what == "map":
        z1 = P(z)
        assert z1.shape == (6,) and np.all(np.isfinite(z1))
    elif what == "jacobian":
        z1, A = P.jacobian(z)
        assert A.shape == (6, 6) and np.all(np.isfinite(A))
    else:
        d = sm.studies.minitaur.stride_diagnostics(P, z, 1, dense_dt=5e-3)
        assert np.all(np.isfinite(d.tau)) and d.phases[0] == sm.studies.minitaur.PHASE_ORDER
    return True


def call_kinematics(lengths, q1, q2, lv, phi):
    leg = sm.models.FiveBarLeg(*lengths)
    l, a = leg.forward(q1, q2)
    assert math.isfinite(l) and math.isfinite(a)
    tau = leg.motor_torques(q1, q2, 10.0, 1.0)
    assert np.all(np.isfinite(tau))
    q = leg.inverse(lv, phi)
    assert np.all(np.isfinite(q))
    return True


def call_terrain(edges, heights, x):
    t = sm.models.Terrain(edges, heights)
    h = t.height(x)
    assert h in heights
    return True


@settings(max_examples=60, deadline=None, phases=NO_SHRINK)
@given(kw=arguments(dict(params=st.just({}), policy=policy_case(), z=near(Z41, tuple(s / 10 for s in Z_SCALE))),
                    dict(params=parameters(MINITAUR_DEFAULTS), z=vector(Z41, Z_SCALE, hostile_coordinate))),
       what=st.sampled_from(["map", "jacobian", "diagnostics"]))
def test_minitaur_strides(sandbox, kw, what):
    check(sandbox, call_minitaur, kw["params"], kw["policy"], kw["z"], what)


@settings(max_examples=100, deadline=None, phases=NO_SHRINK)
@given(kw=arguments(dict(lengths=st.one_of(st.just((0.1, 0.2, 0.025)), st.tuples(around(0.1, 0.1), around(0.2, 0.1),
                                                                                around(0.025, 0.1))),
                         q1=st.floats(2.9, 3.4), q2=st.floats(-0.1, 0.4), lv=st.floats(0.15, 0.28),
                         phi=st.floats(1.2, 1.9)),
                    dict(lengths=st.tuples(hostile_number(0.1), hostile_number(0.2), hostile_number(0.025)),
                         q1=hostile_coordinate, q2=hostile_coordinate, lv=st.one_of(st.floats(0.0, 0.4), hostile_coordinate),
                         phi=hostile_angle)))
def test_five_bar_kinematics(sandbox, kw):
    check(sandbox, call_kinematics, kw["lengths"], kw["q1"], kw["q2"], kw["lv"], kw["phi"])


@settings(max_examples=60, deadline=None, phases=NO_SHRINK)
@given(n=st.integers(0, 3), data=st.data())
def test_terrain(sandbox, n, data):
    # valid: increasing edges with one more height than edges; now and then hostile lists
    edges = sorted(data.draw(st.lists(st.floats(-1, 1), min_size=n, max_size=n, unique=True)))
    heights = data.draw(st.lists(st.floats(-0.1, 0.1), min_size=n + 1, max_size=n + 1))
    x = data.draw(st.floats(-2, 2))
    if data.draw(st.sampled_from([False] * 5 + [True])):
        which = data.draw(st.sampled_from(["edges", "heights", "x"]))
        bad = {"edges": st.lists(st.one_of(st.floats(-1, 1), hostile_coordinate), max_size=3),
               "heights": st.lists(st.one_of(st.floats(-0.1, 0.1), hostile_coordinate), max_size=4),
               "x": hostile_coordinate}[which]
        value = data.draw(bad)
        edges, heights, x = (value if which == k else v for k, v in (("edges", edges), ("heights", heights), ("x", x)))
    check(sandbox, call_terrain, edges, heights, x)


def test_most_inputs_reach_the_computation():
    from test_robustness import assert_reaches_computation
    assert_reaches_computation("tests/python/test_minitaur_robustness.py")
