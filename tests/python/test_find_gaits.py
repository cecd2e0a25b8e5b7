"""find_gaits: every gait deflated Newton finds at a request, checked against the scipy
reference; deflation never returns a gait twice; the search is bounded and reports
what it tried; bad inputs name the argument.

Tolerances: find_gaits integrates at rtol = atol = 1e-12 and polishes each gait to the
map's floor (~1e-13 measured), so 1e-9 for the fixed-point residual is a wide margin;
the scipy reference (DOP853 at 1e-12) agrees with the core to ~1e-9 per stride.
"""
import itertools

import numpy as np
import pytest

import stridemap as sm
from tests.reference import scipy_models as ref

REQUEST = (1.0, (0.20, 0.2033))   # the README's request (Scout II)


@pytest.fixture(scope="module")
def search():
    return sm.find_gaits(sm.models.Bounding(), *REQUEST)


def test_more_than_one_gait_at_the_readme_request(search):
    assert len(search) >= 2, search
    for g in search:
        r = float(np.max(np.abs(g.return_map(g.z) - g.z)))
        assert r <= 1e-9
        assert g.forward_speed == pytest.approx(1.0, abs=1e-12) and g.touchdown == REQUEST[1]
        # the stride of the independent scipy implementation from the same state
        np.testing.assert_allclose(ref.bounding_return_map(g.z, *REQUEST[1]), g.z, rtol=0, atol=1e-8)
        # a full Gait: stability and phase sequence
        assert g.phases[0] == "stance_anterior" and "stance_posterior" in g.phases
        assert len(g.nontrivial_eigenvalues) == 3 and g.symmetry_residual <= 1e-8
    # the gait find_gait returns is among them (theta = -0.039 rad at touchdown)
    g0 = sm.find_gait(sm.models.Bounding(), *REQUEST)
    assert min(np.linalg.norm(g.z - g0.z) for g in search) < 1e-6
    assert any(g.z[1] < -0.2 for g in search)  # and a high-pitch gait
    # sorted by the non-trivial spectral radius, most stable first
    rho = [g.nontrivial_spectral_radius for g in search]
    assert rho == sorted(rho)


def test_the_search_reports_what_it_tried(search):
    assert search.attempts <= 200
    assert search.attempts == len(search) + search.duplicates + sum(search.failures.values())
    assert search.converged >= len(search)
    assert len(search.starts) == 1 + 7 * 7  # the base gait, then the 7 x 7 grid of (theta, thetad)
    assert set(search.spread) == {"theta", "thetad"}
    text = repr(search)
    assert f"{search.attempts} attempts" in text and "failures" in text


def test_deflation_never_returns_a_gait_twice():
    m = sm.models.Bounding()
    g = sm.find_gait(m, *REQUEST, rtol=1e-12, atol=1e-12, tol=1e-10)
    rng = np.random.default_rng(1)
    guesses = [g.z] + [g.z + 1e-6 * rng.standard_normal(5) for _ in range(8)]
    # distinct=1e-12: the deduplication cannot merge them; deflation has to keep them apart
    r = sm.find_gaits(m, *REQUEST, guesses=guesses, samples=1, distinct=1e-12)
    near = [x for x in r if np.linalg.norm(x.z - g.z) < 1e-3]
    assert len(near) == 1, r
    for a, b in itertools.combinations(r.gaits, 2):
        assert np.linalg.norm(a.z - b.z) > 1e-6


def test_the_number_of_attempts_is_bounded():
    r = sm.find_gaits(sm.models.Bounding(), *REQUEST, max_attempts=3)
    assert r.attempts == 3 and len(r) <= 3


def test_an_empty_answer_is_informative():
    # a spread where no start is in the section's domain and no base gait can be reached
    r = sm.find_gaits(sm.models.Bounding(), 1.2, (0.20, 0.9), spread={"theta": (1.2, 1.3)}, samples=2,
                      max_attempts=5)
    assert len(r) == 0
    assert r.attempts == sum(r.failures.values()) + r.duplicates
    assert r.notes and "the continuation from the seed gaits found no base gait" in r.notes[0]
    assert "0 gaits" in repr(r)


def test_other_models():
    r = sm.find_gaits(sm.models.SLIP(), 3.0, 0.3, samples=5)
    assert len(r) >= 1 and all(np.max(np.abs(g.return_map(g.z) - g.z)) <= 1e-9 for g in r)
    np.testing.assert_allclose(ref.slip_apex_map(r[0].z, 0.3), r[0].z, rtol=0, atol=1e-8)
    r = sm.find_gaits(sm.models.Pronking.passive(), 0.8, (0.12, 0.12), samples=3)
    assert len(r) >= 1 and all(np.max(np.abs(g.return_map(g.z) - g.z)) <= 1e-9 for g in r)


@pytest.mark.parametrize("kwargs, name", [
    (dict(forward_speed=0.0), "forward_speed"), (dict(forward_speed=-1.0), "forward_speed"),
    (dict(forward_speed=float("inf")), "forward_speed"), (dict(touchdown=(0.2, 1.6)), "touchdown"),
    (dict(touchdown=(0.2, -2.0)), "touchdown"), (dict(touchdown=(0.2,)), "touchdown"),
    (dict(samples=0), "samples"), (dict(max_attempts=0), "max_attempts"), (dict(tol=0.0), "tol"),
    (dict(spread={"pitch": (0, 1)}), "spread"), (dict(spread={"theta": (0.3, -0.3)}), "spread"),
    (dict(power=0.5), "power"), (dict(shift=-1.0), "shift"), (dict(guesses=[[0.3, 0.0]]), "guesses")])
def test_bad_inputs_name_the_argument(kwargs, name):
    args = dict(forward_speed=1.0, touchdown=(0.20, 0.2033))
    args.update(kwargs)
    with pytest.raises(ValueError, match=f"^{name}"):
        sm.find_gaits(sm.models.Bounding(), args.pop("forward_speed"), args.pop("touchdown"), **args)
