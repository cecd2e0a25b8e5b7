"""Hostile inputs through the raw C++ entry points (stridemap._core) and the plotting
helpers (the property and the sandbox of test_robustness.py). The raw module is the
binding itself, without the Python front's checks: it must still return or raise a
documented exception (TypeError for an argument pybind11 cannot convert), never crash
or hang. Most drawn inputs are valid, so that the core computes."""
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import stridemap as sm
from stridemap import _core
from conftest import BOUNDING_Z
from test_robustness import (NO_SHRINK, RARELY, arguments, assert_reaches_computation, check, hostile_coordinate,
                             near, special, vector)

BOUNDING_X = (0.0, 0.3229, -0.0232, 1.2, -0.0486, -4.6856)       # the gait's touchdown state


def _bounding_map(options=None):
    m = sm.models.Bounding()
    pol = sm.policies.FixedTouchdown(anterior=0.2, posterior=0.26).build(m)
    return m, _core.ReturnMap(m, pol, m.section("anterior_touchdown"), options or _core.SimulationOptions())


def _options(kw):
    opt = _core.SimulationOptions()
    for k, v in kw.items():
        setattr(opt, k, v)
    return opt


def call_core_simulate(phase, x0, t_final, options, p_change):
    m = sm.models.Bounding()
    p = np.array(m.initial_p())
    for i, v in p_change:
        p[i % len(p)] = v
    res, t, x, ph = _core.simulate(m, phase, x0, p, t_final, _options(options))
    # Returned: times from 0 in order up to the end, one state and phase per time.
    t, x = np.asarray(t), np.asarray(x)
    assert x.shape == (len(t), 6) and len(ph) == len(t) and np.all(np.diff(t) >= 0)
    assert res.t <= t_final and np.all(np.isfinite(x))
    return True


option_values = dict(rtol=st.floats(1e-12, 1e-6), max_phase_time=st.floats(0.1, 5.0), dense_dt=st.sampled_from([0.0, 1e-3, 1e-2]),
                     max_samples=st.integers(10 ** 3, 10 ** 6), max_events=st.integers(1, 60))
hostile_options = st.sampled_from([dict(rtol=-1.0), dict(dense_dt=1e-9), dict(dense_dt=float("nan")), dict(max_samples=0),
                                   dict(max_samples=3), dict(max_events=0), dict(max_steps=-5), dict(atol=float("inf")),
                                   dict(max_step=-1.0), dict(max_events=2 ** 40)])


@settings(max_examples=80, deadline=None, phases=NO_SHRINK)
@given(kw=arguments(dict(phase=st.sampled_from([0, 1, 1, 2]), x0=near(BOUNDING_X, (0.0, 0.01, 0.02, 0.1, 0.1, 0.5)),
                         t_final=st.floats(0.01, 1.0), options=st.fixed_dictionaries({}, optional=option_values),
                         p_change=st.just([])),
                    dict(phase=st.sampled_from([-1, 4, 10 ** 12, 1.5, "flight"]), x0=vector(BOUNDING_X, (0.01,) * 6, hostile_coordinate),
                         t_final=st.one_of(special, st.just(0.0)), options=hostile_options,
                         p_change=st.lists(st.tuples(st.integers(0, 20), special), min_size=1, max_size=2))))
def test_core_simulate(sandbox, kw):
    check(sandbox, call_core_simulate, kw["phase"], kw["x0"], kw["t_final"], kw["options"], kw["p_change"])


def call_core_map(z, derivatives, alpha_change, dense_dt, max_samples, rows, threads):
    m, P = _bounding_map()
    alpha = None
    if alpha_change is not None:
        alpha = np.array(P.alpha)
        i, v = alpha_change
        alpha[i % len(alpha)] = v
    ev = P.evaluate(z, alpha, derivatives)
    assert np.asarray(ev.z).shape == (5,) and np.all(np.isfinite(ev.z))
    ev2, (t, x, ph) = P.trajectory(z, alpha, dense_dt, max_samples)
    np.testing.assert_array_equal(ev2.z, P.evaluate(z, alpha, "none").z)   # the same stride, bitwise
    assert max_samples is None or len(t) <= max_samples
    out = P.batch(np.asarray(rows, dtype=float), None, False, threads)
    assert set(out) >= {"z", "status", "period"}
    x0, p0, phase = P.lift(z)
    assert 0 <= phase < len(m.phase_names)
    return True


@settings(max_examples=80, deadline=None, phases=NO_SHRINK)
@given(kw=arguments(dict(z=near(tuple(BOUNDING_Z), (0.002, 0.005, 0.05, 0.05, 0.2)),
                         derivatives=st.sampled_from(["none", "state", "all"]), alpha_change=st.none(),
                         dense_dt=st.sampled_from([0.0, 1e-3, 1e-2]), max_samples=st.sampled_from([None, 10 ** 4]),
                         rows=st.lists(near(tuple(BOUNDING_Z), (0.002,) * 5), min_size=1, max_size=3),
                         threads=st.integers(0, 3)),
                    dict(z=vector(tuple(BOUNDING_Z), (0.01,) * 5, hostile_coordinate),
                         derivatives=st.sampled_from(["some", "", None]),
                         alpha_change=st.tuples(st.integers(0, 10), special),
                         dense_dt=st.sampled_from([-1.0, 1e-9, float("nan")]), max_samples=st.sampled_from([0, 5, -1, 2 ** 70]),
                         rows=st.sampled_from([[[1.0] * 4], [[float("nan")] * 5], np.zeros((0, 5))]),
                         threads=st.sampled_from([-1, 2 ** 40, 10 ** 6]))))
def test_core_return_map(sandbox, kw):
    check(sandbox, call_core_map, kw["z"], kw["derivatives"], kw["alpha_change"], kw["dense_dt"], kw["max_samples"],
          kw["rows"], kw["threads"])


def call_core_fixed_point(z0, free, tol, max_iterations, bounded):
    m, P = _bounding_map()
    opt = _core.FixedPointOptions()
    opt.tolerance, opt.max_iterations = tol, max_iterations
    eqs = [_core.fix_coordinate(2, 1.2)]
    if bounded:
        n = 5 + len(free)
        lo, hi = np.array(list(BOUNDING_Z) + [0.2] * len(free)) - 0.1, np.array(list(BOUNDING_Z) + [0.3] * len(free)) + 0.1
        r = _core.solve_fixed_point_bounded(P, z0, P.alpha, free, eqs, lo[:n], hi[:n], opt)
    else:
        r = _core.solve_fixed_point(P, z0, P.alpha, free, eqs, opt)
    # Returned: a fixed point to the tolerance.
    assert r.residual <= tol and np.all(np.isfinite(r.z))
    return True


@settings(max_examples=40, deadline=None, phases=NO_SHRINK)
@given(kw=arguments(dict(z0=near(tuple(BOUNDING_Z), (0.001, 0.002, 0.0, 0.01, 0.05)), free=st.sampled_from([[], [7]]),
                         tol=st.sampled_from([1e-8, 1e-6]), max_iterations=st.integers(5, 30), bounded=st.booleans()),
                    dict(z0=vector(tuple(BOUNDING_Z), (0.01,) * 5, hostile_coordinate),
                         free=st.sampled_from([[99], [-1], [7, 7], [0.5]]), tol=special,
                         max_iterations=st.sampled_from([0, -1, 2 ** 40]))))
def test_core_fixed_point(sandbox, kw):
    check(sandbox, call_core_fixed_point, kw["z0"], kw["free"], kw["tol"], kw["max_iterations"], kw["bounded"], limit=30.0)


def call_core_model_functions(what, index, x, p_scale):
    m = sm.models.Bounding()
    p = np.array(m.initial_p()) * p_scale
    if what == "energy":
        assert math.isfinite(m.energy(index, x, p))
    elif what == "vector_field":
        f = m.vector_field(index, x, p)
        assert np.asarray(f).shape == (6,)
    elif what == "guard_value":
        assert not math.isnan(m.guard_value(index, x, p)) or not np.all(np.isfinite(x))
    elif what == "saltation":
        S = _core.saltation_matrix(m, index, 1, x, p)
        assert np.asarray(S).shape[0] == np.asarray(S).shape[1]
    else:
        assert math.isfinite(_core.Bounding.leg_angle("anterior" if index % 2 else "posterior", x, p))
    return True


@settings(max_examples=80, deadline=None, phases=NO_SHRINK)
@given(kw=arguments(dict(what=st.sampled_from(["energy", "vector_field", "guard_value", "saltation", "leg_angle"]),
                         index=st.integers(0, 3), x=near(BOUNDING_X, (0.0, 0.01, 0.02, 0.1, 0.1, 0.5)),
                         p_scale=st.just(1.0)),
                    dict(index=st.sampled_from([-1, 99, 2 ** 40, 1.5, None]), x=st.sampled_from([[1.0] * 5, "x", [float("nan")] * 6]),
                         p_scale=st.sampled_from([float("nan"), 0.0, -1.0]))))
def test_core_model_functions(sandbox, kw):
    check(sandbox, call_core_model_functions, kw["what"], kw["index"], kw["x"], kw["p_scale"])


def call_core_pronking(what, x_offset, theta, gb, gf):
    from stridemap.studies import pronking
    m = sm.models.Pronking()
    x = np.array([0.0, 0.29, 0.0, 0.8, 0.0, 0.0, 0.1, 0.1]) + np.asarray(x_offset, dtype=float)
    p = np.array(m.initial_p())
    if what == "angular_momentum":
        assert math.isfinite(_core.Pronking.angular_momentum(x, p))
    elif what == "coefficients":
        assert all(math.isfinite(v) for v in _core.Pronking.angular_momentum_coefficients(theta, gb, gf, p))
    elif what == "air_leg_angle":
        assert all(math.isfinite(v) for v in _core.Pronking.air_leg_angle("back", x, p))
    else:
        a0, a1 = _core.PronkPitchControl.pitch_coefficients(theta, 0.1, 2.0, 0.8, gb + gf, 0.1, 0.81, 0.25, 14000.0,
                                                             20.0, 0.25)
        assert math.isfinite(a0) and math.isfinite(a1)
    assert pronking.PRONKING_DEFAULTS
    return True


@settings(max_examples=60, deadline=None, phases=NO_SHRINK)
@given(kw=arguments(dict(what=st.sampled_from(["angular_momentum", "coefficients", "air_leg_angle", "pitch"]),
                         x_offset=near((0.0,) * 8, (0.01,) * 8), theta=st.floats(-0.3, 0.3), gb=st.floats(-0.3, 0.3),
                         gf=st.floats(-0.3, 0.3)),
                    dict(x_offset=vector((0.0,) * 8, (0.01,) * 8, hostile_coordinate), theta=special, gb=special,
                         gf=st.sampled_from(["g", None]))))
def test_core_pronking(sandbox, kw):
    check(sandbox, call_core_pronking, kw["what"], kw["x_offset"], kw["theta"], kw["gb"], kw["gf"])


# -- plotting -----------------------------------------------------------------------------------


def _close():
    import matplotlib.pyplot as plt
    plt.close("all")


def call_plot_trajectory(states, events, ax_count, title):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    P = sm.ReturnMap(sm.models.Bounding(), sm.policies.FixedTouchdown(anterior=0.2, posterior=0.26))
    tr = P.simulate(BOUNDING_Z, strides=1)
    ax = None if ax_count is None else plt.subplots(ax_count, 1)[1]
    try:
        fig = sm.plotting.plot_trajectory(tr, ax, states, events=events, title=title)
        assert fig.axes
    finally:
        _close()
    return True


@settings(max_examples=40, deadline=None, phases=NO_SHRINK)
@given(kw=arguments(dict(states=st.sampled_from([None, ["y", "theta"], [1, 2, 3], "xd"]), events=st.booleans(),
                         ax_count=st.sampled_from([None, None, 1]), title=st.sampled_from([None, "stride"])),
                    dict(states=st.sampled_from([["nope"], [99], [True], []]), events=st.sampled_from(["yes", None]),
                         ax_count=st.just(3), title=st.sampled_from([3, ["t"]]))))
def test_plot_trajectory(sandbox, kw):
    check(sandbox, call_plot_trajectory, kw["states"], kw["events"], kw["ax_count"], kw["title"])


def call_plot_eigenvalues(eigs, values, circle):
    import matplotlib
    matplotlib.use("Agg")
    try:
        fig = sm.plotting.plot_eigenvalues(eigs, values=values, circle=circle)
        assert fig.axes
    finally:
        _close()
    return True


@settings(max_examples=40, deadline=None, phases=NO_SHRINK)
@given(kw=arguments(dict(eigs=st.sampled_from([[0.5 + 0.5j, 0.5 - 0.5j, 1.0], [[0.1, 0.2], [0.3, 0.4]],
                                               {"a": [1.0], "b": [0.5j]}, [float("nan"), 0.3]]),
                         values=st.none(), circle=st.booleans()),
                    dict(eigs=st.sampled_from(["eig", [["a"]], [[[1.0]]], [True]]), values=st.sampled_from([[1.0, 2.0, 3.0], "v"]),
                         circle=st.sampled_from(["yes", 0]))))
def test_plot_eigenvalues(sandbox, kw):
    eigs, values = kw["eigs"], kw["values"]
    if values is None and isinstance(eigs, list) and eigs and isinstance(eigs[0], list):
        values = [0.0, 1.0]
    check(sandbox, call_plot_eigenvalues, eigs, values, kw["circle"])


_FAMILY = {}


def call_plot_family_and_locus(quantity, nontrivial):
    import matplotlib
    matplotlib.use("Agg")
    if "g" not in _FAMILY:
        g = sm.find_gait(sm.models.Bounding(), 1.2, (0.165, 0.26))
        _FAMILY["g"] = g
        _FAMILY["fam"] = sm.continue_family(g, "speed", max_points=3)
        _FAMILY["rl"] = sm.studies.bounding.root_locus(g, np.linspace(-1, 1, 5))
    try:
        assert sm.plotting.plot_family(_FAMILY["fam"], quantity=quantity).axes
        assert sm.studies.bounding.plot_root_locus(_FAMILY["rl"], nontrivial=nontrivial).axes
        T = np.eye(3, dtype=bool)
        assert sm.basin.plot_transition_matrix(T, [1.0, 2.0, 3.0], reference=[[None, 1, 0], [1, None, 1], [0, 1, None]])
    finally:
        _close()
    return True


@settings(max_examples=20, deadline=None, phases=NO_SHRINK)
@given(kw=arguments(dict(quantity=st.sampled_from(sm.plotting.FAMILY_QUANTITIES), nontrivial=st.booleans()),
                    dict(quantity=st.sampled_from(["nope", None, 3, "gaits"]), nontrivial=st.sampled_from(["yes", 1]))))
def test_plot_family_and_locus(sandbox, kw):
    check(sandbox, call_plot_family_and_locus, kw["quantity"], kw["nontrivial"], limit=30.0)


def test_most_inputs_reach_the_computation():
    assert_reaches_computation("tests/python/test_robustness_core.py")
