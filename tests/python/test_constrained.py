"""sm.constrained (seed 001, (2)-(3), (26)-(27), (A10)-(A13), (b.1)-(b.2)): the binding
surface, an independent numpy implementation of the same equations, and the errors.
The C++ numerics are tested in tests/cpp/test_constrained_dynamics.cpp."""
import numpy as np
import pytest
import scipy.linalg

import stridemap as sm

C_ = sm.constrained


def random_system(rng, n, m, k):
    B = rng.standard_normal((n, n))
    return dict(A=B @ B.T + 0.5 * np.eye(n), C=rng.standard_normal((n, k)), u=rng.standard_normal(k),
                g=rng.standard_normal(n), E=rng.standard_normal((m, n)), h=rng.standard_normal(m))


def numpy_accelerations(s):
    """(A2) with (A5) as one saddle-point system, solved by numpy (LAPACK gesv)."""
    n, m = s["A"].shape[0], s["E"].shape[0]
    K = np.block([[s["A"], -s["E"].T], [s["E"], np.zeros((m, m))]])
    sol = np.linalg.solve(K, np.concatenate([s["C"] @ s["u"] + s["g"], -s["h"]]))
    return sol[:n], sol[n:]


def numpy_minimum_norm(s, xdd):
    """(26) subject to (3), built from scratch: P by explicit inverses, E_p from scipy's
    null_space, the minimum-norm solution by numpy's pseudo-inverse."""
    A, E, C, g = s["A"], s["E"], s["C"], s["g"]
    Ai = np.linalg.inv(A)
    P = Ai - Ai @ E.T @ np.linalg.inv(E @ Ai @ E.T) @ E @ Ai
    Ep = scipy.linalg.null_space(E).T
    Q = Ep @ P
    return np.linalg.pinv(Q @ C) @ (Q @ (A @ xdd - g)), Q @ C, Q @ (A @ xdd - g)


DIMS = [(3, 1, 2), (4, 1, 5), (6, 2, 5), (10, 4, 8), (25, 10, 20)]


@pytest.mark.parametrize("n, m, k", DIMS)
def test_accelerations_satisfy_the_constraint_and_match_numpy(n, m, k):
    rng = np.random.default_rng(n * 100 + m)
    for _ in range(5):
        s = random_system(rng, n, m, k)
        xdd, f = C_.accelerations(**s)
        assert xdd.shape == (n,) and f.shape == (m,)
        x_ref, f_ref = numpy_accelerations(s)
        scale = 1.0 + np.linalg.norm(x_ref) + np.linalg.norm(f_ref)
        assert np.linalg.norm(s["E"] @ xdd + s["h"]) < 1e-10 * scale          # (A5)
        np.testing.assert_allclose(xdd, x_ref, rtol=0, atol=1e-10 * scale)     # (A11)
        np.testing.assert_allclose(f, f_ref, rtol=0, atol=1e-10 * scale)       # (A10)


@pytest.mark.parametrize("n, m, k", DIMS)
def test_minimum_norm_torque_matches_numpy_and_is_smallest(n, m, k):
    rng = np.random.default_rng(7 + n)
    s = random_system(rng, n, m, k)
    xdd, _ = C_.accelerations(**s)
    u = C_.minimum_norm_torque(s["A"], s["C"], s["g"], s["E"], s["h"], xdd)
    u_ref, QC, rhs = numpy_minimum_norm(s, xdd)
    np.testing.assert_allclose(u, u_ref, rtol=0, atol=1e-9 * (1 + np.linalg.norm(u_ref)))
    assert np.linalg.norm(QC @ u - rhs) < 1e-9 * (1 + np.linalg.norm(rhs))     # (3)
    # u reproduces xdd through (A11) ...
    xdd_back, _ = C_.accelerations(s["A"], s["C"], u, s["g"], s["E"], s["h"])
    np.testing.assert_allclose(xdd_back, xdd, rtol=0, atol=1e-9 * (1 + np.linalg.norm(xdd)))
    # ... and every other member u + N z of the solution family of (3) is longer.
    N = scipy.linalg.null_space(QC)
    assert N.shape[1] == k - (n - m)
    for _ in range(10 if N.shape[1] else 0):   # (3, 1, 2): k = n - m, u is the only solution
        other = u + N @ rng.standard_normal(N.shape[1])
        assert np.linalg.norm(QC @ other - rhs) < 1e-9 * (1 + np.linalg.norm(rhs))
        assert np.linalg.norm(other) > np.linalg.norm(u)


def test_reduced_equation_and_projector_surface():
    rng = np.random.default_rng(3)
    s = random_system(rng, 6, 2, 5)
    xdd, _ = C_.accelerations(**s)
    R = C_.reduced_equation(s["A"], s["C"], s["g"], s["E"], xdd)
    assert R.Ep.shape == (4, 6) and R.P.shape == (6, 6) and R.Q.shape == (4, 6)
    assert R.QC.shape == (4, 5) and R.rhs.shape == (4,)
    np.testing.assert_allclose(R.P, C_.projector(s["A"], s["E"]), atol=1e-14)
    np.testing.assert_allclose(R.Ep, C_.complement_basis(s["E"]), atol=1e-14)
    np.testing.assert_allclose(s["E"] @ R.P, 0.0, atol=1e-12)
    # The torque that generated xdd satisfies (3) for a user-supplied completion too.
    Ep = rng.standard_normal((4, 6))
    R2 = C_.reduced_equation(s["A"], s["C"], s["g"], s["E"], xdd, E_p=Ep)
    np.testing.assert_allclose(R2.Ep, Ep)
    np.testing.assert_allclose(R2.QC @ s["u"], R2.rhs, atol=1e-10 * (1 + np.abs(R2.rhs).max()))


def test_pendulum_pinned_at_one_end_against_lagrange():
    # x = (xc, yc, th), CoM = p (sin th, -cos th): (J + M p^2) thdd = u - M g0 p sin th.
    M, J, p, g0 = 1.3, 0.02, 0.35, 9.81
    th, thd, u = 0.7, -1.3, 0.4
    A = np.diag([M, M, J])
    C = np.array([[0.0], [0.0], [1.0]])
    g = np.array([0.0, -M * g0, 0.0])
    E = np.array([[1.0, 0.0, -p * np.cos(th)], [0.0, 1.0, -p * np.sin(th)]])
    h = np.array([p * np.sin(th) * thd**2, -p * np.cos(th) * thd**2])
    xdd, f = C_.accelerations(A, C, [u], g, E, h)
    thdd = (u - M * g0 * p * np.sin(th)) / (J + M * p**2)
    assert xdd[2] == pytest.approx(thdd, abs=1e-12)
    assert f[1] == pytest.approx(M * xdd[1] + M * g0, abs=1e-12)
    u_back = C_.minimum_norm_torque(A, C, g, E, h, xdd)
    assert u_back[0] == pytest.approx(u, abs=1e-12)


def test_no_constraint():
    rng = np.random.default_rng(5)
    s = random_system(rng, 4, 0, 3)
    xdd, f = C_.accelerations(**s)
    assert f.shape == (0,)
    np.testing.assert_allclose(xdd, np.linalg.solve(s["A"], s["C"] @ s["u"] + s["g"]), atol=1e-12)


def test_floor_conditions():
    f = np.array([3.0, 4.0, 10.0, 1.0, 0.0, -2.0])
    r = C_.floor_conditions(f, normal=[2, 5], tangential=[[0, 1], [3, 4]], mu=0.6)
    np.testing.assert_allclose(r.normal_force, [10.0, -2.0])
    np.testing.assert_allclose(r.tangential_force, [5.0, 1.0])
    np.testing.assert_allclose(r.friction_margin, [1.0, -2.2])
    assert not r.unilateral and not r.friction and not r.ok
    assert C_.floor_conditions(f, [2], [[0, 1]], 0.6).ok
    r = C_.floor_conditions(f, [2], [[0, 1]], 0.4)   # |f_t| = 5 > 0.4 * 10: outside the cone (b.2)
    assert r.unilateral and not r.friction


@pytest.mark.parametrize("call, name", [
    (lambda s: C_.accelerations(s["A"], s["C"], s["u"], s["g"], np.vstack([s["E"][0], 3 * s["E"][0]]), s["h"]), "E"),
    (lambda s: C_.accelerations(-s["A"], s["C"], s["u"], s["g"], s["E"], s["h"]), "A"),
    (lambda s: C_.accelerations(s["A"], s["C"], s["u"][:1], s["g"], s["E"], s["h"]), "u"),
    (lambda s: C_.accelerations(s["A"], s["C"], s["u"], s["g"], s["E"], s["h"][:1]), "h"),
    (lambda s: C_.accelerations(s["A"], s["C"], s["u"], np.full(5, np.nan), s["E"], s["h"]), "g"),
    (lambda s: C_.minimum_norm_torque(s["A"], s["C"], s["g"], s["E"], s["h"], np.ones(5)), "xdd"),
    (lambda s: C_.minimum_norm_torque(s["A"], s["C"][:, :2], s["g"], s["E"], s["h"],
                                      C_.accelerations(**s)[0]), "C"),
    (lambda s: C_.reduced_equation(s["A"], s["C"], s["g"], s["E"], np.zeros(5),
                                   E_p=np.vstack([s["E"], s["E"][:1]])), "E_p"),
    (lambda s: C_.complement_basis(np.ones((2, 5))), "E"),
    (lambda s: C_.floor_conditions(np.ones(3), [0, 1], [[2]], 0.5), "tangential"),
    (lambda s: C_.floor_conditions(np.ones(3), [0], [[3]], 0.5), "tangential"),
    (lambda s: C_.floor_conditions(np.ones(3), [0], [[1]], -1.0), "mu"),
], ids=["E-rank", "A-indefinite", "u-size", "h-size", "g-nan", "xdd-violates-constraint",
        "C-underactuated", "Ep-not-completing", "E-complement-rank", "tangential-count",
        "contact-index", "mu-negative"])
def test_errors_name_the_argument(call, name):
    s = random_system(np.random.default_rng(1), 5, 2, 3)
    with pytest.raises(ValueError, match=rf"^{name}:"):
        call(s)


def test_overflowing_solution_raises_instead_of_returning_inf():
    # found by hypothesis: a constraint row of 1e-273 passes the rank test but the
    # forces overflow; a clear ValueError instead of inf/nan
    with pytest.raises(ValueError, match="E"):
        sm.constrained.accelerations([[1.0122734172825822]], [[1.3313836873281195, 2.2e-311, -0.5496768708010125]],
                                     [1.8941274489232107, 0.16725312111276391, -9.18e-66], [1e150],
                                     [[-2.5678752309496454e-273]], [0.0])
