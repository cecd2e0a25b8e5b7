"""sm.tune (NLopt through the core) and its ready objectives."""
import numpy as np
import pytest

import stridemap as sm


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
    rl = sm.root_locus(g)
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
