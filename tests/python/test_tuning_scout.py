"""Demonstration 1 of docs/tuning.md (seed 003, Scout II): the numbers of its text and the
README's tuning section, each asserted with its tolerance and reason.

- the floor at radius 1 of (32)-(36) over (c, K, K_vel);
- the tuned stride LQR on gamma_a_td over (32)-(36): the gains (K, K_vel) = (0.320, -0.451),
  the per-gait radii 0.653, 0.663, 0.663, 0.639 and the untuned 0.910;
- the convergence of the perturbed gaits at the linearised rate.

Cost (measured under load 6 on 2 cores): the searches for the floor 6 s (marked long: they
run without STRIDEMAP_QUICK=1), the rest about 1 s.
"""
import os

import numpy as np
import pytest

import stridemap as sm
from stridemap.studies.bounding import closed_loop as cl

QUICK = os.environ.get("STRIDEMAP_QUICK") == "1"
long = pytest.mark.skipif(QUICK, reason="long (6-20 s): runs without STRIDEMAP_QUICK=1")


@pytest.fixture(scope="module")
def gaits():
    return cl.gamma_a_020_gaits()


def worst_lqr_radius(gaits, x):
    try:
        return max(cl.StrideLqrDesign(g).controller(x).spectral_radius for g in gaits)
    except (sm.ConvergenceError, sm.StrideError):
        return 10.0


@pytest.fixture(scope="module")
def tuned(gaits):
    # notebook 07, section 2: BOBYQA over (K, K_vel) from the untuned (0.05, -0.05)
    return sm.tune(lambda x: worst_lqr_radius(gaits, x), [0.05, -0.05], [(0.0, 0.5), (-0.5, 0.0)],
                   max_evaluations=200)


def test_the_stride_lqr_gains_and_radii(gaits, tuned):
    # docs/tuning.md and the README: worst radius 0.663 at K = 0.320, K_vel = -0.451; the
    # per-gait radii 0.653, 0.663, 0.663, 0.639; untuned (0.05, -0.05) 0.910. Tolerances: half
    # a unit of the third decimal the docs print (5e-4). The tuner stops at xtol (code 4) or
    # ftol; the minimax of two active radii is a kink, and BOBYQA's point on it is reproducible
    # to far better than 5e-4 (measured to 1e-6 between runs).
    assert tuned.code in (1, 3, 4)
    np.testing.assert_allclose(tuned.x, [0.320, -0.451], atol=5e-4)
    assert tuned.fun == pytest.approx(0.663, abs=5e-4)
    radii = [cl.StrideLqrDesign(g).controller(tuned.x).spectral_radius for g in gaits]
    np.testing.assert_allclose(radii, [0.653, 0.663, 0.663, 0.639], atol=5e-4)
    assert worst_lqr_radius(gaits, [0.05, -0.05]) == pytest.approx(0.910, abs=5e-4)
    # the two middle gaits are the active ones of the minimax (equal to 1e-4, the kink)
    assert abs(radii[1] - radii[2]) < 1e-4 and max(radii) == pytest.approx(tuned.fun, abs=1e-12)


def test_the_perturbed_gaits_converge_at_the_linearised_rate(gaits, tuned):
    # docs/tuning.md: each gait perturbed by (xd, yd, thetad) += (1e-3, 1e-3, 1e-2) converges
    # on the nonlinear map from 1e-2 to below 1e-8 in 40 strides, at the linearised rate
    # within 0.05 over strides 10-20 (the quadratic terms are ~1e-4 relative there; the floor
    # is the map's rtol 1e-10 amplified by the gait's conditioning, measured 1e-9 to 8e-9).
    for g in gaits:
        L = cl.StrideLqrDesign(g).controller(tuned.x)
        z0 = g.z.copy()
        z0[2:] += [1e-3, 1e-3, 1e-2]
        d = np.max(np.abs(L.run(z0, 40) - g.z), axis=1)
        assert d[0] == pytest.approx(1e-2) and d[40] < 1e-8, (g.forward_speed, d[40])
        assert (d[20] / d[10]) ** 0.1 == pytest.approx(L.spectral_radius, abs=0.05)


def test_the_floor_of_the_seed_controller_is_radius_one_at_c_one(gaits):
    # docs/tuning.md: the best point of (32)-(36) is |c| = 1 with K = K_vel = 0, where the
    # worst radius is 1: with K = K_vel = 0 the energy eigenvalue is exactly 1 (no eigenvalue
    # is dropped), and eq. 34's |det DP| = |c| = 1 puts the others on the unit circle too.
    # Measured 1 + 1.2e-9 and 1 + 1.4e-8: the eigenvalues' error at rtol 1e-10, amplified by
    # the near-defective pair (below 1e-7). Either side of c = 1 the radius grows (0.99:
    # +8.3e-3, 1.01: +2.7e-2), so the floor is a kink, not a plateau.
    objs = [sm.tuning.SpectralRadius(sm.ReturnMap(g.model, sm.policies.BoundingController(g, 0.5, 0.0, 0.0)), g.z,
                                     ["c", "K", "K_vel"]) for g in gaits]
    worst = sm.tuning.worst_case(*objs)
    for c in (1.0, -1.0):
        assert worst([c, 0.0, 0.0]) == pytest.approx(1.0, abs=1e-7)
    assert worst([0.99, 0.0, 0.0]) > 1.005 and worst([1.01, 0.0, 0.0]) > 1.02


@long
def test_no_search_gets_below_the_floor(gaits):
    # docs/tuning.md: no (c, K, K_vel) in the box brings the worst of the four gaits below
    # radius 1. BOBYQA from three starts stalls above it (measured best 1.0042: the kink of
    # the max); SLSQP on the minimax form with exact gradients ends on it, at |c| = 1 with
    # K = K_vel = 0 (to 1e-4). Neither goes below 1 - 1e-6 (the eigenvalues' error, above).
    objs = [sm.tuning.SpectralRadius(sm.ReturnMap(g.model, sm.policies.BoundingController(g, 0.5, 0.0, 0.0)), g.z,
                                     ["c", "K", "K_vel"]) for g in gaits]
    worst = sm.tuning.worst_case(*objs)
    bounds = [(-1.5, 1.5), (0.0, 0.2), (-0.5, 0.5)]
    starts = ([0.5, 0.0, -0.05], [0.0, 0.0, 0.0], [-0.5, 0.01, -0.1])
    best = min(sm.tune(worst, x0, bounds, max_evaluations=300).fun for x0 in starts)
    mm = [sm.tuning.minimax(objs, x0, bounds, algorithm="LD_SLSQP", max_evaluations=200) for x0 in starts]
    best_mm = min(r.fun for r in mm)
    assert best > 1.0 - 1e-6, best
    assert 1.0 - 1e-6 < best_mm < 1.0 + 1e-5 and best_mm <= best, (best_mm, best)
    x = min(mm, key=lambda r: r.fun).x
    assert abs(abs(x[0]) - 1.0) < 1e-4 and abs(x[1]) < 1e-4 and abs(x[2]) < 1e-4, x


# --- the robust stride LQR: the basin-size objective (docs/tuning.md, demonstration 1) -----------
#
# BasinFraction draws its starts from a fixed seed, so each fraction below is a deterministic
# count of 1000 simulations; the tolerance of a measured fraction is 3/1000 (a start within
# rounding of the basin's edge may converge on one machine and not on another).


@pytest.fixture(scope="module")
def robust_designs(gaits):
    return cl.robust_designs(gaits)


def test_robust_lqr_radii_and_transient_gain(gaits, robust_designs):
    # Its spectral radii (<= 0.8, the goal; measured 0.487, 0.461, 0.415, 0.341, three
    # decimals: 5e-4) and the largest singular value of the closed-loop Jacobian (59, 69, 80,
    # 94 against 371, 417, 467, 528 for the gamma_a-only LQR: the one-stride amplification
    # that made 1e-3 perturbations fall; to 1 %).
    radii, sigma = [], []
    for d in robust_designs:
        C = d.controller(cl.ROBUST_X)
        radii.append(C.spectral_radius)
        _, J = sm.basin.ClosedLoop(C).jacobian(d.gait.z)
        sigma.append(np.linalg.svd(J, compute_uv=False)[0])
    np.testing.assert_allclose(radii, [0.487, 0.461, 0.415, 0.341], atol=5e-4)
    np.testing.assert_allclose(sigma, [59.3, 68.6, 80.3, 94.2], rtol=0.01)
    base = [sm.basin.ClosedLoop(cl.StrideLqrDesign(g).controller([0.3199, -0.4510])) for g in gaits]
    np.testing.assert_allclose([np.linalg.svd(F.jacobian(F.z_star)[1], compute_uv=False)[0] for F in base],
                               [371.3, 417.2, 467.0, 527.9], rtol=0.01)


def test_robust_lqr_basin_of_1e_3_perturbations(robust_designs):
    # The goal: >= 99 % of 1e-3 perturbations of all five coordinates converge. Held-out
    # starts (seed 1: not the tuner's seed 0), each coordinate uniform in +-1e-3: all 1000
    # converge at every gait (measured 1000/1000; another 1000, seed 8: 1000, 1000, 1000, 998).
    for d in robust_designs:
        f = sm.tuning.BasinFraction(d.controller, 1e-3, samples=1000, distribution="box", seed=1, max_strides=200)
        assert f.fraction(cl.ROBUST_X) >= 0.99, d.gait.forward_speed


@long
def test_basins_against_the_gamma_a_lqr_and_gaussian_perturbations(gaits, robust_designs):
    # The evidence of docs/tuning.md's table (1000 starts per entry, seed 1): the gamma_a-only
    # LQR at (0.320, -0.451) converges from 66, 67, 53 and 38 % of the box perturbations of 1e-3
    # (the others fall); the robust one from 100 %. Gaussian perturbations of standard
    # deviation 1e-3 (up to ~3e-3 per coordinate) and box perturbations of 2e-3 are beyond
    # its basin in part: 94.5, 92.0, 86.2, 84.6 % and 92.8, 86.9, 77.3, 74.4 %.
    def fractions(designs, x, dist, s):
        return [sm.tuning.BasinFraction(d.controller, s, samples=1000, distribution=dist, seed=1,
                                        max_strides=200).fraction(x) for d in designs]
    base = [cl.StrideLqrDesign(g) for g in gaits]
    np.testing.assert_allclose(fractions(base, [0.3199, -0.4510], "box", 1e-3), [0.663, 0.665, 0.529, 0.383],
                               atol=3e-3)
    np.testing.assert_allclose(fractions(robust_designs, cl.ROBUST_X, "normal", 1e-3), [0.945, 0.920, 0.862, 0.846],
                               atol=3e-3)
    np.testing.assert_allclose(fractions(robust_designs, cl.ROBUST_X, "box", 2e-3), [0.928, 0.869, 0.773, 0.744],
                               atol=3e-3)
