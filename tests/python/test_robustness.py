"""Hostile inputs through every public call.

Property: each call returns, or raises one of the documented exceptions -- ValueError,
TypeError, a stridemap.StrideError subclass or stridemap.ConvergenceError -- and never
crashes the interpreter or hangs. Returned values are checked too (shapes, finiteness,
the contract of each call), since a silent wrong answer is worse than an exception.

Every call runs in the sandbox worker (sandbox.py): a call that does not return within
its limit, or that kills the worker, fails the example that made it and the session
goes on. The limits are two to three orders of magnitude above the cost of the call
when it works (a stride takes milliseconds; the slowest legitimate calls seen here, strides
at 1e300 m/s that exhaust max_steps with sensitivities, take ~1-2 s).

Hypothesis' deadline cannot interrupt a call that never returns, so it is off
(deadline=None) and the sandbox enforces the wall-clock limits; shrinking is off
because each shrink step of a hang would cost a full limit. The "ci" profile
(conftest.py) is derandomised: the same examples on every run, about 20 s in all plus
the limit of each call that hangs; HYPOTHESIS_PROFILE=fuzz draws new ones.
"""
import math
import os
import re

import numpy as np
import pytest
from hypothesis import Phase, currently_in_test_context, event, example, given, settings
from hypothesis import strategies as st

import stridemap as sm
from conftest import BOUNDING_TD, BOUNDING_Z
from sandbox import describe

NO_SHRINK = (Phase.explicit, Phase.reuse, Phase.generate)
#: Wall-clock limit of one call in the worker, s.
LIMIT = 10.0
#: find_gait runs a continuation (up to hundreds of strides); giving up far from any gait
#: legitimately takes up to ~15 s (e.g. gravity = 1e-300).
GAIT_LIMIT = 40.0


#: Per fuzz target (test id): for each drawn input, whether the call got past argument
#: validation into the computation (it returned, or failed there with a StrideError or
#: ConvergenceError) rather than being rejected (ValueError or TypeError). The session's
#: summary prints the fractions (conftest.py) and assert_reaches_computation checks them.
REACHED = {}


def _test_id():
    return os.environ.get("PYTEST_CURRENT_TEST", "?").rsplit(" ", 1)[0]


def check(sandbox, fn, *args, limit=LIMIT):
    out = sandbox.run(fn, *args, timeout=limit)
    # Statistics (pytest --hypothesis-show-statistics): how many examples got how far.
    reached = out[0] == "returned" or (out[0] == "raised" and out[1] not in ("ValueError", "TypeError"))
    if currently_in_test_context():
        event(out[0] if out[0] != "raised" else out[1] + ": " + out[2][:50])
        event("reached the computation" if reached else "rejected by argument checks")
        REACHED.setdefault(_test_id().split("[")[0], []).append(reached)
    assert out[0] in ("returned", "raised"), f"{fn.__name__}{args!r}: {describe(out)}"
    return out


def assert_reaches_computation(module, minimum=0.5):
    """Every fuzz target of ``module`` that ran sent more than ``minimum`` of its drawn
    inputs past the argument checks (a property whose inputs are all rejected tests only
    the checks)."""
    ran = {k: v for k, v in REACHED.items() if k.startswith(module + "::")}
    if not ran:
        pytest.skip(f"no fuzz target of {module} ran in this session")
    low = {k: f"{sum(v)}/{len(v)}" for k, v in ran.items() if not sum(v) > minimum * len(v)}
    assert not low, f"fuzz targets whose inputs mostly stop at the argument checks: {low}"


#: Per fuzz target (test id): for each drawn input made invalid on purpose (one argument
#: given a value outside its domain), (named, outcome): whether the call raised ValueError or
#: TypeError whose message names that argument. assert_refused_by_name checks the fraction.
NAMED = {}


def names_argument(message, name):
    """Whether ``message`` names the argument ``name`` (as a word: ``mass`` is not named by
    ``body_mass``). pybind11's list of the accepted signatures ("incompatible function
    arguments") spells every argument and names none."""
    if "incompatible function arguments" in message or "incompatible constructor arguments" in message:
        return False
    return re.search(rf"(?<![A-Za-z0-9_]){re.escape(name)}(?![A-Za-z0-9_])", message) is not None


def check_refusal(sandbox, fn, *args, bad=None, limit=LIMIT):
    """:func:`check`, and for a draw made invalid in the argument ``bad`` (None: a valid
    draw), a record in NAMED of whether the call refused it by name."""
    out = check(sandbox, fn, *args, limit=limit)
    if bad is not None:
        named = out[0] == "raised" and out[1] in ("ValueError", "TypeError") and names_argument(out[2], bad)
        if currently_in_test_context():
            event("invalid draw refused by name" if named else "invalid draw NOT refused by name")
        NAMED.setdefault(_test_id().split("[")[0], []).append((named, bad, out[:3]))
    return out


def assert_refused_by_name(module, minimum=0.95):
    """Every fuzz target of ``module`` that drew invalid inputs refused at least ``minimum``
    of them with a ValueError or TypeError naming the argument; returns the fractions."""
    ran = {k: v for k, v in NAMED.items() if k.startswith(module + "::")}
    if not ran:
        pytest.skip(f"no fuzz target of {module} drew an invalid input in this session")
    fractions = {k: sum(n for n, _, _ in v) / len(v) for k, v in ran.items()}
    low = {k: (f"{sum(n for n, _, _ in ran[k])}/{len(ran[k])}",
               [(b, *o[:2], str(o[2])[:160]) for n, b, o in ran[k] if not n][:3])
           for k, f in fractions.items() if f < minimum}
    assert not low, f"fuzz targets whose invalid inputs are not refused by name: {low}"
    return {k: (f, len(ran[k])) for k, f in fractions.items()}


# -- strategies -------------------------------------------------------------------------------
#
# A vector (parameters, state, angles) is drawn in one of three modes: near a working
# point (most of the time, so that strides run through the integrator, events and
# sensitivities), near it with one or two entries replaced by hostile values, or
# hostile throughout.

NAN, INF = float("nan"), float("inf")
SPECIAL = [NAN, INF, -INF, 0.0, -0.0, 5e-324, 1e-300, 1e300, -1e300, 1e10, -1e10, -1.0]
any_float = st.floats(allow_nan=True, allow_infinity=True)
special = st.sampled_from(SPECIAL)
not_a_number = st.sampled_from(["x", None, [1.0, 2.0], {}])
MODES = st.sampled_from(["near", "near", "near", "one", "one", "wild"])
#: True about one time in four (Hypothesis favours the first element of a sampled_from).
RARELY = st.sampled_from([False, False, False, True])


def around(value, rel):
    """value (1 + rel u), u in [-1, 1]: Hypothesis' simplest draw (u = 0) is the value itself."""
    return st.floats(-1.0, 1.0).map(lambda u: value * (1.0 + rel * u))


#: Valid (finite, positive) but extreme parameter magnitudes: stiff or sluggish dynamics.
extreme = st.sampled_from([1e-300, 1e300, 1e-12, 1e12, 1e-6, 1e6, 5e-324])


def hostile_number(default):
    """Extreme magnitudes, special values, the negated default, any float."""
    return st.one_of(extreme.map(lambda f: f if f == 5e-324 else f * default), special,
                     around(-default, 0.5), any_float)


@st.composite
def parameters(draw, defaults):
    """kwargs for a model constructor."""
    mode = draw(st.sampled_from(["default", "default", "near", "near", "one", "wild"]))
    if mode == "default":
        return {}
    if mode == "wild":
        return draw(st.fixed_dictionaries({}, optional={
            k: st.one_of(around(v, 0.3), hostile_number(v), not_a_number) for k, v in defaults.items()}))
    keys = draw(st.lists(st.sampled_from(sorted(defaults)), min_size=1, unique=True))
    out = {k: draw(around(defaults[k], 0.3)) for k in keys}
    if mode == "one":
        k = draw(st.sampled_from(sorted(defaults)))
        out[k] = draw(st.one_of(hostile_number(defaults[k]), not_a_number))
    return out


#: Hostile angles: beyond +-90 deg, exactly there, special values.
hostile_angle = st.one_of(st.floats(-4.0, 4.0), st.sampled_from([math.pi / 2, -math.pi / 2, math.pi]),
                          special, any_float)


@st.composite
def vector(draw, nominal, scale, hostile):
    """A tuple near ``nominal`` (+- ``scale``), with some or all entries from ``hostile``."""
    mode = draw(MODES)
    z = [v + s * draw(st.floats(-1.0, 1.0)) for v, s in zip(nominal, scale)]
    if mode == "one":
        for i in draw(st.lists(st.integers(0, len(z) - 1), min_size=1, max_size=2)):
            z[i] = draw(hostile)
    elif mode == "wild":
        z = [draw(st.one_of(hostile, st.floats(v - 20 * s, v + 20 * s))) for v, s in zip(nominal, scale)]
    return tuple(z)


def near(nominal, scale):
    """A tuple within +- ``scale`` of ``nominal`` (no hostile entries)."""
    return st.tuples(*(st.floats(v - s, v + s) for v, s in zip(nominal, scale)))


@st.composite
def arguments(draw, valid, hostile):
    """kwargs: a valid value for every argument (the strategies of ``valid``), then, about
    one time in five, one argument replaced by a hostile value (from ``hostile``), so that
    most drawn calls get past the argument checks into the computation."""
    kw = {k: draw(v) for k, v in valid.items()}
    if hostile and draw(st.sampled_from([False] * 5 + [True])):
        k = draw(st.sampled_from(sorted(hostile)))
        kw[k] = draw(hostile[k])
    return kw


#: A coordinate far off: below the ground, huge, non-finite.
hostile_coordinate = st.one_of(st.floats(-10.0, 10.0), special, any_float)

SLIP_DEFAULTS = dict(mass=80.0, stiffness=20000.0, leg_length=1.0, gravity=9.81)
BOUNDING_DEFAULTS = dict(mass=20.865, inertia=1.39, hip_to_com=0.276, leg_length=0.323,
                         stiffness=7040.0, gravity=9.81)
SLIP_Z, SLIP_SCALE = (1.0, 3.0), (0.04, 0.5)
BOUNDING_SCALE = (0.003, 0.01, 0.1, 0.1, 0.5)
APEX_Z, APEX_SCALE = (0.3230862520, 0.0, 1.2, -4.685648620), (0.005, 0.02, 0.1, 0.5)


def slip_state():
    return vector(SLIP_Z, SLIP_SCALE, hostile_coordinate)


def bounding_state():
    return vector(tuple(BOUNDING_Z), BOUNDING_SCALE, hostile_coordinate)


def touchdown(nominal):
    return vector(nominal, (0.03,) * len(nominal), hostile_angle)


@st.composite
def stride_case(draw):
    """(kind, model kwargs, touchdown angles, section, z); z is now and then not a state."""
    kind = draw(st.sampled_from(["SLIP", "Bounding", "Bounding"]))
    section = None
    if kind == "SLIP":
        params, td, z = draw(parameters(SLIP_DEFAULTS)), draw(touchdown((0.3,))), draw(slip_state())
    else:
        params, td = draw(parameters(BOUNDING_DEFAULTS)), draw(touchdown(BOUNDING_TD))
        if draw(RARELY):
            section, z = "apex", draw(vector(APEX_Z, APEX_SCALE, hostile_coordinate))
        else:
            z = draw(bounding_state())
    if draw(RARELY):
        z = draw(st.sampled_from(["abcde", (1.0,), None, ((1.0,) * 5,), {}]))
    return kind, params, td, section, z


# -- calls made in the worker (module level, so that they can be sent to it) -------------------

def _policy(td):
    if len(td) == 1:
        return sm.policies.FixedTouchdown(angle=td[0])
    return sm.policies.FixedTouchdown(anterior=td[0], posterior=td[1])


def _map(kind, params, td, section=None, options=None):
    return sm.ReturnMap(getattr(sm.models, kind)(**params), _policy(td), section, **(options or {}))


def _finite(name, a):
    a = np.asarray(a)
    assert np.all(np.isfinite(a)), f"{name} returned non-finite values: {a}"


def call_model(kind, params):
    model = getattr(sm.models, kind)(**params)
    # Returned: every given parameter was a finite positive number and is stored as given.
    values = dict(zip(model.parameter_names, model.parameter_values))
    for k, v in params.items():
        assert isinstance(v, (int, float)) and math.isfinite(v) and v > 0, (k, v)
        assert values[k] == v
    return True


def call_return_map(kind, params, td, section, options, z):
    P = _map(kind, params, td, section, options)
    assert P.dim == len(P.coordinates)
    z1 = P(z)
    assert z1.shape == (P.dim,)
    _finite("P(z)", z1)
    return True


def call_map(kind, params, td, section, z, what, alpha_changes):
    P = _map(kind, params, td, section)
    alpha = None
    if alpha_changes:
        alpha = P.alpha.copy()
        for i, v in alpha_changes:
            alpha[i % len(alpha)] = v
    n, na = P.dim, len(P.alpha_names)
    if what == "map":
        z1 = P(z, alpha)
        assert z1.shape == (n,)
        _finite("P(z)", z1)
    elif what == "jacobian":
        z1, A = P.jacobian(z, alpha)
        assert z1.shape == (n,) and A.shape == (n, n)
        _finite("P.jacobian", [*z1, *A.ravel()])
    elif what == "parameter_jacobian":
        z1, A, B = P.parameter_jacobian(z, alpha)
        assert B.shape == (n, na)
        _finite("P.parameter_jacobian", [*z1, *A.ravel(), *B.ravel()])
    elif what == "energy":
        # E = m g y + m xd^2 / 2 + ...: finite unless the exact value overflows (|z| ~ 1e154+).
        e = P.energy(z)
        assert not math.isnan(e)
        if max(abs(v) for v in z) < 1e100:
            _finite("P.energy", e)
    else:
        x0, p0, phase = P.lift(z)
        _finite("P.lift", [*x0, *p0])
        assert phase in P.model.phase_names
    return True


def call_batch(kind, params, td, section, Z, threads, jacobian):
    P = _map(kind, params, td, section)
    out = P.batch(Z, jacobian=jacobian, threads=threads)
    Z1, status = out[0], out[-1]
    Z = np.asarray(Z, dtype=float)
    assert Z1.shape == Z.shape and status.shape == (len(Z),)
    # The serial counterpart (with Jacobians, the sensitivities take part in the step
    # control, so the strides are those of P.jacobian).
    serial = (lambda z: P.jacobian(z)[0]) if jacobian else P
    for z, z1, s in zip(Z, Z1, status):
        assert int(s) in sm.STATUS
        if s != 0:
            assert np.all(np.isnan(z1))
            continue
        _finite("batch row", z1)
        # A completed row is the serial result.
        np.testing.assert_array_equal(z1, serial(z))
    if jacobian:
        assert out[1].shape == (len(Z), P.dim, P.dim)
    # Every failed row fails serially with the same status (non-finite rows: ValueError).
    for z, s in zip(Z, status):
        if s == 0:
            continue
        try:
            serial(z)
        except sm.StrideError as err:
            assert err.status == sm.STATUS[int(s)], (err.status, sm.STATUS[int(s)])
        except ValueError:
            assert sm.STATUS[int(s)] == "invalid_state"
        else:
            raise AssertionError(f"batch status {sm.STATUS[int(s)]} but P(z) returned")
    return True


def call_simulate(kind, params, td, section, z, strides, dense_dt):
    P = _map(kind, params, td, section)
    tr = P.simulate(z, strides=strides, dense_dt=dense_dt)
    assert tr.x.shape == (len(tr.t), len(P.model.state_names)) and tr.phase.shape == tr.t.shape
    assert np.all(np.diff(tr.t) >= 0.0), "times go backwards"
    _finite("simulate", tr.x)
    assert len(tr.z) == strides + 1
    return True


def call_find_gait(kind, params, speed, td):
    model = getattr(sm.models, kind)(**params)
    g = sm.find_gait(model, forward_speed=speed, touchdown=td)
    # Returned: a fixed point at the requested speed (find_gait's tol = 1e-8).
    assert g.residual <= 1e-8 and g.forward_speed == pytest.approx(speed, abs=1e-8)
    _finite("find_gait", g.z)
    return True


def call_find_gaits(kind, params, speed, td):
    model = getattr(sm.models, kind)(**params)
    r = sm.find_gaits(model, speed, td, samples=3, max_attempts=12)
    # Returned: at most max_attempts solves, all accounted for; every gait a fixed point
    # at the requested speed, no two the same.
    assert r.attempts <= 12 and r.attempts == len(r) + r.duplicates + sum(r.failures.values())
    for g in r:
        _finite("find_gaits", g.z)
        assert np.max(np.abs(g.return_map(g.z) - g.z)) <= 1e-9
        assert g.forward_speed == pytest.approx(speed, abs=1e-9)
    assert all(np.linalg.norm(a.z - b.z) > 1e-5 for i, a in enumerate(r) for b in r.gaits[i + 1:])
    return True


def call_fixed_point(kind, params, td, z0, fix, free, tol):
    P = _map(kind, params, td)
    fp = sm.fixed_point(P, z0, fix=fix, free=free, tol=tol)
    # Returned: every equation holds -- z = P(z) and each fixed coordinate/parameter.
    _finite("fixed_point", fp.z)
    assert fp.residual <= tol
    alpha = np.array([fp.alpha[k] for k in P.alpha_names])
    np.testing.assert_allclose(P(fp.z, alpha), fp.z, atol=max(10 * tol, 1e-7))
    for name, value in fix.items():
        got = fp.z[P.coordinates.index(name)] if name in P.coordinates else fp.alpha[name]
        assert abs(got - value) <= max(10 * tol, 1e-7), (name, got, value)
    return True


def call_dlqr(A, B, Q, R):
    K, P, ev = sm.dlqr(A, B, Q, R)
    A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
    _finite("dlqr", [*K.ravel(), *P.ravel()])
    # Returned: u = -K z stabilises (the documented alternative is ConvergenceError), and
    # the returned closed-loop eigenvalues are those of A - B K. Computed eigenvalues are
    # only accurate to ~eps |A - B K| (backward stability; more for non-normal matrices),
    # hence the scale-aware 1e-6 |A - B K| tolerance, which matters only for badly scaled A.
    M = A - B @ K
    cl = np.linalg.eigvals(M)
    slack = 1e-6 * max(1.0, np.linalg.norm(M))
    assert np.max(np.abs(cl)) < 1.0 + slack, f"closed loop not stable: |eig| = {np.abs(cl)}"
    np.testing.assert_allclose(np.sort(np.abs(ev)), np.sort(np.abs(cl)), rtol=0, atol=slack)
    return True


def call_stability(A):
    s = sm.stability(A)
    A = np.asarray(A, dtype=float)
    assert s.eigenvalues.shape == (A.shape[0],)
    _finite("stability", s.eigenvalues)
    mods = np.abs(s.eigenvalues)
    assert np.all(np.diff(mods) <= 1e-9 * max(1.0, mods[0])), "not by decreasing modulus"
    assert s.spectral_radius == pytest.approx(mods[0], rel=1e-12)
    return True


#: Symmetric bounding gaits (forward speed, touchdown angles), found once per worker.
GAITS = [(1.0, (0.20, 0.2033)), (1.2, (0.20, 0.26))]
_GAITS = {}


def call_controller(which, c, K, K_vel, z_offset):
    """Seed 003 controllers about one of the GAITS."""
    model = sm.models.Bounding()
    if which not in _GAITS:
        speed, td = GAITS[which]
        _GAITS[which] = sm.find_gait(model, forward_speed=speed, touchdown=td)
    g = _GAITS[which]
    policy = sm.policies.BoundingController(g, c=c, K=K, K_vel=K_vel)
    P = sm.ReturnMap(model, policy)
    z = g.z + np.asarray(z_offset, dtype=float)
    z1, A = P.jacobian(z)
    _finite("controller map", [*z1, *A.ravel()])
    return True


# -- the properties -------------------------------------------------------------------------

@settings(max_examples=150, deadline=None, phases=NO_SHRINK)
@given(kind=st.sampled_from(["SLIP", "Bounding"]), data=st.data())
@example(kind="Bounding", data=None)
def test_model_constructors(sandbox, kind, data):
    defaults = SLIP_DEFAULTS if kind == "SLIP" else BOUNDING_DEFAULTS
    params = {"mass": -1.0} if data is None else data.draw(parameters(defaults))
    out = check(sandbox, call_model, kind, params)
    # Negative, zero and non-finite parameters are bad arguments (ValueError).
    if any(isinstance(v, float) and not (math.isfinite(v) and v > 0) for v in params.values()):
        assert out[0] == "raised" and out[1] in ("ValueError", "TypeError"), describe(out)


@st.composite
def options(draw):
    """ReturnMap options: defaults, plausible, or hostile."""
    plausible = {"integrator": st.sampled_from(["cvodes", "arkode"]), "rtol": st.floats(1e-12, 1e-4),
                 "atol": st.floats(1e-12, 1e-4), "max_phase_time": st.floats(0.01, 10.0),
                 "max_steps": st.integers(10, 10 ** 5), "max_events": st.integers(1, 60)}
    hostile = {"integrator": st.sampled_from(["euler", 3, None]), "rtol": st.one_of(special, not_a_number),
               "atol": special, "max_phase_time": st.one_of(st.floats(1e-6, 1e-3), special),
               "max_steps": st.sampled_from([-1, 0, 1, 2 ** 40, 1.5]), "max_events": st.sampled_from([-1, 0, 2 ** 40])}
    keys = draw(st.lists(st.sampled_from(sorted(plausible)), unique=True))
    out = {k: draw(plausible[k]) for k in keys}
    if keys and draw(st.booleans()):
        k = draw(st.sampled_from(keys))
        out[k] = draw(hostile[k])
    return out


@settings(max_examples=100, deadline=None, phases=NO_SHRINK)
@given(case=stride_case(), options=options(),
       section=st.sampled_from([None, None, None, "apex", "anterior_touchdown", "foo", 3]))
# Found by this test: a stance longer than max_phase_time (documented: NoLiftoffError).
@example(case=("SLIP", {}, (0.3,), None, (1.0, 3.0)), options={"max_phase_time": 0.15}, section=None)
@example(case=("Bounding", {}, BOUNDING_TD, None, tuple(BOUNDING_Z)), options={"max_phase_time": 0.1}, section=None)
def test_return_map_construction_and_options(sandbox, case, options, section):
    kind, params, td, _, z = case
    if section in ("apex", "anterior_touchdown") and kind == "SLIP":
        section = "apex"
    elif section == "apex":
        z = APEX_Z
    elif section == "anterior_touchdown":
        z = tuple(BOUNDING_Z)
    check(sandbox, call_return_map, kind, params, td, section, options, z)


alpha_changes = st.lists(st.tuples(st.integers(0, 20), st.one_of(special, any_float, st.floats(-2, 2))),
                         min_size=1, max_size=2)


@pytest.mark.parametrize("what", ["map", "jacobian", "parameter_jacobian", "energy", "lift"])
@settings(max_examples=150, deadline=None, phases=NO_SHRINK)
@given(case=stride_case(), changes=st.one_of(st.just([]), st.just([]), st.just([]), alpha_changes))
def test_stride_evaluations(sandbox, what, case, changes):
    kind, params, td, section, z = case
    check(sandbox, call_map, kind, params, td, section, z, what, changes)


@settings(max_examples=80, deadline=None, phases=NO_SHRINK)
@given(case=stride_case(), extra=st.lists(bounding_state(), max_size=3),
       threads=st.sampled_from([None, 1, 2, 3]), jacobian=st.booleans())
def test_batch(sandbox, case, extra, threads, jacobian):
    kind, params, td, section, z = case
    Z = [z]
    if kind == "Bounding" and section is None:
        Z += extra
    check(sandbox, call_batch, kind, params, td, section, Z, threads, jacobian)


@settings(max_examples=100, deadline=None, phases=NO_SHRINK)
@given(case=stride_case(), strides=st.integers(1, 3),
       dense_dt=st.one_of(st.just(1e-3), st.floats(1e-4, 0.1), st.sampled_from([0.0, NAN, -1.0])))
def test_simulate(sandbox, case, strides, dense_dt):
    kind, params, td, section, z = case
    check(sandbox, call_simulate, kind, params, td, section, z, strides, dense_dt)


@pytest.mark.parametrize("case, dense_dt", [
    (("Bounding", {"inertia": 1e-300}, BOUNDING_TD, None, tuple(BOUNDING_Z)), 1e-3),
    (("SLIP", {"gravity": 7.305858989953343, "mass": 1e-300}, (0.3,), None, (0.9626669149493203, 3.029627501558103)),
     1e-4),
], ids=["bounding-inertia=1e-300", "slip-mass=1e-300"])
def test_simulate_found_cases(sandbox, case, dense_dt):
    # Found by test_simulate (fuzz profile): dynamics too fast to resolve. P(z) raises
    # IntegratorError after max_steps at once; the dense record must stop as well.
    check(sandbox, call_simulate, *case, 1, dense_dt)


@settings(max_examples=12, deadline=None, phases=NO_SHRINK)
@given(kind=st.sampled_from(["SLIP", "Bounding"]), data=st.data())
def test_find_gait(sandbox, kind, data):
    if kind == "SLIP":
        params = data.draw(parameters(SLIP_DEFAULTS), "params")
        speed = data.draw(st.one_of(around(3.0, 0.05), around(3.0, 0.05), special, any_float), "speed")
        td = data.draw(st.one_of(touchdown((0.3,)), hostile_angle), "touchdown")
    else:
        params = data.draw(parameters(BOUNDING_DEFAULTS), "params")
        speed = data.draw(st.one_of(around(1.2, 0.1), around(1.2, 0.1), special, any_float), "speed")
        td = data.draw(touchdown(BOUNDING_TD), "touchdown")
    check(sandbox, call_find_gait, kind, params, speed, td, limit=GAIT_LIMIT)


@settings(max_examples=8, deadline=None, phases=NO_SHRINK)
@given(kind=st.sampled_from(["SLIP", "Bounding"]), data=st.data())
def test_find_gaits(sandbox, kind, data):
    if kind == "SLIP":
        params = data.draw(parameters(SLIP_DEFAULTS), "params")
        speed = data.draw(st.one_of(around(3.0, 0.05), around(3.0, 0.05), special, any_float), "speed")
        td = data.draw(st.one_of(touchdown((0.3,)), hostile_angle), "touchdown")
    else:
        params = data.draw(parameters(BOUNDING_DEFAULTS), "params")
        speed = data.draw(st.one_of(around(1.2, 0.1), around(1.2, 0.1), special, any_float), "speed")
        td = data.draw(touchdown(BOUNDING_TD), "touchdown")
    check(sandbox, call_find_gaits, kind, params, speed, td, limit=2 * GAIT_LIMIT)


@settings(max_examples=60, deadline=None, phases=NO_SHRINK)
@given(z0=bounding_state(), td=touchdown(BOUNDING_TD),
       xd=st.one_of(around(1.2, 0.05), around(1.2, 0.05), special, any_float),
       extra=st.sampled_from([{}, {}, {"theta": -0.023}, {"touchdown_posterior": 0.26}]),
       free=st.sampled_from([(), (), ("touchdown_posterior",), ("stiffness",)]),
       tol=st.one_of(st.just(1e-8), st.just(1e-8), st.floats(1e-12, 1e-4), special))
def test_fixed_point(sandbox, z0, td, xd, extra, free, tol):
    check(sandbox, call_fixed_point, "Bounding", {}, td, z0, {"xd": xd, **extra}, free, tol)


@st.composite
def matrix(draw, n, m, nominal=None):
    """n x m, entries in [-3, 3] (or ``nominal``), some hostile entries now and then."""
    mode = draw(MODES)
    if nominal is not None and mode == "near":
        return nominal
    A = [[draw(st.floats(-3, 3)) for _ in range(m)] for _ in range(n)]
    if mode == "one":
        A[draw(st.integers(0, n - 1))][draw(st.integers(0, m - 1))] = draw(
            st.one_of(special, any_float, st.sampled_from([1e150, -1e150, 1e-150])))
    elif mode == "wild":
        A = [[draw(st.one_of(st.floats(-3, 3), special, any_float)) for _ in range(m)] for _ in range(n)]
    return A


@st.composite
def lqr_problem(draw):
    n, m = draw(st.integers(1, 4)), draw(st.integers(1, 3))
    A, B = draw(matrix(n, n)), draw(matrix(n, m))
    Q, R = draw(matrix(n, n, np.eye(n).tolist())), draw(matrix(m, m, np.eye(m).tolist()))
    if draw(RARELY):   # a shape mismatch
        B = draw(matrix(n + 1, m))
    return A, B, Q, R


@settings(max_examples=200, deadline=None, phases=NO_SHRINK)
@given(problem=lqr_problem())
def test_dlqr(sandbox, problem):
    check(sandbox, call_dlqr, *problem)


@settings(max_examples=150, deadline=None, phases=NO_SHRINK)
@given(n=st.integers(0, 6), data=st.data())
def test_stability(sandbox, n, data):
    cols = data.draw(st.sampled_from([n, n, n, n + 1]))
    A = data.draw(matrix(n, cols)) if n else []
    check(sandbox, call_stability, A)


@settings(max_examples=60, deadline=None, phases=NO_SHRINK)
@given(gait=st.sampled_from([0, 1]),
       c=st.one_of(st.floats(-2, 2), st.floats(-2, 2), special, any_float),
       K=st.one_of(st.just(0.0), st.floats(0, 1), special),
       K_vel=st.one_of(st.just(0.0), st.floats(-1, 1), special),
       z_offset=vector((0.0,) * 5, tuple(s / 10 for s in BOUNDING_SCALE), special))
def test_bounding_controllers(sandbox, gait, c, K, K_vel, z_offset):
    check(sandbox, call_controller, gait, c, K, K_vel, z_offset)


# -- the converse: valid inputs near each gait succeed ------------------------------------------
#
# The properties above accept any documented exception, so a regression that made good
# strides raise would pass them. Here every input is valid and close to a known gait,
# where every call completes (the neighbourhoods are a few times smaller than the
# distances at which the first failures appear in the properties above): each call must
# return, with results that keep their contract.

#: (model factory, policy factory, section, gait state, neighbourhood half-widths)
NEAR_GAITS = {
    "slip": (lambda: sm.models.SLIP(), lambda: sm.policies.FixedTouchdown(angle=0.3), None, (1.0, 2.9907541507601008),
             (1e-3, 1e-2)),
    "bounding": (lambda: sm.models.Bounding(), lambda: sm.policies.FixedTouchdown(anterior=0.2, posterior=0.26), None,
                 tuple(BOUNDING_Z), (1e-4, 1e-4, 1e-3, 1e-3, 1e-2)),
    "bounding-apex": (lambda: sm.models.Bounding(), lambda: sm.policies.FixedTouchdown(anterior=0.2, posterior=0.26),
                      "apex", APEX_Z, (1e-4, 1e-4, 1e-3, 1e-2)),
    "pronking": (lambda: sm.models.Pronking(), lambda: sm.policies.PronkPitchControl(0.8, 0.29), None,
                 (0.28667, -0.00119, 0.69585, 0.01308, 0.14661, 0.19697), (1e-3, 1e-3, 1e-2, 1e-2, 1e-3, 1e-3)),
    "minitaur": (lambda: sm.models.Minitaur(), lambda: sm.policies.VirtualPivot(), None,
                 (3.1784, 0.1305, 0.0288, -16.6392, 12.4912, -6.7321), (1e-4, 1e-4, 1e-4, 1e-3, 1e-3, 1e-3)),
}


def call_near_gait(name, z, what):
    model, policy, section, z_gait, _ = NEAR_GAITS[name]
    P = sm.ReturnMap(model(), policy(), section)
    n = P.dim
    if what == "map":
        _finite("P(z)", P(z))
    elif what == "jacobian":
        z1, A, B = P.parameter_jacobian(z)
        assert A.shape == (n, n) and B.shape == (n, len(P.alpha_names))
        _finite("P.parameter_jacobian", [*z1, *A.ravel(), *B.ravel()])
    elif what == "batch":
        Z1, status = P.batch([z, z_gait], threads=2)
        assert list(status) == [0, 0], [sm.STATUS[int(s)] for s in status]
        np.testing.assert_array_equal(Z1[0], P(z))
    elif what == "simulate":
        tr = P.simulate(z, strides=2)
        assert len(tr.z) == 3
        _finite("simulate", tr.x)
    else:
        fp = sm.fixed_point(P, z, tol=1e-8)
        assert fp.residual <= 1e-8
    return True


@st.composite
def near_gait_case(draw):
    name = draw(st.sampled_from(sorted(NEAR_GAITS)))
    _, _, _, z, scale = NEAR_GAITS[name]
    what = draw(st.sampled_from(["map", "jacobian", "batch", "simulate"] + (["fixed_point"] if name == "bounding" else [])))
    return name, draw(near(z, scale)), what


@settings(max_examples=100, deadline=None, phases=NO_SHRINK)
@given(case=near_gait_case())
def test_valid_inputs_near_each_gait_succeed(sandbox, case):
    out = check(sandbox, call_near_gait, *case)
    assert out[0] == "returned", f"call_near_gait{case!r}: {describe(out)}"
