"""Hostile inputs through the pronking model of seed 000, its pitch controller and the
scenario drivers (the property and the sandbox of test_robustness.py): each call returns
a result that keeps its contract, or raises a documented exception; it never crashes or
hangs. Most drawn inputs are valid and near the controlled gait, so that the strides run."""
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import stridemap as sm
from stridemap.studies.pronking import scenarios as ps
from test_robustness import (NO_SHRINK, RARELY, arguments, around, assert_reaches_computation, check,
                             hostile_coordinate, hostile_number, near, not_a_number, parameters, special, vector)

DEFAULTS = dict(sm.studies.pronking.PRONKING_DEFAULTS)
#: The controlled gait at 0.8 m/s (docs/pronking.md), z = (y, theta, xd, thetad, gamma_b, gamma_f).
Z_PRONK = (0.28667, -0.00119, 0.69585, 0.01308, 0.14661, 0.19697)
Z_SCALE = (0.005, 0.01, 0.05, 0.1, 0.01, 0.01)
#: Limit of the scenario calls (a few strides each), s.
SCENARIO_LIMIT = 30.0


def _finite(name, a):
    a = np.asarray(a, dtype=float)
    assert np.all(np.isfinite(a)), f"{name}: non-finite result {a}"


def call_model(params, seed_mass_form):
    m = sm.models.Pronking(seed_mass_form=seed_mass_form, **params)
    # Returned: the given parameters are stored as given, and the mass form as given.
    for k, v in params.items():
        assert m.parameters[k] == float(v), (k, v)
    assert m.seed_mass_form is bool(seed_mass_form)
    return True


def controller():
    """kwargs of PronkPitchControl: near the controlled gait's, now and then one hostile."""
    return arguments(
        dict(forward_speed=around(0.8, 0.2), apex_height=around(0.29, 0.05),
             speed_gain=st.one_of(st.just(0.15), around(0.15, 0.5)),
             energy_gain=st.one_of(st.just(0.5), around(0.5, 0.5)),
             max_gamma_dif=st.one_of(st.just(math.radians(10)), around(math.radians(10), 0.5)),
             pitch_control=st.sampled_from([True, True, False])),
        dict(forward_speed=st.one_of(hostile_number(0.8), not_a_number),
             apex_height=st.one_of(hostile_number(0.29), not_a_number), speed_gain=special, energy_gain=special,
             max_gamma_dif=st.one_of(special, st.just(2.0)), pitch_control=st.sampled_from(["no", 0, None]),
             controller_model=st.sampled_from([{"body_mass": 14.3}, {"stiffness": -1.0}, {"colour": 1.0}, "model",
                                               {"damping": float("nan")}])))


def call_map(params, policy, z, what):
    P = sm.ReturnMap(sm.models.Pronking(**params), sm.policies.PronkPitchControl(**policy) if policy else None)
    n = P.dim
    if what == "map":
        z1 = P(z)
        assert z1.shape == (n,)
        _finite("P(z)", z1)
    elif what == "jacobian":
        z1, A = P.jacobian(z)
        assert A.shape == (n, n)
        _finite("P.jacobian", [*z1, *A.ravel()])
    elif what == "batch":
        Z1, status = P.batch([z, z], threads=2)
        assert status.shape == (2,) and status[0] == status[1]
        if status[0] == 0:
            np.testing.assert_array_equal(Z1[0], P(z))
    else:
        tr = P.simulate(z, strides=2, dense_dt=2e-3)
        assert len(tr.z) == 3 and np.all(np.diff(tr.t) >= 0)
        _finite("simulate", tr.x)
    return True


@settings(max_examples=80, deadline=None, phases=NO_SHRINK)
@given(kw=arguments(dict(params=st.dictionaries(st.sampled_from(sorted(DEFAULTS)), st.floats(0.9, 1.1), max_size=3).map(
                             lambda d: {k: DEFAULTS[k] * f for k, f in d.items()}),
                         seed_mass_form=st.booleans()),
                    dict(params=parameters(DEFAULTS), seed_mass_form=st.sampled_from(["yes", 1, None]))))
def test_pronking_model(sandbox, kw):
    seed_mass_form = kw["seed_mass_form"]
    out = check(sandbox, call_model, kw["params"], seed_mass_form)
    if not isinstance(seed_mass_form, bool):
        assert out[0] == "raised" and out[1] == "TypeError", out


@settings(max_examples=80, deadline=None, phases=NO_SHRINK)
@given(params=st.one_of(st.just({}), st.just({}), parameters(DEFAULTS)), policy=st.one_of(controller(), st.none()),
       z=vector(Z_PRONK, Z_SCALE, hostile_coordinate), what=st.sampled_from(["map", "jacobian", "batch", "simulate"]))
def test_pronking_strides(sandbox, params, policy, z, what):
    check(sandbox, call_map, params, policy, z, what)


def call_speed_profile(low, high, hold, ramp_strides, steps):
    v = ps.speed_profile(low, high, hold, ramp_strides, steps)
    # Returned: a staircase from low to high, hold strides at each end.
    assert v.ndim == 1 and len(v) == 2 * hold + steps * max(1, ramp_strides // steps)
    assert v[-1] == high and (hold == 0 or v[0] == low)
    return True


@settings(max_examples=80, deadline=None, phases=NO_SHRINK)
@given(kw=arguments(
    dict(low=around(0.35, 0.5), high=around(1.3, 0.5), hold=st.integers(0, 20), ramp_strides=st.integers(1, 60),
         steps=st.integers(1, 8)),
    dict(low=st.one_of(special, not_a_number), high=special, hold=st.sampled_from([-1, 1.5, True, 2 ** 40]),
         ramp_strides=st.sampled_from([0, -3, 2.0]), steps=st.sampled_from([0, -1, 3.5, None]))))
def test_speed_profile(sandbox, kw):
    check(sandbox, call_speed_profile, kw["low"], kw["high"], kw["hold"], kw["ramp_strides"], kw["steps"])


def call_run_scenario(params, speeds, z0, gains):
    r = ps.run_scenario(sm.models.Pronking(**params), speeds, z0, **gains)
    # Returned: one record per completed stride, at most len(speeds); a fall ends the run.
    n = r.strides
    assert n <= len(np.atleast_1d(speeds)) and r.z.shape == (n, 6) and r.torque.shape == (n,)
    assert r.fell or n == len(np.atleast_1d(speeds))
    _finite("run_scenario", r.z)
    s = r.summary()
    assert s["strides"] == n and s["fell"] == r.fell
    return True


@settings(max_examples=40, deadline=None, phases=NO_SHRINK)
@given(params=st.one_of(st.just({}), st.just({}), parameters(DEFAULTS)),
       kw=arguments(
           dict(speeds=st.lists(around(0.8, 0.3), min_size=1, max_size=4),
                z0=st.one_of(st.none(), near(Z_PRONK, Z_SCALE)),
                gains=st.fixed_dictionaries({}, optional=dict(apex_height=around(0.29, 0.1),
                                                              speed_integral_gain=around(0.3, 0.5),
                                                              speed_gain=around(0.15, 0.5),
                                                              energy_gain=around(0.5, 0.5),
                                                              pitch_control=st.booleans()))),
           dict(speeds=st.sampled_from([[], [float("nan")], "fast", [[0.8]], 0.8]),
                z0=vector(Z_PRONK, Z_SCALE, hostile_coordinate),
                gains=st.sampled_from([dict(apex_height=-0.29), dict(speed_gain=float("inf")),
                                       dict(energy_gain="high"), dict(pitch_control="off"),
                                       dict(speed_integral_gain=None)]))))
def test_run_scenario(sandbox, params, kw):
    check(sandbox, call_run_scenario, params, kw["speeds"], kw["z0"], kw["gains"], limit=SCENARIO_LIMIT)


def call_steady_gait(params, policy, z0, strides, tol):
    z, eig, P = ps.steady_gait(sm.models.Pronking(**params), sm.policies.PronkPitchControl(**policy), z0,
                               strides=strides, tol=tol)
    # Returned: the last state of the iteration and the eigenvalues of the exact Jacobian there.
    assert z.shape == (6,) and eig.shape == (6,)
    _finite("steady_gait", [*z, *np.abs(eig)])
    return True


#: Valid kwargs of PronkPitchControl near the controlled gait's (no hostile entries).
VALID_CONTROLLER = st.fixed_dictionaries(dict(forward_speed=around(0.8, 0.1), apex_height=around(0.29, 0.03)))


@settings(max_examples=40, deadline=None, phases=NO_SHRINK)
@given(kw=arguments(dict(params=st.just({}), policy=VALID_CONTROLLER, z0=near(Z_PRONK, Z_SCALE),
                         strides=st.integers(1, 5), tol=st.one_of(st.just(1e-9), st.floats(1e-12, 1e-3))),
                    dict(params=parameters(DEFAULTS), policy=controller(), z0=vector(Z_PRONK, Z_SCALE, hostile_coordinate),
                         strides=st.sampled_from([0, -1, 2.5, True]), tol=special)))
def test_steady_gait(sandbox, kw):
    check(sandbox, call_steady_gait, kw["params"], kw["policy"], kw["z0"], kw["strides"], kw["tol"],
          limit=SCENARIO_LIMIT)


def call_design_inertia(k, m, b, d):
    I = sm.models.Pronking.design_inertia(k, m, b, d)
    # Returned: (28), (1 + sqrt(1 - 2 b^2 / (m k))) m d^2 / 2, a finite normal double (an
    # overflow or underflow of m d^2 is refused), between m d^2 / 2 and m d^2.
    assert math.isfinite(I) and I >= 2.2250738585072014e-308, I
    assert 0.5 * m * d * d * (1 - 1e-15) <= I <= m * d * d * (1 + 1e-15) or not math.isfinite(m * d * d), (I, m, d)
    return True


@settings(max_examples=80, deadline=None, phases=NO_SHRINK)
@given(kw=arguments(dict(k=around(14000.0, 0.5), m=around(13.0, 0.5), b=around(20.0, 0.9), d=around(0.25, 0.5)),
                    dict(k=hostile_number(14000.0), m=hostile_number(13.0), b=hostile_number(20.0),
                         d=hostile_number(0.25))))
def test_design_inertia(sandbox, kw):
    check(sandbox, call_design_inertia, kw["k"], kw["m"], kw["b"], kw["d"])


def test_most_inputs_reach_the_computation():
    assert_reaches_computation("tests/python/test_robustness_pronking.py")
