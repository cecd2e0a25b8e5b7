"""sm.tune, sm.tuning.minimax and sm.tuning.SpectralRadius refuse bad input by name, and blame
a failure on what failed: a trial point's failed stride is an infeasible point (not x0's
fault), an objective's bad output is the objective's error (not x0's, not 'constraints')."""
import numpy as np
import pytest

import stridemap as sm


def square(x):
    return float((x[0] - 0.3) ** 2)


def falls_far_from(centre, radius):
    """(x - centre)^2 where |x - centre| <= radius, a failed stride elsewhere."""
    def f(x):
        if abs(x[0] - centre) > radius:
            raise sm.StrideError(f"fell at x = {x[0]}")
        return float((x[0] - centre) ** 2)
    return f


def test_a_failed_first_trial_of_direct_is_infeasible_not_blamed_on_x0():
    # DIRECT's first trial point is the centre of the box, not x0: from x0 = 0.3 in
    # [-1, 1] it samples 0 and +-2/3, where the stride fails. Those are infeasible
    # points; x0 (feasible) is the reference, and the search finds the minimum at 0.3.
    f = falls_far_from(0.3, 0.2)
    r = sm.tune(f, [0.3], [(-1, 1)], algorithm="GN_DIRECT_L", max_evaluations=60)
    assert r.failures > 0
    assert abs(r.x[0] - 0.3) < 1e-2 and r.fun < 1e-4
    # Every failed point scored above every feasible value seen before it (worst + |worst| + 1).
    failed = np.abs(r.history_x[:, 0] - 0.3) > 0.2
    assert failed[0]                                    # the first trial point failed
    assert np.all(r.history[failed] >= 1.0)             # above f(x0) = 0 by at least 1
    # The same objective failing at x0 itself is x0's fault, by name.
    with pytest.raises(ValueError, match="x0: the objective fails at the starting point"):
        sm.tune(f, [0.9], [(-1, 1)], algorithm="GN_DIRECT_L", max_evaluations=60)


def test_x0_outside_the_bounds_is_refused_not_moved():
    with pytest.raises(ValueError, match=r"x0: x0\[0\] = 3 lies outside its bounds \[-1, 1\]"):
        sm.tune(square, [3.0], [(-1, 1)])
    with pytest.raises(ValueError, match=r"x0: x0\[1\] = -2 lies outside"):
        sm.tune(lambda x: float(x @ x), [0.0, -2.0], [(-1, 1), (-1, 1)])
    with pytest.raises(ValueError, match="x0: .* outside"):
        sm.tuning.minimax([lambda x: (x[0] ** 2, 2 * x)], [3.0], [(-1, 1)])
    # on the bound is inside
    assert sm.tune(square, [1.0], [(-1, 1)], max_evaluations=30).fun < 1e-6


def test_a_penalty_that_would_make_failures_optimal_is_refused():
    f = falls_far_from(0.3, 0.2)
    with pytest.raises(ValueError, match="penalty: must be worse"):
        sm.tune(f, [0.3], [(-1, 1)], penalty=-1e300)
    with pytest.raises(ValueError, match="penalty: must be worse"):
        sm.tune(f, [0.35], [(-1, 1)], penalty=0.0)          # f(x0) = 0.0025 > 0
    # A penalty above f(x0) is taken as given.
    r = sm.tune(f, [0.35], [(-1, 1)], algorithm="GN_DIRECT_L", max_evaluations=40, penalty=5.0)
    assert np.all(r.history[np.abs(r.history_x[:, 0] - 0.3) > 0.2] == 5.0)
    # With a penalty x0 may fail; if every point fails there is no result, and it says so.
    with pytest.raises(ValueError, match="objective: it failed at every one"):
        sm.tune(falls_far_from(5.0, 0.1), [0.0], [(-1, 1)], max_evaluations=10, penalty=1.0)


@pytest.mark.parametrize("bad, kind", [(np.array([1.0, 2.0]), "an array"), (None, "NoneType"), ("a", "str"),
                                       (1j, "complex"), (True, "bool"), ([0.5], "list")])
def test_an_objective_returning_a_non_number_is_the_objectives_error(bad, kind):
    with pytest.raises(TypeError, match=f"objective: expected a real number, got .*{kind}"):
        sm.tune(lambda x: bad, [0.3], [(-1, 1)])
    with pytest.raises(TypeError, match=r"objectives\[0\]: expected a real number"):
        sm.tuning.minimax([lambda x: bad], [0.3], [(-1, 1)], algorithm="LN_COBYLA")


def test_a_non_number_later_in_the_search_is_named_with_its_x():
    # The objective is fine at x0 and returns a string at the second point.
    calls = []

    def f(x):
        calls.append(1)
        return "oops" if len(calls) == 2 else square(x)

    with pytest.raises(TypeError, match=r"objective: expected a real number, got 'oops' \(str\) at x = \["):
        sm.tune(f, [0.0], [(-1, 1)])


def test_nan_is_the_objectives_error_not_x0s_nor_the_constraints():
    with pytest.raises(ValueError, match=r"^objective: returned nan at x = \[0.3\]"):
        sm.tune(lambda x: float("nan"), [0.3], [(-1, 1)])
    with pytest.raises(ValueError, match=r"^objective: returned inf"):
        sm.tune(lambda x: float("inf"), [0.3], [(-1, 1)])
    # In minimax the f_k are the epigraph's constraints inside; the error names the objective.
    later_nan = lambda x: float("nan") if x[0] > 0.35 else float((x[0] - 0.5) ** 2)   # noqa: E731
    with pytest.raises(ValueError, match=r"^objectives\[0\]: returned nan at x = \[0\.[4-9]"):
        sm.tuning.minimax([later_nan], [0.3], [(-1, 1)], algorithm="LN_COBYLA")
    # worst_case names the objective too
    with pytest.raises(ValueError, match=r"objectives\[1\]: returned nan"):
        sm.tuning.worst_case(square, lambda x: float("nan"))([0.0])


def test_gradient_outputs_are_checked_and_named():
    # gradient=True with an objective that returns a number
    with pytest.raises(TypeError, match=r"objective: with gradient=True it must return \(value, gradient\)"):
        sm.tune(square, [0.3], [(-1, 1)], algorithm="LD_MMA", gradient=True)
    # a gradient of the wrong length, or not finite
    with pytest.raises(ValueError, match=r"gradient: expected shape \(1,\), got \(2,\)"):
        sm.tune(square, [0.3], [(-1, 1)], algorithm="LD_MMA", gradient=lambda x: [1.0, 2.0])
    with pytest.raises(ValueError, match="gradient: every entry must be finite"):
        sm.tune(square, [0.3], [(-1, 1)], algorithm="LD_MMA", gradient=lambda x: [float("nan")])
    with pytest.raises(ValueError, match=r"objective \(its gradient\): expected shape"):
        sm.tune(lambda x: (square(x), [1.0, 2.0]), [0.3], [(-1, 1)], algorithm="LD_MMA", gradient=True)
    with pytest.raises(ValueError, match=r"objectives\[0\] \(its gradient\): expected shape \(1,\)"):
        sm.tuning.minimax([lambda x: (1.0, [1.0, 2.0])], [0.3], [(-1, 1)])


def test_minimax_argument_errors_are_named():
    # one objective without gradients under the default gradient-based algorithm
    with pytest.raises(TypeError, match=r"objectives\[0\]: with the gradient-based algorithm LD_SLSQP"):
        sm.tuning.minimax([square], [0.3], [(-1, 1)])
    with pytest.raises(ValueError, match=r"t_bounds: expected \(lower, upper\), got \(5.0,\)"):
        sm.tuning.minimax([square], [0.3], [(-1, 1)], algorithm="LN_COBYLA", t_bounds=(5.0,))
    with pytest.raises(ValueError, match="t_bounds: expected lower < upper"):
        sm.tuning.minimax([square], [0.3], [(-1, 1)], algorithm="LN_COBYLA", t_bounds=(2.0, 1.0))
    with pytest.raises(ValueError, match="t_bounds: must be finite"):
        sm.tuning.minimax([square], [0.3], [(-1, 1)], algorithm="LN_COBYLA", t_bounds=(0.0, float("inf")))
    with pytest.raises(ValueError, match=r"t_bounds: expected lower <= max_k f_k\(x0\) = 0 <= upper"):
        sm.tuning.minimax([square], [0.3], [(-1, 1)], algorithm="LN_COBYLA", t_bounds=(5.0, 6.0))
    with pytest.raises(TypeError, match="objectives: expected a sequence"):
        sm.tuning.minimax(square, [0.3], [(-1, 1)])
    with pytest.raises(ValueError, match="algorithm: minimax needs an algorithm with inequality constraints"):
        sm.tuning.minimax([square], [0.3], [(-1, 1)], algorithm="LN_BOBYQA")
    with pytest.raises(TypeError, match="max_evaluations"):
        sm.tuning.minimax([square], [0.3], [(-1, 1)], algorithm="LN_COBYLA", max_evaluations=2.5)
    # a failure at x0 is x0's
    with pytest.raises(ValueError, match="x0: an objective fails at the starting point"):
        sm.tuning.minimax([falls_far_from(0.3, 0.1)], [0.9], [(-1, 1)], algorithm="LN_COBYLA")


def test_tune_argument_errors_are_named():
    with pytest.raises(TypeError, match="bounds"):
        sm.tune(square, [0.3], "bounds")
    with pytest.raises(TypeError, match="bounds"):
        sm.tune(square, [0.3], [("a", "b")])
    with pytest.raises(ValueError, match="initial_step: every entry must be > 0"):
        sm.tune(square, [0.3], [(-1, 1)], initial_step=[-0.1])
    with pytest.raises(TypeError, match="constraints: expected a sequence"):
        sm.tune(square, [0.3], [(-1, 1)], algorithm="LN_COBYLA", constraints=square)
    with pytest.raises(TypeError, match="progress"):
        sm.tune(square, [0.3], [(-1, 1)], progress="yes")
    with pytest.raises(TypeError, match="local_algorithm"):
        sm.tune(square, [0.3], [(-1, 1)], local_algorithm=3)
    with pytest.raises(TypeError, match="constraints: expected a real number"):
        sm.tune(square, [0.3], [(-1, 1)], algorithm="LN_COBYLA", constraints=[lambda x: None])


@pytest.fixture(scope="module")
def level_gait():
    m = sm.models.Bounding()
    g = sm.find_gait(m, forward_speed=1.2, touchdown=(0.165, 0.26))
    return g, sm.ReturnMap(m, sm.policies.SymmetricTouchdown(g, c=0.5))


def test_spectral_radius_refuses_a_z_that_is_not_a_fixed_point(level_gait):
    g, P = level_gait
    z = g.z.copy()
    z[2] += 1e-3                                     # xd off the gait by 1 mm/s
    with pytest.raises(ValueError, match=r"z: not a fixed point of P: \|P\(z\) - z\| = "):
        sm.tuning.SpectralRadius(P, z, "c", trivial=(1.0, 1.0))
    # With resolve=True z is only a start of the fixed-point solve (not checked); from the
    # gait itself the re-solved point is the gait, and the radius is the same (to the
    # map's rounding, 1e-10, amplified by the eigenvalue's conditioning: 1e-8).
    rho = sm.tuning.SpectralRadius(P, g.z, "c", trivial=(1.0, 1.0))
    sm.tuning.SpectralRadius(P, z, "c", trivial=(1.0, 1.0), resolve=True)
    again = sm.tuning.SpectralRadius(P, g.z, "c", trivial=(1.0, 1.0), resolve=True)
    assert again([0.5]) == pytest.approx(rho([0.5]), abs=1e-8)


def test_spectral_radius_refuses_a_gait_that_x_moves():
    # A policy whose feedback does not vanish at the gait moves the fixed point with x: the
    # eigenvalues at the old z are not a stability measure, so the call says so.
    m = sm.models.Bounding()
    g = sm.find_gait(m, forward_speed=1.2, touchdown=(0.165, 0.26))
    P = sm.ReturnMap(m, sm.policies.FixedTouchdown(anterior=0.165, posterior=0.26))
    name = [n for n in P.alpha_names if "anterior" in n or n.endswith("_a")][0]
    rho = sm.tuning.SpectralRadius(P, g.z, name, trivial=(1.0, 0.0))
    rho([0.165])
    with pytest.raises(ValueError, match=r"z: not a fixed point of P at x = \[0.18\]"):
        rho([0.18])


def test_spectral_radius_arguments_are_named(level_gait):
    g, P = level_gait
    with pytest.raises(TypeError, match="resolve: expected True or False, got 'no'"):
        sm.tuning.SpectralRadius(P, g.z, "c", resolve="no")
    with pytest.raises(ValueError, match="trivial: must be finite, got nan"):
        sm.tuning.SpectralRadius(P, g.z, "c", trivial=(float("nan"),))
    with pytest.raises(TypeError, match="trivial"):
        sm.tuning.SpectralRadius(P, g.z, "c", trivial="1")
    with pytest.raises(ValueError, match="penalty: must be >= 1"):
        sm.tuning.SpectralRadius(P, g.z, "c", penalty=-1e300)
    with pytest.raises(ValueError, match="penalty: must be finite"):
        sm.tuning.SpectralRadius(P, g.z, "c", penalty=float("inf"))
    with pytest.raises(ValueError, match="fixed_point_tol"):
        sm.tuning.SpectralRadius(P, g.z, "c", fixed_point_tol=0.0)
    with pytest.raises(ValueError, match="parameters: expected distinct"):
        sm.tuning.SpectralRadius(P, g.z, ["c", "c"])
    with pytest.raises(TypeError, match="parameters"):
        sm.tuning.SpectralRadius(P, g.z, 3)
    rho = sm.tuning.SpectralRadius(P, g.z, "c", trivial=(1.0, 1.0))
    with pytest.raises(ValueError, match="x: expected shape"):
        rho([0.5, 0.1])
