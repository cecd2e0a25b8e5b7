"""Hostile inputs through sm.constrained (same property and sandbox as test_robustness.py):
each call returns a result that keeps its contract, or raises ValueError/TypeError; it
never crashes or hangs."""
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import stridemap as sm
from test_robustness import NO_SHRINK, check, matrix

RARELY = st.sampled_from([False] * 9 + [True])


def call_accelerations(A, C, u, g, E, h):
    xdd, f = sm.constrained.accelerations(A, C, u, g, E, h)
    E = np.asarray(E, dtype=float).reshape(len(h), -1)
    # Returned: finite, and the constraint (A5) holds to a scale-aware rounding bound. The
    # range-space form (A8)-(A10) subtracts E^T f from the free acceleration A^-1 (C u + g),
    # so its rounding error scales with that term too.
    # Max-norms, since a 2-norm squares its entries and overflows beyond 1e154 (hostile
    # entries reach 1e150). A bound that overflows to inf leaves nothing to check.
    assert np.all(np.isfinite(xdd)) and np.all(np.isfinite(f)), "non-finite result"
    A, C = np.asarray(A, dtype=float), np.asarray(C, dtype=float).reshape(len(A), -1)
    h = np.asarray(h, dtype=float)
    amax = lambda v: float(np.max(np.abs(v), initial=0.0))
    with np.errstate(all="ignore"):
        free = np.linalg.solve(A, C @ np.asarray(u, dtype=float) + np.asarray(g, dtype=float))
        scale = 1.0 + E.shape[1] * amax(E) * (amax(xdd) + amax(free)) + amax(h)
        residual = amax(E @ xdd + h)
    assert residual <= 1e-6 * scale, f"constraint violated: max |E xdd + h| = {residual:.3g}, scale {scale:.3g}"
    return True


def call_xdd(A, C, u, g, E, h):
    return [float(v) for v in sm.constrained.accelerations(A, C, u, g, E, h)[0]]


def call_minimum_norm_torque(A, C, g, E, h, xdd):
    u = sm.constrained.minimum_norm_torque(A, C, g, E, h, xdd)
    assert np.all(np.isfinite(u)), "non-finite torque"
    return True


@st.composite
def system(draw):
    n = draw(st.integers(1, 5))
    m = draw(st.integers(0, n))
    k = draw(st.integers(0, 5))
    B = np.array(draw(matrix(n, n)), dtype=float)
    with np.errstate(all="ignore"):   # hostile entries may overflow: that is the point
        A = (B @ B.T + np.eye(n)).tolist() if draw(st.booleans()) else B.tolist()
    C = draw(matrix(n, k)) if k else np.zeros((n, 0))
    E = draw(matrix(m, n)) if m else np.zeros((0, n))
    vec = lambda size: [row[0] for row in draw(matrix(size, 1))] if size else []
    u, g, h = vec(k), vec(n), vec(m)
    if draw(RARELY):   # a shape mismatch
        g = vec(n + 1)
    return A, C, u, g, E, h


@settings(max_examples=200, deadline=None, phases=NO_SHRINK)
@given(problem=system())
def test_accelerations(sandbox, problem):
    check(sandbox, call_accelerations, *problem)


@settings(max_examples=200, deadline=None, phases=NO_SHRINK)
@given(problem=system(), consistent=st.booleans())
def test_minimum_norm_torque(sandbox, problem, consistent):
    A, C, u, g, E, h = problem
    xdd = [1.0] * len(g)
    if consistent:
        out = sandbox.run(call_xdd, A, C, u, g, E, h, timeout=10.0)
        if out[0] == "returned":
            xdd = out[1]
    check(sandbox, call_minimum_norm_torque, A, C, g, E, h, xdd)
