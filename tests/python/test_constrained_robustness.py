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
    E = np.asarray(E, dtype=float).reshape(len(h), len(A))
    # Returned: finite, and the constraint (A5) holds to a scale-aware rounding bound. The
    # range-space form (A8)-(A10) subtracts E^T f from the free acceleration A^-1 (C u + g),
    # so its rounding error scales with that term too.
    # Max-norms, since a 2-norm squares its entries and overflows beyond 1e154 (hostile
    # entries reach 1e150). A bound that overflows to inf leaves nothing to check.
    assert np.all(np.isfinite(xdd)) and np.all(np.isfinite(f)), "non-finite result"
    A, C = np.asarray(A, dtype=float), np.asarray(C, dtype=float).reshape(len(A), len(u))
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
def system(draw, actuated=False):
    """(A, C, u, g, E, h): a valid system (A symmetric positive definite, E of full row rank
    generically, consistent shapes) most of the time; about one time in four one part is
    hostile: a non-SPD A, hostile entries, or a shape mismatch."""
    n = draw(st.integers(1, 5))
    m = draw(st.integers(0, n))
    # actuated: at least n - m torques, so that (27) can have a solution
    k = draw(st.integers(n - m if actuated else 0, max(5, n - m)))
    entries = lambda rows, cols: np.array([[draw(st.floats(-3, 3)) for _ in range(cols)] for _ in range(rows)],
                                          dtype=float).reshape(rows, cols)
    B = entries(n, n)
    A, C, E = (B @ B.T + np.eye(n)).tolist(), entries(n, k), entries(m, n)
    vec = lambda size: [draw(st.floats(-3, 3)) for _ in range(size)]
    u, g, h = vec(k), vec(n), vec(m)
    if draw(RARELY):
        part = draw(st.sampled_from(["A", "A", "C", "E", "u", "g", "h"]))
        with np.errstate(all="ignore"):   # hostile entries may overflow: that is the point
            if part == "A":
                A = draw(st.sampled_from([B.tolist(), draw(matrix(n, n))]))
            elif part == "C" and k:
                C = draw(matrix(n, k))
            elif part == "E" and m:
                E = draw(matrix(m, n))
            elif part == "g":
                g = vec(n + 1) if draw(st.booleans()) else [row[0] for row in draw(matrix(n, 1))]
            elif part == "u" and k:
                u = [row[0] for row in draw(matrix(k, 1))]
            elif part == "h" and m:
                h = [row[0] for row in draw(matrix(m, 1))]
    return A, C, u, g, E, h


@settings(max_examples=200, deadline=None, phases=NO_SHRINK)
@given(problem=system())
def test_accelerations(sandbox, problem):
    check(sandbox, call_accelerations, *problem)


@settings(max_examples=200, deadline=None, phases=NO_SHRINK)
@given(problem=system(actuated=True), consistent=st.sampled_from([True, True, True, False]))
def test_minimum_norm_torque(sandbox, problem, consistent):
    A, C, u, g, E, h = problem
    xdd = [1.0] * len(g)
    if consistent:
        out = sandbox.run(call_xdd, A, C, u, g, E, h, timeout=10.0)
        if out[0] == "returned":
            xdd = out[1]
    check(sandbox, call_minimum_norm_torque, A, C, g, E, h, xdd)


# -- the other functions of sm.constrained ---------------------------------------------------

def call_projector(A, E):
    P = sm.constrained.projector(A, E)
    n = len(np.asarray(A, dtype=float))
    E = np.asarray(E, dtype=float).reshape(-1, n)
    # Returned: E P = 0 (A13) to a scale-aware rounding bound (|E| |P| eps times the
    # conditioning of E A^-1 E^T, which the rank test bounds by 1 / RANK_TOLERANCE).
    assert P.shape == (n, n) and np.all(np.isfinite(P))
    with np.errstate(all="ignore"):
        bound = 1e-6 * (1.0 + np.max(np.abs(E), initial=0.0) * np.max(np.abs(P), initial=0.0) * n)
        assert np.max(np.abs(E @ P), initial=0.0) <= bound or not np.isfinite(bound)
    return True


def call_complement_basis(E):
    Ep = sm.constrained.complement_basis(E)
    E = np.asarray(E, dtype=float)
    m, n = E.shape
    # Returned: n - m orthonormal rows orthogonal to E (A6).
    assert Ep.shape == (n - m, n)
    np.testing.assert_allclose(Ep @ Ep.T, np.eye(n - m), atol=1e-10)
    assert np.max(np.abs(Ep @ E.T), initial=0.0) <= 1e-9 * (1.0 + np.max(np.abs(E), initial=0.0))
    return True


def call_reduced_equation(A, C, g, E, xdd, use_Ep):
    Ep = sm.constrained.complement_basis(E) if use_Ep else None
    R = sm.constrained.reduced_equation(A, C, g, E, xdd, Ep)
    n = len(np.asarray(A, dtype=float))
    assert R.Q.shape[1] == n and R.QC.shape[0] == R.Q.shape[0] and R.rhs.shape == (R.Q.shape[0],)
    assert np.all(np.isfinite(R.QC)) and np.all(np.isfinite(R.rhs))
    return True


def call_floor_conditions(f, normal, tangential, mu):
    c = sm.constrained.floor_conditions(f, normal, tangential, mu)
    f = np.asarray(f, dtype=float)
    # Returned: (b.1) and (b.2) per contact, written out.
    fn = f[list(normal)]
    ft = np.array([np.linalg.norm(f[list(t)]) if len(t) else 0.0 for t in tangential])
    np.testing.assert_array_equal(c.normal_force, fn)
    assert c.unilateral == bool(np.all(fn >= 0)) and c.friction == bool(np.all(ft <= mu * fn))
    assert c.ok == (c.unilateral and c.friction)
    return True


def _subset(system):
    A, C, u, g, E, h = system
    return A, E


@settings(max_examples=100, deadline=None, phases=NO_SHRINK)
@given(problem=system())
def test_projector(sandbox, problem):
    check(sandbox, call_projector, *_subset(problem))


@settings(max_examples=100, deadline=None, phases=NO_SHRINK)
@given(m=st.integers(0, 4), n=st.integers(1, 5), data=st.data())
def test_complement_basis(sandbox, m, n, data):
    E = [[data.draw(st.floats(-3, 3)) for _ in range(n)] for _ in range(m)] if m else np.zeros((0, n)).tolist()
    if data.draw(RARELY):
        E = data.draw(st.one_of(matrix(max(m, 1), n), st.sampled_from(["E", [[1 + 1j]], [[True, False]], [1.0, 2.0]])))
    check(sandbox, call_complement_basis, E)


@settings(max_examples=100, deadline=None, phases=NO_SHRINK)
@given(problem=system(), use_Ep=st.booleans())
def test_reduced_equation(sandbox, problem, use_Ep):
    A, C, u, g, E, h = problem
    check(sandbox, call_reduced_equation, A, C, g, E, [0.5] * len(g), use_Ep)


@settings(max_examples=100, deadline=None, phases=NO_SHRINK)
@given(k=st.integers(1, 3), data=st.data())
def test_floor_conditions(sandbox, k, data):
    f = data.draw(st.lists(st.floats(-20, 20), min_size=2 * k, max_size=2 * k))
    normal = [2 * i + 1 for i in range(k)]
    tangential = [[2 * i] for i in range(k)]
    mu = data.draw(st.floats(0.0, 2.0))
    if data.draw(RARELY):
        which = data.draw(st.sampled_from(["f", "normal", "tangential", "mu"]))
        bad = {"f": st.sampled_from([[float("nan")] * 2 * k, "f", [1 + 1j] * 2 * k]),
               "normal": st.sampled_from([[2 * k + 5] * k, [-1] * k, [0.5] * k, [True] * k, "n"]),
               "tangential": st.sampled_from([[[2 * k + 3]] * k, [[0]] * (k + 1), ["t"] * k, [[-2]] * k]),
               "mu": st.sampled_from([-0.1, float("nan"), float("inf"), "mu", None])}[which]
        value = data.draw(bad)
        f, normal, tangential, mu = (value if which == name else v for name, v in
                                     (("f", f), ("normal", normal), ("tangential", tangential), ("mu", mu)))
    check(sandbox, call_floor_conditions, f, normal, tangential, mu)


def test_most_inputs_reach_the_computation():
    from test_robustness import assert_reaches_computation
    assert_reaches_computation("tests/python/test_constrained_robustness.py")
