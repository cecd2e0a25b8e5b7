"""Hostile inputs through sm.tune, sm.tuning.minimax and sm.tuning.SpectralRadius (the
property and the sandbox of test_robustness.py).

Each drawn call is valid or has one argument replaced by an invalid value (or an objective
whose output is invalid). A valid call returns a result that keeps its contract (x within
the bounds, a finite value, the history's best at x). An invalid one raises ValueError or
TypeError, and the message names the argument (or 'objective' / 'objectives[k]' /
'constraints' for what a callable returned): never a crash, a hang, a silent result or a
message about something else. NAMED records, per target, whether each invalid draw's message
named its argument (each invalid draw must be refused: a returned result, a crash or a hang
fails it); test_invalid_draws_are_refused_by_name asserts that >= 95 % of them, per target,
named the argument.

Cost in CI (the derandomised "ci" profile, measured at load 2.6 on 2 cores): about 2 s for
tune, 1 s for minimax and 1.5 s for SpectralRadius, plus the sandbox's start-up when it is
the first to use it.
"""
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import stridemap as sm
from test_robustness import NO_SHRINK, check

#: Per target: for each invalid draw, whether the call was refused with a message naming the
#: argument.
NAMED = {}
#: The invalid draws whose message did not name the argument: (target, argument names, outcome).
UNNAMED = []

NAN, INF = float("nan"), float("inf")


def _record(target, out, names):
    """The outcome of an invalid draw: refused by ValueError/TypeError naming one of ``names``."""
    ok = out[0] == "raised" and out[1] in ("ValueError", "TypeError") and any(n in out[2] for n in names)
    NAMED.setdefault(target, []).append(ok)
    if not ok:
        UNNAMED.append((target, names, out[:3]))
    return ok


# -- objectives the worker can import by name -------------------------------------------------

def f_square(x):
    return float(np.sum((np.asarray(x) - 0.3) ** 2))


def g_square(x):
    return 2.0 * (np.asarray(x) - 0.3)


def fg_square(x):
    return f_square(x), g_square(x)


def f_falls(x):
    """A failed stride farther than 0.4 from the minimum (infeasible trial points)."""
    if np.max(np.abs(np.asarray(x) - 0.3)) > 0.4:
        raise sm.StrideError("fell")
    return f_square(x)


def fg_falls(x):
    return f_falls(x), g_square(x)


#: Objectives whose output is invalid (the objective's error).
BAD_OUTPUTS = {
    "array": lambda x: np.ones(3), "none": lambda x: None, "string": lambda x: "0.5", "complex": lambda x: 1j,
    "nan": lambda x: NAN, "inf": lambda x: -INF, "bool": lambda x: True, "list": lambda x: [0.5],
    "nan_later": lambda x: NAN if np.any(np.asarray(x) > 0.35) else f_square(x),
}

OBJECTIVES = {"square": f_square, "falls": f_falls, "fg_square": fg_square, "fg_falls": fg_falls}
GRADIENTS = {"square": g_square, "short": lambda x: [1.0] * (len(x) + 1), "nan": lambda x: [NAN] * len(x),
             "string": lambda x: "g"}
CONSTRAINTS = {"disc": lambda x: float(np.sum(np.asarray(x) ** 2) - 4.0), "none": lambda x: None,
               "nan": lambda x: NAN}


def _resolve(kw):
    """Replaces the names of callables by the callables (they cross the pipe by name)."""
    kw = dict(kw)
    for key, table in (("objective", OBJECTIVES), ("gradient", GRADIENTS)):
        v = kw.get(key)
        if isinstance(v, tuple) and v[0] == "fn":
            kw[key] = {**table, **BAD_OUTPUTS}[v[1]]
    if isinstance(kw.get("constraints"), tuple) and kw["constraints"][:1] == ("fn",):
        kw["constraints"] = [CONSTRAINTS[kw["constraints"][1]]]
    if isinstance(kw.get("objectives"), tuple) and kw["objectives"][:1] == ("fn",):
        kw["objectives"] = [{**OBJECTIVES, **BAD_OUTPUTS}[name] for name in kw["objectives"][1:]]
    return kw


def _bounds(bounds):
    """The bounds as an array for the checks of a returned result (None when they are not
    numbers: the call must then refuse them)."""
    try:
        return np.array(bounds, float)
    except (TypeError, ValueError):
        return None


def call_tune(kw):
    kw = _resolve(kw)
    b = _bounds(kw.get("bounds"))
    r = sm.tune(kw.pop("objective"), kw.pop("x0"), kw.pop("bounds"), **kw)
    # The contract of a returned result.
    assert np.all(np.isfinite(r.x)) and math.isfinite(r.fun)
    assert np.all(r.x >= b[:, 0]) and np.all(r.x <= b[:, 1])
    # NLopt's maxeval is not a strict maximum for every algorithm: L-BFGS checks it between
    # line searches, DIRECT-L after dividing a box (measured: at most one evaluation more, for
    # n <= 3 and max_evaluations <= 40; the other algorithms here never exceed it).
    slack = 1 if kw.get("algorithm") in ("LD_LBFGS", "GN_DIRECT_L") else 0
    assert r.evaluations == len(r.history) and r.evaluations <= kw.get("max_evaluations", 200) + slack
    assert r.fun == pytest.approx(np.min(r.history), abs=1e-12)
    return r.fun


def call_minimax(kw):
    kw = _resolve(kw)
    b = _bounds(kw.get("bounds"))
    r = sm.tuning.minimax(kw.pop("objectives"), kw.pop("x0"), kw.pop("bounds"), **kw)
    assert np.all(r.x >= b[:, 0]) and np.all(r.x <= b[:, 1]) and math.isfinite(r.fun)
    assert r.fun == pytest.approx(np.max(r.values), abs=1e-12)
    return r.fun


# -- strategies: tune --------------------------------------------------------------------------

DERIVATIVE_FREE = ["LN_BOBYQA", "LN_COBYLA", "LN_NELDERMEAD", "LN_SBPLX", "GN_DIRECT_L"]
WITH_GRADIENTS = ["LD_MMA", "LD_SLSQP", "LD_LBFGS"]
not_a_number = st.sampled_from(["x", None, [1.0, 2.0], {}, 1j, True])
bad_tolerance = st.sampled_from([-1.0, NAN, INF, -INF, "1e-8", None, 1j, True])


@st.composite
def tune_call(draw):
    """(kwargs, the argument names an invalid draw's message must name, or None: valid)."""
    n = draw(st.sampled_from([1, 2]))
    grad = draw(st.booleans())
    kw = dict(x0=[draw(st.floats(-0.1, 0.7)) for _ in range(n)], bounds=[(-1.0, 1.0)] * n,
              max_evaluations=draw(st.integers(1, 40)), xtol=draw(st.sampled_from([0.0, 1e-8, 1e-4])))
    if grad:
        kw["algorithm"] = draw(st.sampled_from(WITH_GRADIENTS))
        kw["objective"] = ("fn", draw(st.sampled_from(["fg_square", "fg_falls"])))
        kw["gradient"] = True
    else:
        kw["algorithm"] = draw(st.sampled_from(DERIVATIVE_FREE))
        kw["objective"] = ("fn", draw(st.sampled_from(["square", "falls"])))
    if draw(st.booleans()):
        kw["penalty"] = 50.0
    if not draw(st.sampled_from([False, True])):
        return kw, None
    hostile = {
        "objective": st.one_of(st.sampled_from([3.0, "f", None]),
                               st.sampled_from(sorted(BAD_OUTPUTS)).map(lambda k: ("fn", k))),
        "x0": st.one_of(st.sampled_from([[NAN] * n, [INF] * n, [0.0] * (n + 1), [], "x0", None, [1j] * n,
                                         [True] * n, [5.0] * n, [-1.5] * n]),
                        st.floats(1.0, 1e300, exclude_min=True).map(lambda v: [v] * n)),
        "bounds": st.sampled_from([[(1.0, -1.0)] * n, [(-1.0, 1.0)] * (n + 1), [(-INF, 1.0)] * n,
                                   [(NAN, 1.0)] * n, "bounds", None, [("a", "b")] * n, [(0.0, 0.0)] * n,
                                   [(-1.0, 1.0, 2.0)] * n]),
        "algorithm": st.sampled_from(["LN_NOSUCH", "", 3, None, "ln_bobyqa"]),
        "max_evaluations": st.sampled_from([0, -1, 2.5, "10", True, None, 2 ** 40]),
        "xtol": bad_tolerance,
        "ftol": bad_tolerance,
        "stopval": st.sampled_from([NAN, "a", INF, 1j]),
        "initial_step": st.sampled_from([[0.1] * (n + 1), [-0.1] * n, [NAN] * n, "a", [0.0] * n]),
        "local_algorithm": st.sampled_from(["NOSUCH", 3, ""]),
        "progress": st.sampled_from(["yes", 1, 0.5]),   # None is the default (a bar in a terminal or a kernel)
        "constraint_tol": st.sampled_from([0.0, -1.0, NAN, "a"]),
        "penalty": st.sampled_from([NAN, INF, "a", -1e300, -1.0, 1j]),
    }
    if grad:
        # None: an LD_ algorithm without a gradient
        hostile["gradient"] = st.sampled_from(["yes", 3, None])
        hostile["gradient_output"] = st.sampled_from(["short", "nan", "string"])
    else:
        hostile["gradient"] = st.sampled_from(["yes", 3])
        hostile["constraints"] = st.sampled_from([3.0, "c", ("fn", "none"), ("fn", "nan"), [3.0]])
    name = draw(st.sampled_from(sorted(hostile)))
    value = draw(hostile[name])
    names = (name,)
    if name == "objective":
        if isinstance(value, tuple):          # a callable whose output is invalid
            kw.pop("gradient", None)
            kw["algorithm"] = draw(st.sampled_from(DERIVATIVE_FREE))
        kw["objective"] = value
    elif name == "gradient_output":           # a gradient callable whose output is invalid
        kw["objective"] = ("fn", "square")
        kw["gradient"] = ("fn", value)
        names = ("gradient",)
    elif name == "constraints":
        kw["algorithm"] = "LN_COBYLA"
        kw["constraints"] = value
    else:
        kw[name] = value
    return kw, names


@settings(max_examples=200, deadline=None, phases=NO_SHRINK)
@given(case=tune_call())
def test_tune(sandbox, case):
    kw, names = case
    out = check(sandbox, call_tune, kw)
    if names is None:
        assert out[0] == "returned", (kw, out)
    else:
        _record("tune", out, names)
        assert out[0] == "raised" and out[1] in ("ValueError", "TypeError"), (kw, names, out)


# -- strategies: minimax ------------------------------------------------------------------------

@st.composite
def minimax_call(draw):
    n = draw(st.sampled_from([1, 2]))
    grad = draw(st.booleans())
    kw = dict(x0=[draw(st.floats(-0.1, 0.7)) for _ in range(n)], bounds=[(-1.0, 1.0)] * n,
              max_evaluations=draw(st.integers(1, 60)))
    k = draw(st.integers(1, 3))
    if grad:
        kw["algorithm"] = draw(st.sampled_from(["LD_SLSQP", "LD_MMA"]))
        kw["objectives"] = ("fn",) + tuple(draw(st.sampled_from(["fg_square", "fg_falls"])) for _ in range(k))
    else:
        kw["algorithm"] = "LN_COBYLA"
        kw["objectives"] = ("fn",) + tuple(draw(st.sampled_from(["square", "falls"])) for _ in range(k))
    if not draw(st.sampled_from([False, True])):
        return kw, None
    hostile = {
        "objectives": st.sampled_from([3.0, [], "f", None, [3.0]]),
        "objective_output": st.sampled_from(sorted(BAD_OUTPUTS)),
        "scalar_with_gradients": st.just("square"),
        "x0": st.sampled_from([[NAN] * n, [0.0] * (n + 1), "x0", None, [5.0] * n, [1j] * n]),
        "bounds": st.sampled_from([[(1.0, -1.0)] * n, [(-1.0, 1.0)] * (n + 1), [(-INF, 1.0)] * n, "b"]),
        "algorithm": st.sampled_from(["LN_BOBYQA", "LN_NOSUCH", 3, None, "GN_DIRECT_L"]),
        "max_evaluations": st.sampled_from([0, 2.5, "10", True]),
        "xtol": bad_tolerance,
        "t_bounds": st.sampled_from([(5.0,), (2.0, 1.0), (0.0, INF), (NAN, 1.0), "t", (5.0, 6.0), (1.0, 2.0, 3.0)]),
        "constraint_tol": st.sampled_from([0.0, -1.0, NAN, "a"]),
        "progress": st.sampled_from(["yes", 1]),
    }
    name = draw(st.sampled_from(sorted(hostile)))
    value = draw(hostile[name])
    if name == "objective_output":
        kw["algorithm"] = "LN_COBYLA"
        kw["objectives"] = ("fn", "square", value)
        return kw, ("objectives[1]",)
    if name == "scalar_with_gradients":
        kw["algorithm"] = "LD_SLSQP"
        kw["objectives"] = ("fn", value)
        return kw, ("objectives[0]",)
    kw[name] = value
    return kw, (name,)


@settings(max_examples=150, deadline=None, phases=NO_SHRINK)
@given(case=minimax_call())
def test_minimax(sandbox, case):
    kw, names = case
    out = check(sandbox, call_minimax, kw)
    if names is None:
        assert out[0] == "returned", (kw, out)
    else:
        _record("minimax", out, names)
        assert out[0] == "raised" and out[1] in ("ValueError", "TypeError"), (kw, names, out)


# -- SpectralRadius ---------------------------------------------------------------------------------

_CACHE = {}


def _level_gait():
    if "gait" not in _CACHE:
        m = sm.models.Bounding()
        g = sm.find_gait(m, forward_speed=1.2, touchdown=(0.165, 0.26))
        _CACHE["gait"] = g, sm.ReturnMap(m, sm.policies.SymmetricTouchdown(g, c=0.5))
    return _CACHE["gait"]


def call_spectral_radius(kw, x, dz, gradient):
    g, P = _level_gait()
    kw = dict(kw)
    P_arg = {"map": P, "model": g.model, "string": "P"}[kw.pop("P", "map")]
    # dz: an offset from the gait (5 numbers), or anything else given as z itself
    z = g.z + np.asarray(dz, float) if isinstance(dz, list) and len(dz) == 5 else dz
    rho = sm.tuning.SpectralRadius(P_arg, z, kw.pop("parameters", "c"), **kw)
    if gradient:
        v, grad = rho.value_and_gradient(x)
        assert math.isfinite(v) and grad.shape == (1,) and np.all(np.isfinite(grad))
    else:
        v = rho(x)
    # contract: a radius (>= 0) or the penalty, and the eigenvalues' modulus where it is one
    assert math.isfinite(v) and v >= 0.0
    if v != rho.penalty:
        assert np.max(np.abs(rho.eigenvalues(x))) == pytest.approx(v, abs=1e-12)
    return v


@st.composite
def spectral_radius_call(draw):
    kw = dict(trivial=(1.0, 1.0))
    x = [draw(st.floats(-0.95, 0.95))]
    dz = [0.0] * 5
    gradient = draw(st.booleans())
    if not draw(st.sampled_from([False, True])):
        return (kw, x, dz, gradient), None
    hostile = {
        "P": st.sampled_from(["model", "string"]),
        "z": st.sampled_from([[0.0, 0.0, 1e-3, 0.0, 0.0], [0.0, 1e-2, 0.0, 0.0, 0.0], [NAN] * 5, "z", [0.0] * 4]),
        "parameters": st.sampled_from(["nosuch", [], 3, ["c", "c"], None]),
        "trivial": st.sampled_from([(NAN,), "1", (1.0,) * 5, (INF, 1.0), (1j,), None]),
        "resolve": st.sampled_from(["no", 1, None, "True"]),
        "penalty": st.sampled_from([-1e300, NAN, 0.5, "a", INF, -1.0]),
        "fd_step": st.sampled_from([0.0, -1.0, NAN, "h"]),
        "fixed_point_tol": st.sampled_from([0.0, -1e-6, NAN]),
        "resolve_tol": st.sampled_from([0.0, -1.0, INF]),
        "x": st.sampled_from([[NAN], [0.1, 0.2], "x", [], [1j], None]),
    }
    name = draw(st.sampled_from(sorted(hostile)))
    value = draw(hostile[name])
    if name == "x":
        x = value
    elif name == "z":
        dz = value
    else:
        kw[name] = value
    return (kw, x, dz, gradient), (name,)


@settings(max_examples=100, deadline=None, phases=NO_SHRINK)
@given(case=spectral_radius_call())
def test_spectral_radius(sandbox, case):
    args, names = case
    out = check(sandbox, call_spectral_radius, *args)
    if names is None:
        assert out[0] == "returned", (args, out)
    else:
        _record("SpectralRadius", out, names)
        assert out[0] == "raised" and out[1] in ("ValueError", "TypeError"), (args, names, out)


def test_invalid_draws_are_refused_by_name():
    # The acceptance measure of the fuzz targets above: >= 95 % of the invalid draws get an
    # exception naming the argument (measured over the session's draws; the targets
    # themselves require every invalid draw to be refused).
    if not NAMED:
        pytest.skip("no fuzz target of this module ran in this session")
    low = {k: f"{sum(v)}/{len(v)}" for k, v in NAMED.items() if not sum(v) >= 0.95 * len(v)}
    assert not low, (low, UNNAMED)
    assert all(len(v) >= 20 for v in NAMED.values()), {k: len(v) for k, v in NAMED.items()}
