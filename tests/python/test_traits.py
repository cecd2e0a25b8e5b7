"""Model traits: find_gait and continue_family on every built-in model through its
traits alone, the homotopy that crosses a fold, and the errors of a model without
traits.

Tolerances: the maps integrate at rtol = atol = 1e-12, where a conservative map's
fixed point is attainable to ~1e-11 (its energy drift), so 1e-9 is a margin of 100;
the scipy reference (DOP853 at 1e-12) agrees with the core to ~1e-9 per stride
(README, benchmarks), so a stride compared with it is checked to 1e-8.
"""
import numpy as np
import pytest

import stridemap as sm
from stridemap import _core, traits
from stridemap.studies.minitaur import thesis_tables
from tests.reference import scipy_models as ref

ACCURATE = dict(rtol=1e-12, atol=1e-12)


def _fixed_point_residual(g):
    return float(np.max(np.abs(g.return_map(g.z) - g.z)))


# -- every model through find_gait and continue_family ---------------------------------------

def test_slip_gait_agrees_with_scipy():
    g = sm.find_gait(sm.models.SLIP(), 3.0, 0.3, tol=1e-10, **ACCURATE)
    assert _fixed_point_residual(g) <= 1e-9
    assert g.forward_speed == pytest.approx(3.0, abs=1e-12)
    np.testing.assert_allclose(ref.slip_apex_map(g.z, 0.3), g.z, rtol=0, atol=1e-8)
    # apex map: one trivial eigenvalue (energy), the other unstable
    assert len(g.nontrivial_eigenvalues) == 1 and abs(g.nontrivial_eigenvalues[0]) > 1


def test_slip_family_in_speed():
    g = sm.find_gait(sm.models.SLIP(), 3.0, 0.3, tol=1e-10, **ACCURATE)
    f = sm.continue_family(g, "speed", max_points=5, step=0.02)
    assert len(f) == 5 and np.all(f.residual <= 1e-9)
    assert np.all(np.diff(f.speed) > 0)
    for z, td in zip(f.z, f.touchdown):
        np.testing.assert_allclose(ref.slip_apex_map(z, td[0]), z, rtol=0, atol=1e-8)


def test_bounding_family_in_the_anterior_angle():
    g = sm.find_gait(sm.models.Bounding(), 1.2, (0.20, 0.26), tol=1e-10, **ACCURATE)
    f = sm.continue_family(g, "touchdown_anterior", max_points=5, step=0.005)
    assert len(f) == 5 and np.all(f.residual <= 1e-9)
    np.testing.assert_allclose(f.speed, 1.2, atol=1e-10)
    assert np.all(f.symmetry_residual <= 1e-8)


def test_passive_pronk_gait_and_family():
    m = sm.models.Pronking.passive()
    g = sm.find_gait(m, 0.85, (0.13, 0.13), tol=1e-10, **ACCURATE)
    assert _fixed_point_residual(g) <= 1e-9
    assert g.touchdown == (0.13, 0.13) and g.forward_speed == pytest.approx(0.85, abs=1e-10)
    # energy and the two commanded touchdown angles are trivial: three eigenvalues 1
    assert np.sum(np.abs(g.eigenvalues - 1.0) < 1e-6) == 3
    assert len(g.nontrivial_eigenvalues) == 3
    assert abs(g.energy - g.return_map.energy(g.return_map(g.z))) < 1e-9 * g.energy
    f = sm.continue_family(g, "speed", max_points=4, step=0.01)
    assert len(f) == 4 and np.all(f.residual <= 1e-9)
    np.testing.assert_allclose(f.touchdown, 0.13, atol=1e-12)


def test_pronk_with_leg_mass_has_no_passive_gait():
    # With leg mass the legs' kinetic energy is lost at every touchdown: the homotopy
    # from the passive seed (leg_mass = 0) cannot reach it, and the error says how far
    # it got.
    with pytest.raises(sm.ConvergenceError, match=r"stopped at s = "):
        sm.find_gait(sm.models.Pronking(), 0.8, (0.12, 0.12), max_points=30)


def test_minitaur_passive_gait_is_the_thesis_fixed_point():
    data = thesis_tables()["passive_fixed_point_4_1"]
    a = dict(zip(data["alpha_names"], data["alpha"]))
    m = sm.models.Minitaur()
    seed = m.traits.seeds[0]
    # a request away from the seed, reached by the homotopy, then back at the seed's
    g = sm.find_gait(m, 1.1, (1.84, 1.56), tol=1e-10, **ACCURATE)
    assert _fixed_point_residual(g) <= 1e-9 and g.forward_speed == pytest.approx(1.1, abs=1e-10)
    g41 = sm.find_gait(m, seed.speed, (a["theta_td_p"], a["theta_td_a"]), tol=1e-10, **ACCURATE)
    assert _fixed_point_residual(g41) <= 1e-9
    # (4.1) is rounded to 4 decimals; one stride from it moves ~1e-3 rad / 3e-2 rad/s
    # (test_minitaur.py), and so much may the refined state differ
    z41 = np.array(data["state"])
    assert np.all(np.abs(g41.z - z41)[:3] <= 1e-3) and np.all(np.abs(g41.z - z41)[3:] <= 3e-2)
    # one eigenvalue 1 (energy) and two 0 (invariant directions): the traits' trivial ones
    assert np.min(np.abs(g41.eigenvalues - 1)) < 1e-6 and np.sum(np.abs(g41.eigenvalues) < 1e-6) == 2
    assert len(g41.nontrivial_eigenvalues) == 3


def test_minitaur_family_in_the_posterior_angle():
    g = sm.find_gait(sm.models.Minitaur(), 1.1, (1.84, 1.56), tol=1e-10, **ACCURATE)
    f = sm.continue_family(g, "theta_td_p", max_points=4, step=0.005)
    assert len(f) == 4 and np.all(f.residual <= 1e-9)
    np.testing.assert_allclose(f.speed, 1.1, atol=1e-9)


# -- the homotopy crosses folds ------------------------------------------------------------

def test_find_gait_crosses_the_fold_without_a_guess():
    # The gamma_p slice of the 1.2 m/s seed ends above the seed (touchdown pitch 0-,
    # gamma_p = 0.2632) and folds below it (0.2506) onto the high-pitch branch of this
    # gait; natural continuation stalled at 0.121 of the way.
    m = sm.models.Bounding()
    g = sm.find_gait(m, 1.2, (0.20, 0.28626), tol=1e-10, **ACCURATE)
    assert _fixed_point_residual(g) <= 1e-9
    assert g.z[1] < -0.3  # the high-pitch branch
    np.testing.assert_allclose(ref.bounding_return_map(g.z, 0.20, 0.28626), g.z, rtol=0, atol=1e-8)
    # and the guess path gives the same gait
    g2 = sm.find_gait(m, 1.2, (0.20, 0.28626), guess=g, tol=1e-10, **ACCURATE)
    np.testing.assert_allclose(g2.z, g.z, atol=1e-9)


def test_find_gait_failure_says_how_far_it_got():
    with pytest.raises(sm.ConvergenceError, match=r"no gait found near the request.*stopped at s = .*pass guess="):
        sm.find_gait(sm.models.Bounding(), 1.2, (0.20, 0.9), max_points=20)


# -- traits are required ---------------------------------------------------------------------

def test_a_model_without_traits_is_a_type_error_naming_it(monkeypatch):
    monkeypatch.delitem(traits._REGISTRY, _core.Bounding)
    m = sm.models.Bounding()
    for call in (lambda: sm.find_gait(m, 1.2, (0.2, 0.26)), lambda: sm.ReturnMap(m),
                 lambda: m.traits):
        with pytest.raises(TypeError, match=r"Bounding .*has no traits"):
            call()


def test_register_checks_its_arguments():
    with pytest.raises(TypeError, match="cls"):
        traits.register(int, sm.models.Bounding().traits)
    with pytest.raises(TypeError, match="traits"):
        traits.register(_core.Bounding, {"default_section": "apex"})


@pytest.mark.parametrize("speed, touchdown, name", [
    (0.0, (0.2, 0.26), "forward_speed"), (-1.0, (0.2, 0.26), "forward_speed"),
    (float("nan"), (0.2, 0.26), "forward_speed"), (1.2, (0.2, 1.6), "touchdown"),
    (1.2, (0.2,), "touchdown"), (1.2, (-1.6, 0.2), "touchdown")])
def test_find_gait_bad_requests_name_the_argument(speed, touchdown, name):
    with pytest.raises(ValueError, match=f"^{name}"):
        sm.find_gait(sm.models.Bounding(), speed, touchdown)


def test_every_built_in_model_states_its_traits():
    for m in (sm.models.SLIP(), sm.models.Bounding(), sm.models.Pronking(), sm.models.Minitaur()):
        t = m.traits
        P = sm.ReturnMap(m, t.policy(t.seeds[0].gait_parameters))
        assert P.section_name == t.default_section
        assert set(t.free_coordinates) <= set(P.coordinates)
        for name in t.gait_parameters:
            assert name in P.coordinates or name in P.alpha_names


def test_guesses_on_every_model():
    # guess= bypasses the continuation: the core's damped Gauss-Newton where the speed is
    # a section coordinate (SLIP, Bounding, the pronk), the traits' equations where it is
    # not (the Minitaur's speed is the torso's xd of the lifted state)
    for m, v, td in ((sm.models.SLIP(), 3.0, 0.3), (sm.models.Bounding(), 1.2, (0.2, 0.26)),
                     (sm.models.Pronking.passive(), 0.8, (0.12, 0.12)),
                     (sm.models.Minitaur(), 1.1, (1.84, 1.56))):
        g = sm.find_gait(m, v, td, tol=1e-10, **ACCURATE)
        g2 = sm.find_gait(m, v, td, guess=g.z + 1e-4, tol=1e-10, **ACCURATE)
        assert _fixed_point_residual(g2) <= 1e-9 and g2.forward_speed == pytest.approx(v, abs=1e-9)
        np.testing.assert_allclose(g2.z, g.z, atol=1e-7)


def test_stability_of_a_gait_removes_the_traits_trivial_eigenvalues():
    g = sm.find_gait(sm.models.Bounding(), 1.2, (0.165, 0.26))
    s = sm.stability(g)
    assert len(s.eigenvalues) == 5 and len(s.nontrivial) == 3
    np.testing.assert_allclose(np.sort(np.abs(s.nontrivial)), np.sort(np.abs(g.nontrivial_eigenvalues)))
    assert s.nontrivial_spectral_radius == pytest.approx(2.955, abs=1e-3)  # README: unstable (2.95)
    assert len(sm.stability(g.jacobian).nontrivial) == 5  # a bare matrix: nothing removed
