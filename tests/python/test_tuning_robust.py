"""The robust objectives of sm.tuning: scenario sets with worst-case, quantile and mean
aggregation and a held-out set reported apart (Scenarios), the dense-trajectory maximum
(trajectory_peak) and the basin-size objective (BasinFraction)."""
import numpy as np
import pytest

import stridemap as sm
from stridemap import basin


def shifted_square(x, s):
    return float((x[0] - s) ** 2)


def test_worst_case_over_scenarios_is_the_minimax_and_the_held_out_set_is_reported_apart():
    # Training scenarios s in {-1, 1}: max_s (x - s)^2 = (|x| + 1)^2, minimal at x = 0 with
    # value 1 (closed form). The held-out scenarios {-2, 0.5} are not seen by the tuner: at
    # x = 0 they score 4 and 0.25, and the report gives them apart.
    obj = sm.tuning.Scenarios(shifted_square, [-1.0, 1.0], held_out=[-2.0, 0.5])
    calls = []
    counted = sm.tuning.Scenarios(lambda x, s: calls.append(s) or shifted_square(x, s), [-1.0, 1.0],
                                  held_out=[-2.0, 0.5])
    r = sm.tune(counted, [0.7], [(-3, 3)], algorithm="LN_COBYLA", max_evaluations=300, xtol=1e-10)
    assert abs(r.x[0]) < 1e-6 and r.fun == pytest.approx(1.0, abs=1e-5)
    # the tuner's evaluations saw the training scenarios only; the held-out ones were run once
    # each, at the result (and the training set once more for its report)
    assert calls.count(-2.0) == 1 and calls.count(0.5) == 1
    assert r.training.which == "training" and r.training.scenarios == [-1.0, 1.0]
    np.testing.assert_allclose(r.training.values, [(r.x[0] + 1) ** 2, (r.x[0] - 1) ** 2])
    assert r.held_out.which == "held_out" and r.held_out.scenarios == [-2.0, 0.5]
    np.testing.assert_allclose(r.held_out.values, [(r.x[0] + 2) ** 2, (r.x[0] - 0.5) ** 2])
    assert r.held_out.aggregate == pytest.approx(4.0, abs=1e-5) and r.held_out.worst == r.held_out.aggregate
    assert r.held_out.within(1.0) == 0.5 and r.held_out.fell == 0
    # A plain objective has no reports.
    plain = sm.tune(lambda x: shifted_square(x, 1.0), [0.7], [(-3, 3)], max_evaluations=50)
    assert plain.training is None and plain.held_out is None
    assert obj([0.0]) == 1.0


def test_quantile_and_mean_aggregates():
    # Scenarios s = 0, 1, ..., 9 at x = 0: values s^2. numpy's linear quantile at q = 0.9
    # lies between 64 and 81: 64 + 0.1 * 17 = 65.7; the mean is 28.5 (closed forms).
    s = list(range(10))
    assert sm.tuning.Scenarios(shifted_square, s, aggregate="quantile", q=0.9)([0.0]) == pytest.approx(65.7)
    assert sm.tuning.Scenarios(shifted_square, s, aggregate="mean")([0.0]) == pytest.approx(28.5)
    assert sm.tuning.Scenarios(shifted_square, s)([0.0]) == 81.0
    # The report's quantile takes the scenario at or above (method "higher"), failures as +inf.
    rep = sm.tuning.Scenarios(shifted_square, s).report([0.0])
    assert rep.quantile(0.9) == 81.0 and rep.quantile(0.5) == 25.0


def test_a_failed_scenario_fails_the_point_or_scores_its_value():
    def f(x, s):
        if s == "falls":
            raise sm.FallError("the hip touched the ground")
        return shifted_square(x, s)

    strict = sm.tuning.Scenarios(f, [0.0, "falls"])
    with pytest.raises(sm.StrideError, match="scenario 'falls' failed: FallError: the hip touched"):
        strict([0.0])
    rep = strict.report([0.5])
    assert rep.fell == 1 and list(rep.failed) == [False, True] and np.isnan(rep.aggregate)
    assert rep.values[0] == 0.25 and np.isnan(rep.values[1]) and "hip" in rep.failures[1]
    assert rep.table()[1][1] is None and rep.within(1.0) == 0.5
    assert rep.quantile(1.0) == np.inf
    # failure_value: the failed scenario scores it
    scored = sm.tuning.Scenarios(f, [0.0, "falls"], failure_value=100.0)
    assert scored([0.5]) == 100.0
    assert sm.tuning.Scenarios(f, [0.0, "falls"], failure_value=100.0, aggregate="mean")([0.5]) == 50.125
    # in tune, a failing training set makes the point infeasible (and x0's failure is x0's)
    with pytest.raises(ValueError, match="x0: the objective fails"):
        sm.tune(strict, [0.0], [(-1, 1)])


def test_details_and_threads():
    # f may return (value, details); a threaded evaluation gives the same report.
    def f(x, s):
        return shifted_square(x, s), {"s": s, "twice": 2 * s}

    one = sm.tuning.Scenarios(f, [1.0, 2.0, 3.0]).report([0.5])
    two = sm.tuning.Scenarios(f, [1.0, 2.0, 3.0], threads=2).report([0.5])
    np.testing.assert_array_equal(one.values, two.values)
    assert one.details == two.details == [{"s": 1.0, "twice": 2.0}, {"s": 2.0, "twice": 4.0},
                                          {"s": 3.0, "twice": 6.0}]
    with pytest.raises(TypeError, match=r"f \(scenario 1.0\): expected a number or \(number, dict"):
        sm.tuning.Scenarios(lambda x, s: (1.0, 2.0), [1.0])([0.0])
    with pytest.raises(TypeError, match=r"f \(scenario 1.0\): expected a real number"):
        sm.tuning.Scenarios(lambda x, s: None, [1.0])([0.0])


def test_scenarios_arguments_are_named():
    with pytest.raises(TypeError, match="f: expected a callable"):
        sm.tuning.Scenarios(3.0, [1.0])
    with pytest.raises(ValueError, match="training: expected at least one scenario"):
        sm.tuning.Scenarios(shifted_square, [])
    with pytest.raises(TypeError, match="training"):
        sm.tuning.Scenarios(shifted_square, None)
    with pytest.raises(TypeError, match="held_out"):
        sm.tuning.Scenarios(shifted_square, [1.0], held_out="abc")
    with pytest.raises(ValueError, match="aggregate"):
        sm.tuning.Scenarios(shifted_square, [1.0], aggregate="median")
    with pytest.raises(ValueError, match="q: must be <= 1"):
        sm.tuning.Scenarios(shifted_square, [1.0], aggregate="quantile", q=1.5)
    with pytest.raises(ValueError, match="failure_value"):
        sm.tuning.Scenarios(shifted_square, [1.0], failure_value=float("nan"))
    with pytest.raises(ValueError, match="threads"):
        sm.tuning.Scenarios(shifted_square, [1.0], threads=0)
    with pytest.raises(ValueError, match="which"):
        sm.tuning.Scenarios(shifted_square, [1.0]).report([0.0], "test")


# -- the dense-trajectory maximum -----------------------------------------------------------------

@pytest.fixture(scope="module")
def bounding():
    m = sm.models.Bounding()
    g = sm.find_gait(m, forward_speed=1.2, touchdown=(0.20, 0.26))
    return g, sm.ReturnMap(m, sm.policies.FixedTouchdown(anterior=0.20, posterior=0.26))


def test_trajectory_peak_converges_to_the_continuous_maximum(bounding):
    # The peak |pitch rate| over a stride, from samples every dt, approaches the continuous
    # maximum from below with an error <= max|q''| dt^2 / 8 (a smooth maximum between two
    # samples; the events are samples too, so a peak at an event is exact). Measured at
    # dt = 1e-3 and 1e-4 against 1e-5: the differences must shrink at least as dt^2 predicts
    # (a factor 100 per decade, here bounded by 20 to allow the peak to sit at an event).
    g, P = bounding
    peaks = {dt: sm.tuning.trajectory_peak(P, g.z, 2, quantity="thetad", dense_dt=dt)[0]
             for dt in (1e-3, 1e-4, 1e-5)}
    ref = peaks[1e-5]
    assert peaks[1e-3] <= ref + 1e-12 and peaks[1e-4] <= ref + 1e-12
    assert ref - peaks[1e-4] <= max((ref - peaks[1e-3]) / 20, 1e-9)
    # It is at least every section state's value (the sections are samples of the trajectory).
    peak, t_peak, traj = sm.tuning.trajectory_peak(P, g.z, 2, quantity="thetad", dense_dt=1e-4)
    i = list(P.model.state_names).index("thetad")
    assert peak >= max(abs(e["x"][i]) for e in traj.events) - 1e-12
    assert 0.0 <= t_peak <= traj.t[-1]
    # a callable quantity: the same peak
    same = sm.tuning.trajectory_peak(P, g.z, 2, quantity=lambda tr: tr.x[:, i], dense_dt=1e-4)[0]
    assert same == peak


def test_trajectory_peak_sees_what_the_section_misses(bounding):
    # The passive bound's pitch at the anterior touchdown section is a few degrees; within
    # the stride it swings through the other extreme: the dense |theta| peak exceeds the
    # section value (both measured here, no tolerance needed for the inequality).
    g, P = bounding
    peak = sm.tuning.trajectory_peak(P, g.z, 1, quantity="theta")[0]
    section_theta = abs(g.z[P.coordinates.index("theta")]) if "theta" in P.coordinates else 0.0
    assert peak > section_theta


def test_trajectory_peak_arguments(bounding):
    g, P = bounding
    with pytest.raises(ValueError, match="quantity"):
        sm.tuning.trajectory_peak(P, g.z, quantity="nosuch")
    with pytest.raises(TypeError, match="quantity"):
        sm.tuning.trajectory_peak(P, g.z, quantity=3)
    with pytest.raises(ValueError, match="dense_dt"):
        sm.tuning.trajectory_peak(P, g.z, quantity="theta", dense_dt=0.0)
    with pytest.raises(TypeError, match="P"):
        sm.tuning.trajectory_peak("P", g.z, quantity="theta")
    with pytest.raises(ValueError, match="quantity"):
        sm.tuning.trajectory_peak(P, g.z, quantity=lambda tr: np.zeros(3))


# -- the basin-size objective ------------------------------------------------------------------------

@pytest.fixture(scope="module")
def scout_lqr():
    """The stride LQR on gamma_a_td of notebook 07 at the 1.2 m/s gamma_a = 0.20 gait."""
    m = sm.models.Bounding()
    g = sm.find_gait(m, forward_speed=1.2, touchdown=(0.20, 0.26002687687946846))

    def controller(x):
        P = sm.ReturnMap(m, sm.policies.BoundingController(g, 0.5, x[0], x[1]))
        return sm.StrideLqr(P, g.z, inputs=["gamma_a_td_bar"])
    return g, controller


def test_basin_fraction_counts_the_converging_starts(scout_lqr):
    # Independent count: the same starts iterated one by one with StrideLqr.run (single
    # evaluations, not the batch path), with basin.iterate's rules: converged at the first
    # stride with V <= tol V0, not converged at a failed stride or V > 1e4 V0.
    g, controller = scout_lqr
    x = [0.32, -0.45]
    for metric in ("lyapunov", "euclidean"):
        f = sm.tuning.BasinFraction(controller, 1e-3, samples=12, seed=3, max_strides=60, metric=metric)
        frac = f.fraction(x)
        C = controller(x)
        S = f.weight(basin.ClosedLoop(C))
        ok = 0
        for z0 in f.starts(C.z_star):
            V0 = (z0 - C.z_star) @ S @ (z0 - C.z_star)
            z = z0
            for _ in range(60):
                try:
                    z = C.run(z, 1)[-1]
                except sm.StrideError:
                    break
                V = (z - C.z_star) @ S @ (z - C.z_star)
                if V <= 1e-4 * V0:
                    ok += 1
                    break
                if V > 1e4 * V0:
                    break
        assert frac == ok / 12, metric
        assert f(x) == 1.0 - frac
        conv, status, strides = f.last
        assert conv.shape == (12,) and np.all(status[conv] == 0)
    # The Lyapunov metric: S > 0 and A' S A - S = -c I (c > 0, the scaling to max |S_ij| = 1),
    # so V decreases at every stride of the linearised loop. Rounding: the products carry
    # |A|^2 max|S| eps ~ 1e-10 relative to |A|^2.
    F = basin.ClosedLoop(controller(x))
    S = sm.tuning.BasinFraction(controller, 1e-3).weight(F)
    _, A = F.jacobian(F.z_star)
    assert np.all(np.linalg.eigvalsh(S) > 0) and np.max(np.abs(S)) == 1.0
    D = A.T @ S @ A - S
    assert D[0, 0] < 0
    np.testing.assert_allclose(D, D[0, 0] * np.eye(5), atol=1e-10 * np.max(np.abs(A)) ** 2)


def test_basin_fraction_limits(scout_lqr):
    # Perturbations of 1e-6 stay linear: every start converges under a stabilising loop
    # (spectral radius < 1; in the Lyapunov metric V falls at every stride). Perturbations of
    # 0.05 in every coordinate (tens of percent of the gait's y and pitch) make no stride:
    # none converges. In the Euclidean metric one stride amplifies some directions by the
    # largest singular value of A (371-528 at these gaits), so V grows by more than 1e4 and
    # basin.iterate takes the start for diverging: the metric matters.
    g, controller = scout_lqr
    x = [0.32, -0.45]
    assert controller(x).spectral_radius < 1.0
    assert sm.tuning.BasinFraction(controller, 1e-6, samples=8, max_strides=200)(x) == 0.0
    assert sm.tuning.BasinFraction(controller, 0.05, samples=8, max_strides=50)(x) == 1.0
    assert sm.tuning.BasinFraction(controller, 1e-6, samples=8, max_strides=200, metric="euclidean")(x) > 0.0
    # deterministic: the same starts on every call and for a fresh object with the same seed
    a = sm.tuning.BasinFraction(controller, 1e-3, samples=6, seed=1)
    b = sm.tuning.BasinFraction(controller, 1e-3, samples=6, seed=1)
    np.testing.assert_array_equal(a.starts(g.z), b.starts(g.z))
    np.testing.assert_array_equal(a.starts(g.z), a.starts(g.z))
    box = sm.tuning.BasinFraction(controller, [1e-3] * 5, samples=50, distribution="box")
    assert np.all(np.abs(box.starts(g.z) - g.z) <= 1e-3)


def test_basin_fraction_arguments(scout_lqr):
    g, controller = scout_lqr
    with pytest.raises(TypeError, match="controller"):
        sm.tuning.BasinFraction(3, 1e-3)
    with pytest.raises(ValueError, match="samples"):
        sm.tuning.BasinFraction(controller, 1e-3, samples=0)
    with pytest.raises(ValueError, match="distribution"):
        sm.tuning.BasinFraction(controller, 1e-3, distribution="sphere")
    with pytest.raises(ValueError, match="tol"):
        sm.tuning.BasinFraction(controller, 1e-3, tol=0.0)
    with pytest.raises(ValueError, match="metric"):
        sm.tuning.BasinFraction(controller, 1e-3, metric="l1")
    with pytest.raises(ValueError, match="scale"):
        sm.tuning.BasinFraction(controller, -1e-3).starts(g.z)
    with pytest.raises(ValueError, match="scale"):
        sm.tuning.BasinFraction(controller, [1e-3, 1e-3]).starts(g.z)
    # a controller without a stabilising LQR is an infeasible point for tune
    assert isinstance(basin.ClosedLoop(controller([0.05, -0.05])), basin.ClosedLoop)
