"""Invalid options of the gait search, refused at the door by name.

find_gaits and find_gait take a request (forward speed, touchdown angles) and the
options of their search. Each drawn call below makes exactly one of them invalid (a
value of the wrong type, out of range, non-finite, a name no option knows); the call
must raise ValueError or TypeError whose message names that argument, before any search
is made, within a second or two. The calls run in the sandbox worker (sandbox.py), so
that one that hangs or crashes fails its example instead of the session. Also here: a
huge ``samples`` with a small ``max_attempts`` builds only the starts it tries.
"""
import math
import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import stridemap as sm
from test_robustness import NO_SHRINK

NAN, INF = math.nan, math.inf

#: Invalid values of each argument; the name each message must contain.
INVALID = {
    "forward_speed": ([NAN, INF, -1.0, 0.0, "1.2", None, 1j, True], "forward_speed"),
    "touchdown": ([(0.2,), (NAN, 0.26), (2.0, 0.26), "ab", None, (0.2, 0.26, 0.1)], "touchdown"),
    "samples": ([0, -1, 1.5, "7", None, True, 10 ** 12], "samples"),
    "max_attempts": ([0, -3, 2.0, "x", True], "max_attempts"),
    "tol": ([0.0, -1e-9, NAN, INF, "x", None, 1j], "tol"),
    "distinct": ([0.0, -1.0, NAN, INF, "1e-5"], "distinct"),
    "power": ([0.5, 0.0, -1.0, NAN, INF, "2"], "power"),
    "shift": ([-1.0, NAN, INF, "1"], "shift"),
    "max_iterations": ([0, 1.5, -2, "30"], "max_iterations"),
    "spread": ([{}, {"nope": (0.0, 1.0)}, {"theta": (1.0, 0.0)}, {"theta": (NAN, 1.0)}, [1, 2], "theta",
                {"theta": (0.0, 1.0, 2.0)}], "spread"),
    "guesses": ([[[1.0, 2.0]], "x", [[NAN] * 5], np.ones((2, 3))], "guesses"),
    "phases": (["bound", ["flight", "nope"], 3, [], [["flight", 2]]], "phases"),
    "rtol": ([0.0, -1.0, NAN, "1e-10"], "rtol"),
    "atol": ([0.0, -1.0, INF], "atol"),
    "integrator": (["euler", 3, None], "integrator"),
    "foo": ([1, None], "foo"),
}
REQUEST = dict(forward_speed=1.2, touchdown=(0.20, 0.26))


def call_find_gaits(kw):
    args = dict(REQUEST)
    args.update(kw)
    t0 = time.perf_counter()
    sm.find_gaits(sm.models.Bounding(), **args)
    return f"returned after {time.perf_counter() - t0:.1f} s"


def call_find_gait(kw):
    args = dict(REQUEST)
    args.update(kw)
    sm.find_gait(sm.models.Bounding(), **args)
    return "returned"


@st.composite
def invalid_call(draw):
    name = draw(st.sampled_from(sorted(INVALID)))
    values, expected = INVALID[name]
    return name, draw(st.sampled_from(range(len(values)))), expected


@settings(max_examples=120, deadline=None, phases=NO_SHRINK)
@given(invalid_call(), st.sampled_from(["find_gaits", "find_gait"]))
def test_an_invalid_search_option_is_refused_by_name(sandbox, case, which):
    name, k, expected = case
    if which == "find_gait" and name in ("samples", "max_attempts", "distinct", "power", "shift",
                                         "max_iterations", "spread", "guesses"):
        name, k, expected = "tol", k % len(INVALID["tol"][0]), "tol"   # options of find_gaits only
    value = INVALID[name][0][k]
    fn = call_find_gaits if which == "find_gaits" else call_find_gait
    out = sandbox.run(fn, {name: value}, timeout=20.0)
    assert out[0] == "raised" and out[1] in ("ValueError", "TypeError"), (which, name, value, out)
    assert expected in out[2], (which, name, value, out)
    assert out[-1] < 10.0, f"{which}({name}={value!r}) took {out[-1]:.1f} s to refuse"


def test_a_huge_grid_of_starts_builds_only_the_starts_it_tries():
    # samples = 3000 over two free coordinates is 9e6 starts; max_attempts = 2 tries two
    r = sm.find_gaits(sm.models.Bounding(), 1.0, (0.2, 0.2033), samples=3000, max_attempts=2, rtol=1e-10,
                      atol=1e-10, tol=1e-8)
    assert r.attempts == 2
    assert len(r.starts) <= 2
