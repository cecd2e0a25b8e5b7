"""sm.tune (NLopt through the core) and its ready objectives."""
import numpy as np
import pytest

import stridemap as sm

# Runs against an installed wheel too (tests/packaging/test_wheel.py).
pytestmark = pytest.mark.wheel_safe


def rosenbrock(x):
    return (1 - x[0]) ** 2 + 100 * (x[1] - x[0] ** 2) ** 2


def rosenbrock_gradient(x):
    return np.array([-2 * (1 - x[0]) - 400 * x[0] * (x[1] - x[0] ** 2), 200 * (x[1] - x[0] ** 2)])


@pytest.mark.parametrize("algorithm, gradient", [("LN_BOBYQA", None), ("LD_SLSQP", rosenbrock_gradient)])
def test_tune_finds_the_rosenbrock_minimum(algorithm, gradient):
    # Closed form: the minimum is at (1, 1) with f = 0.
    r = sm.tune(rosenbrock, [-1.2, 1.0], [(-2, 2), (-2, 2)], algorithm=algorithm, gradient=gradient,
                max_evaluations=2000, xtol=1e-12)
    assert np.max(np.abs(r.x - 1.0)) < 1e-6
    assert r.fun < 1e-12 and r.success and 1 <= r.code <= 6
    assert r.evaluations == len(r.history) == len(r.history_x)
    assert r.history.min() == pytest.approx(r.fun, abs=1e-15)
    assert rosenbrock(r.history_x[np.argmin(r.history)]) == pytest.approx(r.history.min(), abs=1e-15)


def test_gradient_true_takes_value_and_gradient_from_the_objective():
    r = sm.tune(lambda x: (rosenbrock(x), rosenbrock_gradient(x)), [-1.2, 1.0], [(-2, 2), (-2, 2)],
                algorithm="LD_SLSQP", gradient=True, max_evaluations=2000, xtol=1e-12)
    assert np.max(np.abs(r.x - 1.0)) < 1e-6


def test_max_evaluations_is_honoured_and_reported():
    r = sm.tune(rosenbrock, [-1.2, 1.0], [(-2, 2), (-2, 2)], max_evaluations=9)
    assert r.evaluations == 9 and r.code == 5 and "evaluations" in r.message


def test_bad_arguments_are_named():
    f, x0, b = rosenbrock, [0.0, 0.0], [(-1, 1), (-1, 1)]
    with pytest.raises(ValueError, match="algorithm"):
        sm.tune(f, x0, b, algorithm="LN_NOSUCH")
    with pytest.raises(ValueError, match="gradient"):
        sm.tune(f, x0, b, algorithm="LD_MMA")
    with pytest.raises(ValueError, match="bounds"):
        sm.tune(f, x0, [(1, -1), (-1, 1)])
    with pytest.raises(ValueError, match="bounds"):
        sm.tune(f, x0, [(-1, 1)])
    with pytest.raises(ValueError, match="bounds"):
        sm.tune(f, x0, [(-np.inf, 1), (-1, 1)])
    with pytest.raises(TypeError, match="max_evaluations"):
        sm.tune(f, x0, b, max_evaluations=2.5)
    with pytest.raises(TypeError, match="objective"):
        sm.tune(3.0, x0, b)
    with pytest.raises(ValueError, match="objective"):
        sm.tune(lambda x: float("nan"), x0, b)


def test_an_exception_in_the_objective_is_reraised_unchanged():
    calls = []

    def f(x):
        calls.append(1)
        if len(calls) == 4:
            raise ZeroDivisionError("from the objective")
        return rosenbrock(x)

    with pytest.raises(ZeroDivisionError, match="from the objective"):
        sm.tune(f, [0.0, 0.0], [(-1, 1), (-1, 1)])
    assert len(calls) == 4


@pytest.fixture(scope="module")
def level_gait():
    m = sm.models.Bounding()
    g = sm.find_gait(m, forward_speed=1.2, touchdown=(0.165, 0.26))
    P = sm.ReturnMap(m, sm.policies.SymmetricTouchdown(g, c=0.5))
    return g, P


def test_spectral_radius_gradient_matches_central_differences(level_gait):
    # The eigenvalue perturbation formula (with dDP/dc from differences of exact Jacobians)
    # against central differences of the objective itself. The dominant pair is simple at
    # c = 0.5; the difference's error is ~h^2 rho''' + 1e-11 / h (map noise at rtol 1e-10).
    g, P = level_gait
    f = sm.tuning.SpectralRadius(P, g.z, "c", trivial=(1.0, 1.0))
    for c in (0.5, -0.3):
        value, grad = f.value_and_gradient([c])
        h = 1e-4
        fd = (f([c + h]) - f([c - h])) / (2 * h)
        assert value == pytest.approx(f([c]), abs=1e-14)
        assert grad[0] == pytest.approx(fd, rel=1e-5, abs=1e-7)


def test_tuned_gain_beats_every_gain_of_the_root_locus_grid(level_gait):
    # The root locus of (32)-(33) over 301 gains in [-1.5, 1.5] (closed_loop.root_locus, an
    # independent sweep) bounds the minimum from above; the tuner must reach at least that
    # (to the map's rounding, 1e-9), and |det DP| = |c| (eq 34) holds at the tuned gain.
    g, P = level_gait
    f = sm.tuning.SpectralRadius(P, g.z, "c", trivial=(1.0, 1.0))
    rl = sm.studies.bounding.root_locus(g)
    c_grid, rho_grid = rl.best()
    for algorithm, kw in (("LN_BOBYQA", {}), ("LD_MMA", dict(gradient=True))):
        obj = f.value_and_gradient if kw else f
        r = sm.tune(obj, [0.5], [(-0.99, 0.99)], algorithm=algorithm, max_evaluations=100, **kw)
        assert r.fun <= rho_grid + 1e-9, (algorithm, r.fun, rho_grid)
        assert abs(r.x[0] - c_grid) <= 0.01        # within the grid's spacing (0.01)
        assert r.fun < 1.0                          # stabilising
    r = sm.tune(f, [0.5], [(-0.99, 0.99)])
    assert np.max(np.abs(r.eigenvalues)) == pytest.approx(r.fun, abs=1e-14)
    _, A = P.jacobian(g.z, f.alpha(r.x))
    assert abs(np.linalg.det(A)) == pytest.approx(abs(r.x[0]), rel=1e-6)


def test_worst_case_is_the_largest_objective_and_tunes_derivative_free():
    f1 = lambda x: (x[0] - 1) ** 2   # noqa: E731
    f2 = lambda x: (x[0] + 1) ** 2   # noqa: E731
    w = sm.tuning.worst_case(f1, f2)
    assert w([0.5]) == pytest.approx(2.25)
    r = sm.tune(w, [0.7], [(-3, 3)], algorithm="LN_COBYLA", max_evaluations=200, xtol=1e-10)
    assert abs(r.x[0]) < 1e-6 and r.fun == pytest.approx(1.0, abs=1e-6)   # minimax at 0
    with pytest.raises(ValueError, match="objectives"):
        sm.tuning.worst_case()


def test_spectral_radius_arguments(level_gait):
    g, P = level_gait
    with pytest.raises(ValueError, match="parameters"):
        sm.tuning.SpectralRadius(P, g.z, "nosuch")
    with pytest.raises(TypeError, match="ReturnMap"):
        sm.tuning.SpectralRadius("P", g.z, "c")
    with pytest.raises(ValueError, match="z"):
        sm.tuning.SpectralRadius(P, g.z[:3], "c")


def test_progress_bar_does_not_change_the_result(capsys):
    a = sm.tune(rosenbrock, [-1.2, 1.0], [(-2, 2), (-2, 2)], max_evaluations=50)
    b = sm.tune(rosenbrock, [-1.2, 1.0], [(-2, 2), (-2, 2)], max_evaluations=50, progress=True)
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.history, b.history)
    assert "tune (LN_BOBYQA)" in capsys.readouterr().err


def test_a_failed_stride_at_a_trial_point_is_infeasible_not_a_crash():
    # f = (x - 0.5)^2 where the "stride" succeeds (|x| <= 0.8), StrideError elsewhere.
    # DIRECT samples the whole interval, so it meets the failures; the minimum is at 0.5.
    def f(x):
        if abs(x[0]) > 0.8:
            raise sm.StrideError(f"fell at x = {x[0]}")
        return (x[0] - 0.5) ** 2

    r = sm.tune(f, [0.0], [(-1, 1)], algorithm="GN_DIRECT_L", max_evaluations=300, xtol=1e-6)
    assert r.failures > 0
    assert abs(r.x[0] - 0.5) < 1e-3
    failed = np.abs(r.history_x[:, 0]) > 0.8
    assert failed.sum() == r.failures
    # A failed point is worse than every feasible value seen before it.
    for i in np.flatnonzero(failed):
        assert r.history[i] > np.max(r.history[:i][~failed[:i]])
    r = sm.tune(f, [0.0], [(-1, 1)], algorithm="GN_DIRECT_L", max_evaluations=300, penalty=7.0)
    assert np.all(r.history[np.abs(r.history_x[:, 0]) > 0.8] == 7.0)
    with pytest.raises(ValueError, match="x0"):
        sm.tune(f, [0.9], [(-1, 1)])
    with pytest.raises(ValueError, match="penalty"):
        sm.tune(f, [0.0], [(-1, 1)], penalty=float("inf"))


def test_constraints_give_the_lagrange_point():
    # min x + y on the unit disc: -(1, 1)/sqrt(2) (the constraint is active there).
    obj = lambda x: (x[0] + x[1], np.ones(2))                  # noqa: E731
    disc = lambda x: (x @ x - 1.0, 2 * np.asarray(x))         # noqa: E731
    r = sm.tune(obj, [0.0, 0.0], [(-2, 2), (-2, 2)], algorithm="LD_SLSQP", gradient=True,
                constraints=[disc], xtol=1e-12, constraint_tol=1e-12)
    assert np.allclose(r.x, -np.sqrt(0.5), atol=1e-8)
    assert r.fun == pytest.approx(-np.sqrt(2), abs=1e-8)
    assert abs(r.max_constraint) < 1e-8
    r = sm.tune(lambda x: x[0] + x[1], [0.0, 0.0], [(-2, 2), (-2, 2)], algorithm="LN_COBYLA",
                constraints=[lambda x: x @ x - 1.0], max_evaluations=2000, xtol=1e-10)
    assert np.allclose(r.x, -np.sqrt(0.5), atol=1e-5)
    with pytest.raises(ValueError, match="constraints.*LN_BOBYQA|LN_BOBYQA.*constraints"):
        sm.tune(lambda x: x[0], [0.0], [(-1, 1)], constraints=[lambda x: x[0]])
    with pytest.raises(TypeError, match="constraints"):
        sm.tune(lambda x: x[0], [0.0], [(-1, 1)], algorithm="LN_COBYLA", constraints=[1.0])


def test_minimax_solves_the_kink_exactly_with_gradients():
    # max((x-1)^2 + y^2, (x+1)^2 + y^2) has its minimum 1 at (0, 0), on the kink of the max.
    # The epigraph form is smooth: SLSQP lands on it to the tolerance.
    f1 = lambda x: ((x[0] - 1) ** 2 + x[1] ** 2, np.array([2 * (x[0] - 1), 2 * x[1]]))   # noqa: E731
    f2 = lambda x: ((x[0] + 1) ** 2 + x[1] ** 2, np.array([2 * (x[0] + 1), 2 * x[1]]))   # noqa: E731
    for algorithm in ("LD_SLSQP", "LD_MMA"):
        r = sm.tuning.minimax([f1, f2], [0.7, 0.3], [(-3, 3), (-3, 3)], algorithm=algorithm,
                              max_evaluations=500, xtol=1e-12)
        assert np.abs(r.x).max() < 1e-6, algorithm
        # Near (0, 0), f_1,2 = 1 -+ 2x + x^2 + y^2: |x|, |y| < 1e-6 bounds |f - 1| by 2.1e-6.
        assert r.fun == pytest.approx(1.0, abs=2.1e-6), algorithm
        assert r.values == pytest.approx([1.0, 1.0], abs=2.1e-6)    # both active at the minimax
        assert r.history[0] == pytest.approx(max(f1([0.7, 0.3])[0], f2([0.7, 0.3])[0]))
    v1 = lambda x: (x[0] - 1) ** 2 + x[1] ** 2   # noqa: E731
    v2 = lambda x: (x[0] + 1) ** 2 + x[1] ** 2   # noqa: E731
    r = sm.tuning.minimax([v1, v2], [0.7, 0.3], [(-3, 3), (-3, 3)], algorithm="LN_COBYLA",
                          max_evaluations=2000, xtol=1e-10)
    assert r.fun == pytest.approx(1.0, abs=1e-6)
    with pytest.raises(ValueError, match="objectives"):
        sm.tuning.minimax([], [0.0], [(-1, 1)])
    with pytest.raises(ValueError, match="t_bounds"):
        sm.tuning.minimax([v1], [0.0, 0.0], [(-1, 1), (-1, 1)], algorithm="LN_COBYLA", t_bounds=(5, 6))


def test_minimax_over_two_gaits_with_exact_spectral_radius_gradients(level_gait):
    # The robust gain c of (32)-(33) for two gaits. The root loci (an independent 301-gain
    # sweep) bound the minimax from above; here the 1.2 m/s gait dominates (the 1.24 m/s one
    # is below it at its optimum), so the KKT conditions say the minimax is the 1.2 m/s
    # gait's own minimum, with the other constraint inactive.
    g, P = level_gait
    m = g.model
    g2 = sm.find_gait(m, forward_speed=1.24, touchdown=(0.172, 0.26))
    P2 = sm.ReturnMap(m, sm.policies.SymmetricTouchdown(g2, c=0.5))
    f1 = sm.tuning.SpectralRadius(P, g.z, "c", trivial=(1.0, 1.0))
    f2 = sm.tuning.SpectralRadius(P2, g2.z, "c", trivial=(1.0, 1.0))
    rl1, rl2 = sm.studies.bounding.root_locus(g), sm.studies.bounding.root_locus(g2)
    grid = np.maximum(rl1.spectral_radius, rl2.spectral_radius)
    r = sm.tuning.minimax([f1, f2], [0.5], [(-0.99, 0.99)], xtol=1e-10)
    assert r.fun <= grid.min() + 1e-9
    assert abs(r.x[0] - rl1.c[np.argmin(grid)]) <= 0.01
    assert r.values[1] < r.values[0] - 1e-3                        # inactive
    alone = sm.tune(f1.value_and_gradient, [0.5], [(-0.99, 0.99)], algorithm="LD_SLSQP", gradient=True,
                    xtol=1e-10)
    assert r.fun == pytest.approx(alone.fun, abs=1e-9)
    assert np.max(np.abs(r.eigenvalues)) == pytest.approx(r.fun, abs=1e-12)
