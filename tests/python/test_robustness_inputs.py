"""Bad inputs refused at the door (the property and the sandbox of test_robustness.py):
every call returns a result that keeps its contract or raises a documented exception,
and a draw made invalid on purpose -- one argument given a value outside its domain --
is refused with a ValueError or TypeError whose message names that argument. The last
test asserts that fraction (>= 95 % per target) over the invalid draws of this module.

The calls: the model constructors and Pronking.passive, the pickle states of the models,
the constrained dynamics of seed 001, the plotting helpers' axes, the walking criteria,
the design rule of seed 000 and the flight map of seed 003 (determinant and factored map).
About two draws in three are invalid, so that each target measures the refusals on a
hundred or so of them; the valid ones go through the computation.
"""
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import stridemap as sm
from test_robustness import NO_SHRINK, assert_refused_by_name, check_refusal

NAN, INF = float("nan"), float("inf")
HUGE = 10 ** 400        # a Python int beyond the float range
#: Values no real-number argument takes.
NOT_REAL = st.sampled_from(["x", None, True, 1 + 1j, [1.0], {}, HUGE, -HUGE, np.complex128(2 + 1j)])
#: Values no finite real argument takes.
NOT_FINITE = st.one_of(NOT_REAL, st.sampled_from([NAN, INF, -INF]))
#: Values no positive argument (mass, length, stiffness, tolerance) takes.
NOT_POSITIVE = st.one_of(NOT_FINITE, st.sampled_from([0.0, -0.0, -1.0, -1e-300, -1e300]))
#: Values no non-negative argument (damping) takes.
NEGATIVE_OR_NOT_FINITE = st.one_of(NOT_FINITE, st.sampled_from([-1.0, -1e-300, -1e300]))
#: Values no leg angle from the vertical takes (|angle| >= pi/2, the toe above the hip).
NOT_A_LEG_ANGLE = st.one_of(NOT_FINITE, st.sampled_from([math.pi / 2, -math.pi / 2, 1.6, -3.0, 1e300, -1e300]))
#: Values no roll limit of the supporting legs takes (rad, in (0, pi/2): 10 is 10 deg given in rad).
NOT_A_ROLL_LIMIT = st.one_of(NOT_POSITIVE, st.sampled_from([10.0, math.pi / 2, 2.0, 1e300]))
#: Valid magnitudes, extreme ones included: the call returns or raises, never returns inf/NaN.
MAGNITUDES = st.sampled_from([1e-300, 1e-12, 1e-3, 1e3, 1e12, 1e300])


def around(value, rel=0.3):
    return st.floats(-1.0, 1.0).map(lambda u: value * (1.0 + rel * u))


@st.composite
def draw_call(draw, valid, invalid, p_invalid=2 / 3):
    """(kwargs, bad): a valid value for each argument (``valid``: name -> strategy); with
    probability ``p_invalid`` one argument (``bad``) replaced by a value from ``invalid``."""
    kw = {k: draw(v) for k, v in valid.items()}
    bad = None
    if invalid and draw(st.floats(0.0, 1.0)) < p_invalid:
        bad = draw(st.sampled_from(sorted(invalid)))
        kw[bad] = draw(invalid[bad])
    return kw, bad


def _finite(name, a):
    a = np.asarray(a, dtype=float)
    assert np.all(np.isfinite(a)), f"{name}: non-finite result {a}"


# -- model constructors -------------------------------------------------------------------

SLIP_VALID = dict(mass=around(80.0), stiffness=around(20000.0), leg_length=around(1.0), gravity=around(9.81))
BOUNDING_VALID = dict(mass=around(20.865), inertia=around(1.39), hip_to_com=around(0.276), leg_length=around(0.323),
                      stiffness=around(7040.0), gravity=around(9.81))
MINITAUR_VALID = dict(mass=around(2.3), inertia=around(0.027232), hip_spacing=around(0.4344), gravity=around(9.8),
                      start_x=st.floats(-1.0, 1.0))
PRONKING_VALID = {k: around(v) if v else st.just(0.0) for k, v in sm.studies.pronking.PRONKING_DEFAULTS.items()}
PRONKING_NONNEGATIVE = ("damping", "leg_mass", "leg_inertia", "leg_com")
MODELS = {
    "SLIP": (SLIP_VALID, {k: NOT_POSITIVE for k in SLIP_VALID}),
    "Bounding": (BOUNDING_VALID, {k: NOT_POSITIVE for k in BOUNDING_VALID}),
    "Minitaur": (MINITAUR_VALID, {**{k: NOT_POSITIVE for k in MINITAUR_VALID}, "start_x": NOT_FINITE,
                                  "leg": st.sampled_from(["leg", 1.0, (0.1, 0.2, 0.025)]),
                                  "terrain": st.sampled_from(["flat", 0.0, [0.0]])}),
    "Pronking": (PRONKING_VALID, {k: NEGATIVE_OR_NOT_FINITE if k in PRONKING_NONNEGATIVE else NOT_POSITIVE
                                  for k in PRONKING_VALID}),
    # the passive pronk: no damping, massless legs; a value for one of them is an error
    "Pronking.passive": ({k: v for k, v in PRONKING_VALID.items() if k not in sm.studies.pronking.PASSIVE_CHANGES},
                         {**{k: st.one_of(st.sampled_from([1.0, 1e-6, 20.0]), NEGATIVE_OR_NOT_FINITE)
                             for k in sm.studies.pronking.PASSIVE_CHANGES},
                          "body_mass": NOT_POSITIVE, "stiffness": NOT_POSITIVE}),
}


def call_model(kind, kw):
    if kind == "Pronking.passive":
        m = sm.models.Pronking.passive(**kw)
        assert m.parameters["leg_mass"] == m.parameters["damping"] == m.parameters["leg_inertia"] == 0.0
    else:
        m = getattr(sm.models, kind)(**kw)
    # Returned: every given parameter is stored as given (a float, finite).
    values = dict(zip(m.parameter_names, m.parameter_values))
    for k, v in kw.items():
        if k in values:
            assert values[k] == float(v), (k, v, values[k])
    _finite("parameters", m.parameter_values)
    return True


@settings(max_examples=150, deadline=None, phases=NO_SHRINK)
@given(kind=st.sampled_from(sorted(MODELS)), data=st.data())
def test_model_constructors(sandbox, kind, data):
    kw, bad = data.draw(draw_call(*MODELS[kind]))
    check_refusal(sandbox, call_model, kind, kw, bad=bad)


# -- pickle states ------------------------------------------------------------------------

def _model(kind):
    return {"SLIP": sm.models.SLIP, "Bounding": sm.models.Bounding, "Minitaur": sm.models.Minitaur,
            "Pronking": sm.models.Pronking}[kind]


def call_setstate(kind, state, built):
    """__setstate__ with a (corrupted) state on a new object, or on a built model."""
    cls = _model(kind)
    obj = cls() if built else cls.__new__(cls)
    try:
        obj.__setstate__(state)
    except (ValueError, TypeError) as e:
        # Refused: the message names the model too.
        assert kind in str(e), f"the message does not name {kind}: {e}"
        raise
    # Returned: the state was a valid one, on a new object, and it holds it.
    assert not built, "__setstate__ on a built model returned"
    assert list(obj.parameter_values) == list(state[0])
    return True


@st.composite
def pickle_state(draw):
    """(kind, state, built, bad): a model's own state, or one corrupted: a wrong container,
    size or entry type, a parameter out of range, a NumPy array (the states hold floats),
    or a valid state given to an already built model."""
    kind = draw(st.sampled_from(["SLIP", "Bounding", "Minitaur", "Pronking"]))
    state = list(_model(kind)().__getstate__())
    params = list(state[0])
    how = draw(st.sampled_from(["valid", "entry", "entry", "size", "container", "array", "tuple", "extra",
                                "built", "item"]))
    if how == "valid":
        return kind, tuple(state), False, None
    if how == "built":
        return kind, tuple(state), True, "__setstate__"
    if how == "entry":
        i = draw(st.integers(0, len(params) - 1))
        params[i] = draw(st.sampled_from([NAN, INF, "x", None, 1, True, -1.0 if i < 4 else NAN]))
    elif how == "size":
        params = params[:-1] if draw(st.booleans()) else params + [1.0]
    elif how == "container":
        params = draw(st.sampled_from(["params", None, 3.0, {"mass": 1.0}]))
    elif how == "array":
        params = np.array(params)
    elif how == "tuple":
        return kind, draw(st.sampled_from(["state", None, [params], 1.0])), False, "state"
    elif how == "extra" or (how == "item" and len(state) == 1):
        return kind, tuple(state) + (1.0,), False, "state"
    elif how == "item":          # the pronk's mass form, the Minitaur's leg or terrain
        state[draw(st.integers(1, len(state) - 1))] = draw(st.sampled_from(["x", None, 1.0, 0]))
        return kind, tuple(state), False, "state"
    state[0] = params
    return kind, tuple(state), False, "state"


@settings(max_examples=120, deadline=None, phases=NO_SHRINK)
@given(case=pickle_state())
def test_pickle_states(sandbox, case):
    kind, state, built, bad = case
    check_refusal(sandbox, call_setstate, kind, state, built, bad=bad)


# -- constrained dynamics (seed 001) ------------------------------------------------------

def _pendulum():
    """The pinned pendulum of the README: A, C, u, g, E, h, and its accelerations xdd."""
    M, J, p, g0, th, thd = 1.3, 0.02, 0.35, 9.81, 0.7, -1.3
    A = np.diag([M, M, J])
    C = np.array([[0.0], [0.0], [1.0]])
    g = np.array([0.0, -M * g0, 0.0])
    E = np.array([[1, 0, -p * np.cos(th)], [0, 1, -p * np.sin(th)]])
    h = np.array([p * np.sin(th) * thd ** 2, -p * np.cos(th) * thd ** 2])
    return dict(A=A, C=C, u=np.array([0.4]), g=g, E=E, h=h)


def _bad_array(nominal, name):
    """Corruptions of an array argument: a dimension added or dropped, a wrong length, a
    non-finite, complex or boolean entry, not an array at all."""
    a = np.asarray(nominal, dtype=float)
    options = [a[None], a.ravel()[:-1] if a.size > 1 else np.zeros(3), np.append(a.ravel(), 1.0), "A",
               None, a.astype(complex) * (1 + 1j), np.where(a == a, NAN, a), np.ones(a.shape, bool), [[1.0], [1.0, 2.0]]]
    if a.ndim == 2:
        # a coordinate short: E a column short, A and C a row short (E a row short is one
        # constraint fewer, whose h is then the argument that disagrees)
        options += [a[:, :-1] if name == "E" else a[:-1], a[0]]
    return st.sampled_from(options)


FUNCTIONS = {
    "accelerations": ("A", "C", "u", "g", "E", "h"),
    "minimum_norm_torque": ("A", "C", "g", "E", "h", "xdd"),
    "projector": ("A", "E"),
    "complement_basis": ("E",),
    "reduced_equation": ("A", "C", "g", "E", "xdd"),
}


def call_constrained(what, kw):
    out = getattr(sm.constrained, what)(**kw)
    if what == "accelerations":
        _finite("xdd", out[0])
        _finite("f", out[1])
    elif what == "reduced_equation":
        _finite("QC", out.QC)
    else:
        _finite(what, out)
    return True


@settings(max_examples=150, deadline=None, phases=NO_SHRINK)
@given(what=st.sampled_from(sorted(FUNCTIONS)), data=st.data())
def test_constrained(sandbox, what, data):
    nominal = _pendulum()
    xdd = sm.constrained.accelerations(**nominal)[0]
    nominal["xdd"] = xdd
    names = FUNCTIONS[what]
    valid = {k: st.just(nominal[k]) for k in names}
    kw, bad = data.draw(draw_call(valid, {k: _bad_array(nominal[k], k) for k in names}, p_invalid=0.8))
    if what == "complement_basis" and bad == "E" and isinstance(kw["E"], np.ndarray) and kw["E"].shape == (2, 2):
        bad = None      # E a column short is a valid E of two coordinates
    check_refusal(sandbox, call_constrained, what, kw, bad=bad)


def call_floor(f, normal, tangential, mu):
    r = sm.constrained.floor_conditions(f, normal, tangential, mu)
    _finite("floor_conditions", [*r.normal_force, *r.tangential_force, *r.friction_margin])
    return True


@settings(max_examples=120, deadline=None, phases=NO_SHRINK)
@given(data=st.data())
def test_floor_conditions(sandbox, data):
    f = [1.0, 10.0, -2.0, 12.0]
    valid = dict(f=st.just(f), normal=st.just([1, 3]), tangential=st.just([[0], [2]]),
                 mu=st.sampled_from([0.0, 0.5, 1.0]))
    invalid = dict(f=st.sampled_from([[f], "f", None, [1.0, NAN, 1.0, 2.0], [1 + 1j] * 4, [f[:2], f[2:]]]),
                   normal=st.sampled_from([[10, 3], [-1, 3], [1.5, 3], [True, 3], "13", 1, [1, 1], [[1], 3],
                                           [1, 2 ** 40]]),
                   tangential=st.sampled_from([[[5], [2]], [[0, 2, 3], []], [[0]], "x", [0, 2], [[1], [2]],
                                               [["a"], [2]], [[-1], [2]]]),
                   mu=NEGATIVE_OR_NOT_FINITE)
    kw, bad = data.draw(draw_call(valid, invalid))
    check_refusal(sandbox, call_floor, kw["f"], kw["normal"], kw["tangential"], kw["mu"], bad=bad)


# -- plotting: the axes ------------------------------------------------------------------

_TRAJECTORY = {}


def call_plot(what, ax_spec):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    if "tr" not in _TRAJECTORY:
        P = sm.ReturnMap(sm.models.SLIP(), sm.policies.FixedTouchdown(angle=0.3))
        _TRAJECTORY["tr"] = P.simulate([1.0, 2.9907541507601008], strides=1)
    tr = _TRAJECTORY["tr"]
    ax = plt.subplots(ax_spec[1], 1)[1] if isinstance(ax_spec, tuple) and ax_spec[0] == "axes" else ax_spec
    try:
        if what == "trajectory":
            fig = sm.plotting.plot_trajectory(tr, ax)
        else:
            fig = sm.plotting.plot_eigenvalues([0.5 + 0.2j, 0.5 - 0.2j, 0.9], ax)
        assert fig.axes
    finally:
        plt.close("all")
    return True


@settings(max_examples=60, deadline=None, phases=NO_SHRINK)
@given(what=st.sampled_from(["trajectory", "eigenvalues"]), data=st.data())
def test_plot_axes(sandbox, what, data):
    # the SLIP's trajectory has 3 plotted states (y, xd, yd): 1 or 3 axes, or none
    good = [None, ("axes", 1)] + ([("axes", 3)] if what == "trajectory" else [])
    bad = ["x", 3, 1.5, [1, 2], [], {}, ("not", "axes"), np.zeros(2)]
    kw, name = data.draw(draw_call(dict(ax=st.sampled_from(good)), dict(ax=st.sampled_from(bad))))
    check_refusal(sandbox, call_plot, what, kw["ax"], bad=name)


# -- walking criteria (seed 001) ---------------------------------------------------------

def _not_a_list(v):
    return not isinstance(v, list)


WALKING = {
    "max_period_pace": (dict(b=around(7.73), xi_limit=around(math.radians(10))),
                        dict(b=NOT_POSITIVE, xi_limit=NOT_A_ROLL_LIMIT)),
    "b_from_max_period": (dict(T_max=around(0.85), xi_limit=around(math.radians(10))),
                          dict(T_max=NOT_POSITIVE, xi_limit=NOT_A_ROLL_LIMIT)),
    "max_period_pace_linear": (dict(a=around(20.0), b=around(7.73), xi_limit=around(math.radians(10))),
                               dict(a=NOT_POSITIVE, b=NOT_POSITIVE,
                                    xi_limit=st.one_of(NOT_A_ROLL_LIMIT, st.just(0.5)))),   # 0.5 >= b/a
    # T and V broadcast over arrays: a list of one period is valid for them
    "max_stride": (dict(U_limit=st.one_of(around(1.15), MAGNITUDES), J=around(0.0153), l=around(0.3), T=around(0.8)),
                   dict(U_limit=NOT_POSITIVE, J=NOT_POSITIVE, l=NOT_POSITIVE, T=NOT_POSITIVE.filter(_not_a_list))),
    "optimal_period": (dict(gait=st.sampled_from(["trot", "pace"]), V=st.one_of(around(0.3), MAGNITUDES)),
                       dict(gait=st.sampled_from(["crawl", None, 3, "Trot"]), V=NOT_POSITIVE.filter(_not_a_list))),
    "PaceRoll": ({k: around(v) for k, v in dict(m1=1.02, p1=0.15, J1=0.00765, l1=0.3, m2=6.48, p2=0.0746,
                                               J2=0.027).items()},
                 {**{k: NOT_POSITIVE for k in ("m1", "l1", "m2", "p2")},
                  **{k: NEGATIVE_OR_NOT_FINITE for k in ("p1", "J1", "J2")}}),
}


def call_walking(what, kw):
    W = sm.studies.walking
    if what == "PaceRoll":
        r = W.PaceRoll(**kw)
        _finite("PaceRoll", [r.J, r.a, r.b, r.a_linearised])
        return True
    out = getattr(W, what)(**kw)
    _finite(what, out)
    if what == "max_period_pace":
        # Returned: (10), T = sqrt(32 xi_limit / b)
        assert out == math.sqrt(32.0 * float(kw["xi_limit"]) / float(kw["b"]))
    return True


@settings(max_examples=150, deadline=None, phases=NO_SHRINK)
@given(what=st.sampled_from(sorted(WALKING)), data=st.data())
def test_walking(sandbox, what, data):
    kw, bad = data.draw(draw_call(*WALKING[what]))
    check_refusal(sandbox, call_walking, what, kw, bad=bad)


# -- the design rule of seed 000 ---------------------------------------------------------

def call_design_inertia(kw):
    I = sm.models.Pronking.design_inertia(**kw)
    # Returned: (28), finite and positive (an overflow or underflow of m d^2 is refused).
    assert math.isfinite(I) and I > 0.0, I
    return True


@settings(max_examples=100, deadline=None, phases=NO_SHRINK)
@given(data=st.data())
def test_design_inertia(sandbox, data):
    valid = dict(stiffness=st.one_of(around(14000.0), MAGNITUDES), mass=st.one_of(around(13.0), MAGNITUDES),
                 damping=st.one_of(st.just(0.0), around(20.0, 0.9)), half_hip_spacing=st.one_of(around(0.25), MAGNITUDES))
    invalid = dict(stiffness=NOT_POSITIVE, mass=NOT_POSITIVE, half_hip_spacing=NOT_POSITIVE,
                   damping=st.one_of(NEGATIVE_OR_NOT_FINITE, st.sampled_from([1e4, 1e300])))   # 2 b^2 > m k
    kw, bad = data.draw(draw_call(valid, invalid))
    if bad is None and 2.0 * float(kw["damping"]) ** 2 > float(kw["mass"]) * float(kw["stiffness"]):
        bad = "damping"    # a valid-looking draw that is not: no real inertia satisfies (25)
    check_refusal(sandbox, call_design_inertia, kw, bad=bad)


# -- the flight map of seed 003 ----------------------------------------------------------

_GAIT = {}


def _gait():
    if "g" not in _GAIT:
        _GAIT["g"] = sm.find_gait(sm.models.Bounding(), forward_speed=1.2, touchdown=(0.20, 0.26))
    return _GAIT["g"]


def _liftoff_state(g):
    return np.array([e for e in g.events if e["guard"] == "liftoff_posterior"][0]["x"][1:])


def call_flight(what, kw):
    from stridemap.studies.bounding import determinant as D
    g = _gait()
    if what == "flight_time":
        T = D.flight_time(g.model, kw["z0"], kw["gamma_a"], kw["t_max"])
        assert T > 0.0 and math.isfinite(T)
    elif what == "constant_law":
        assert D.constant_law(kw["gamma_a"]).value(np.zeros(5)) == float(kw["gamma_a"])
    elif what == "symmetric_law":
        law = D.symmetric_law(g.model, kw["gamma_a_bar"], kw["gamma_p_lo_bar"], kw["c"])
        det, d1, d2, T = D.flight_map_determinant(g.model, _liftoff_state(g), law)
        _finite("flight_map_determinant", [det, d1, d2, T])
    else:
        F = sm.studies.bounding.FactoredMap(g, kw["c"], posterior=kw["posterior"])
        _finite("P1", F.P1(g.z))
    return True


FLIGHT = {
    "flight_time": (dict(z0=st.just("liftoff"), gamma_a=around(0.2, 0.2), t_max=st.sampled_from([1.0, 10.0])),
                    dict(z0=st.sampled_from([[0.3] * 4, "z0", [NAN] * 5, [[0.3] * 5], None,
                                             # a pitch rate of 1e12 rad/s: too fast to bracket (was a hang)
                                             [0.3, 0.0, 1.0, 1.0, 1e12]]),
                         gamma_a=NOT_A_LEG_ANGLE, t_max=NOT_POSITIVE)),
    "constant_law": (dict(gamma_a=around(0.2, 0.5)), dict(gamma_a=NOT_A_LEG_ANGLE)),
    "symmetric_law": (dict(gamma_a_bar=around(0.2, 0.1), gamma_p_lo_bar=around(-0.2, 0.1), c=st.floats(-1.0, 1.0)),
                      dict(gamma_a_bar=NOT_A_LEG_ANGLE, gamma_p_lo_bar=NOT_A_LEG_ANGLE,
                           c=st.one_of(NOT_FINITE, st.sampled_from([1e300, -1e300])))),
    "FactoredMap": (dict(c=st.floats(-1.0, 1.0), posterior=st.sampled_from([None, 0.26])),
                    dict(c=NOT_FINITE, posterior=NOT_A_LEG_ANGLE.filter(lambda v: v is not None))),   # None: (32)
}


@settings(max_examples=120, deadline=None, phases=NO_SHRINK)
@given(what=st.sampled_from(sorted(FLIGHT)), data=st.data())
def test_flight_map(sandbox, what, data):
    kw, bad = data.draw(draw_call(*FLIGHT[what]))
    if kw.get("z0") == "liftoff":
        kw["z0"] = [0.32065, 0.02338, 1.2, 0.04942, -4.68565]   # the gait's posterior liftoff state, rounded
    check_refusal(sandbox, call_flight, what, kw, bad=bad, limit=40.0)


def test_invalid_draws_are_refused_by_name():
    fractions = assert_refused_by_name("tests/python/test_robustness_inputs.py", minimum=0.95)
    print({k.split("::")[1]: f"{f:.3f} of {n}" for k, (f, n) in fractions.items()})
