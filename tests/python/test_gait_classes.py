"""Gait classes and the requests around the documented ones: find_gait never gives up
where the search of find_gaits finds a gait, says when several gaits answer a request,
and neither it, find_gaits nor the continuation mix gait classes.

Every gait asserted here is checked as a fixed point by a second integrator (CVODES at
rtol = atol = 1e-12; the gaits are solved to 1e-8 at the default 1e-10, so 1e-7 is a
wide margin) and, where the model is the bounding model, its phase sequence by the
independent scipy implementation (tests/reference, DOP853 at 1e-12), whose contact labels
are A (anterior stance), P (posterior), AP (double stance) and F (flight).
"""
import warnings

import numpy as np
import pytest

import stridemap as sm
from stridemap.gaits.gait_class import accepted_classes, format_class, gait_class
from stridemap.maps.traits import ModelTraits
from tests.reference import scipy_models as ref

BOUND = ("flight", "stance_anterior", "flight", "stance_posterior")   # seed 003's bound, sorted rotation
LABEL = {"A": "stance_anterior", "P": "stance_posterior", "AP": "double_stance", "F": "flight"}


def _fixed_point_elsewhere(g):
    """max |P(z) - z| of the gait on CVODES at 1e-12."""
    P = sm.ReturnMap(g.model, g.return_map.policy, g.return_map.section_name, integrator="cvodes",
                     rtol=1e-12, atol=1e-12)
    return float(np.max(np.abs(P(g.z) - g.z)))


def _scipy_class(g, stiffness):
    """The class of the scipy stride from the gait's anterior-touchdown state."""
    _, info = ref.bounding_return_map(g.z, *g.touchdown, params=ref.BoundingParams(k=stiffness), return_info=True)
    return gait_class([LABEL[p] for p in info["phases"]] + [LABEL["A"]])


# -- the class of a phase sequence --------------------------------------------------------

def test_a_class_is_the_phase_cycle_whatever_its_start():
    seq = ["stance_anterior", "flight", "stance_posterior", "flight"]
    assert gait_class(seq) == BOUND
    # every rotation, the closing repeat of the start phase, and repeats (no-op events)
    for k in range(4):
        assert gait_class(seq[k:] + seq[:k]) == BOUND
    assert gait_class(["flight", "stance_anterior", "flight", "stance_posterior", "flight"]) == BOUND
    assert gait_class(["flight", "flight", "stance_anterior", "flight", "stance_posterior"]) == BOUND
    assert gait_class(["stance_anterior", "double_stance", "stance_posterior", "flight"]) != BOUND
    assert format_class(BOUND) == "flight > stance_anterior > flight > stance_posterior"
    with pytest.raises(TypeError, match="phases"):
        gait_class("flight")
    with pytest.raises(ValueError, match="phases"):
        gait_class([])


def test_every_model_names_its_nominal_class_and_phases_is_checked():
    m = sm.models.Bounding()
    assert accepted_classes(m) == {BOUND}
    assert accepted_classes(m, None) is None
    assert accepted_classes(m, ["stance_anterior", "double_stance", "stance_posterior", "flight"]) == {
        ("double_stance", "stance_posterior", "flight", "stance_anterior")}
    assert len(accepted_classes(sm.models.Pronking.passive())) == 4   # the legs in either order
    assert accepted_classes(sm.models.SLIP()) == {("flight", "stance")}
    with pytest.raises(ValueError, match="phases"):
        accepted_classes(m, ["flight", "no_such_phase"])
    with pytest.raises(ValueError, match="phases"):
        accepted_classes(m, "bound")
    with pytest.raises(TypeError, match="phases"):
        accepted_classes(m, 3)
    with pytest.raises(TypeError, match="nominal_phases"):
        ModelTraits(default_section="apex", forward_speed="xd", gait_parameters=("a",), policy=lambda td: None,
                    nominal_phases="flight")


def test_the_same_gait_on_two_sections_has_one_class():
    m = sm.models.Bounding()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", sm.MultipleGaitsWarning)
        a = sm.find_gait(m, 1.2, (0.20, 0.26))
        b = sm.find_gait(m, 1.2, (0.20, 0.26), section="apex")
    assert a.phases[0] == "stance_anterior" and b.phases[0] == "flight"
    assert a.gait_class == b.gait_class == BOUND


# -- find_gaits: classes apart --------------------------------------------------------------

@pytest.fixture(scope="module")
def k6600():
    return sm.find_gaits(sm.models.Bounding(stiffness=6600.0), 1.1, (0.20, 0.26), rtol=1e-10, atol=1e-10,
                         tol=1e-8, phases=None)


def test_find_gaits_keeps_the_bound_apart_from_an_orbit_with_two_anterior_stances(k6600):
    # At 6600 N/m, 1.1 m/s, (0.20, 0.26): the bound (theta_td = -0.2880 rad, radius 2.31)
    # and an orbit whose anterior leg has two stances in one stride, with a double stance
    # (theta_td = -0.4471, radius 2.70). Both are fixed points on CVODES; the scipy stride
    # visits the same phases.
    by_class = {g.gait_class: g for g in k6600}
    assert set(by_class) == {BOUND, ("double_stance", "stance_anterior", "flight", "stance_anterior", "flight",
                                     "stance_posterior")}
    bound, other = by_class[BOUND], next(g for c, g in by_class.items() if c != BOUND)
    assert bound.z[1] == pytest.approx(-0.2880, abs=1e-4) and bound.nontrivial_spectral_radius == pytest.approx(
        2.309, abs=1e-3)
    assert other.z[1] == pytest.approx(-0.4471, abs=1e-4)
    for g in (bound, other):
        assert _fixed_point_elsewhere(g) < 1e-7
        assert _scipy_class(g, 6600.0) == g.gait_class
    # the default (the nominal bound) keeps the other orbit apart, deflated all the same
    nominal = sm.find_gaits(sm.models.Bounding(stiffness=6600.0), 1.1, (0.20, 0.26), rtol=1e-10, atol=1e-10,
                            tol=1e-8)
    assert [g.gait_class for g in nominal] == [BOUND]
    assert [g.gait_class for g in nominal.other_classes] == [other.gait_class]
    assert "not of the accepted classes: 1 of double_stance" in repr(nominal)
    # and a class given by name selects the other orbit
    only = sm.find_gaits(sm.models.Bounding(stiffness=6600.0), 1.1, (0.20, 0.26), rtol=1e-10, atol=1e-10,
                         tol=1e-8, phases=list(other.gait_class))
    assert [g.gait_class for g in only] == [other.gait_class]


def test_find_gait_from_a_guess_refuses_another_class_by_name(k6600):
    other = next(g for g in k6600 if g.gait_class != BOUND)
    m = sm.models.Bounding(stiffness=6600.0)
    with pytest.raises(sm.ConvergenceError, match="class double_stance > stance_anterior"):
        sm.find_gait(m, 1.1, (0.20, 0.26), guess=other.z)
    g = sm.find_gait(m, 1.1, (0.20, 0.26), guess=other.z, phases=None)
    assert g.gait_class == other.gait_class and g.found_by == "guess" and g.alternatives is None


# -- find_gait: no gait missed, none hidden ---------------------------------------------------

def test_find_gait_does_not_give_up_where_the_search_finds_the_gait():
    # 7500 N/m, 1.2 m/s, (0.20, 0.26): the continuation from the seeds fails; the gait
    # exists (theta_td = -0.2836 rad, radius 1.92), and find_gait now returns it.
    m = sm.models.Bounding(stiffness=7500.0)
    with pytest.raises(sm.NoGaitError, match="search=False"):
        sm.find_gait(m, 1.2, (0.20, 0.26), search=False)
    g = sm.find_gait(m, 1.2, (0.20, 0.26))
    assert g.found_by == "search" and g.alternatives == 0 and g.gait_class == BOUND
    assert g.z[1] == pytest.approx(-0.2836, abs=1e-4)
    assert g.nontrivial_spectral_radius == pytest.approx(1.920, abs=1e-3)
    assert _fixed_point_elsewhere(g) < 1e-7
    assert _scipy_class(g, 7500.0) == BOUND


def test_find_gait_says_when_several_gaits_answer_the_request():
    # The seed's own request (7040 N/m, 1.2 m/s, (0.20, 0.26)) has two bounds: theta_td
    # -0.0232 (the continuation's, radius 2.05) and -0.2470 (radius 2.22).
    m = sm.models.Bounding()
    with pytest.warns(sm.MultipleGaitsWarning, match="2 gaits answer .*sm.find_gaits lists them all"):
        g = sm.find_gait(m, 1.2, (0.20, 0.26))
    assert g.found_by == "continuation" and g.alternatives == 1
    assert g.z[1] == pytest.approx(-0.0232, abs=1e-4)
    assert "1 other gaits at this request" in repr(g)
    found = sm.find_gaits(m, 1.2, (0.20, 0.26))
    assert sorted(round(float(h.z[1]), 4) for h in found) == [-0.247, -0.0232]
    for h in found:
        assert _fixed_point_elsewhere(h) < 1e-7
    # search=False: the continuation alone, nothing counted, no warning
    with warnings.catch_warnings():
        warnings.simplefilter("error", sm.MultipleGaitsWarning)
        q = sm.find_gait(m, 1.2, (0.20, 0.26), search=False)
    assert q.alternatives is None and np.allclose(q.z, g.z, atol=1e-9)


def test_where_only_another_class_exists_find_gait_says_so():
    # 7500 N/m, 1.1 m/s, (0.20, 0.26): the continuation reaches a bound with a double
    # stance (no flight between the stances) and no bound of seed 003 is found: the error
    # names the class found; phases=None accepts it.
    m = sm.models.Bounding(stiffness=7500.0)
    with pytest.raises(sm.NoGaitError, match="double_stance > stance_posterior > flight > stance_anterior") as e:
        sm.find_gait(m, 1.1, (0.20, 0.26))
    assert e.value.search is not None and e.value.search.other_classes and not e.value.search.gaits
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", sm.MultipleGaitsWarning)
        g = sm.find_gait(m, 1.1, (0.20, 0.26), phases=None)
    assert "double_stance" in g.gait_class and _fixed_point_elsewhere(g) < 1e-7
    assert _scipy_class(g, 7500.0) == g.gait_class


def test_a_family_records_where_its_gait_class_changes():
    # The 0.9 m/s seed of the bounding traits is a bound with a double stance; continued in
    # speed up to the 1.0 m/s seed's class (the bound of seed 003), the family changes class
    # where the double stance closes and a flight opens between the stances.
    m = sm.models.Bounding()
    g = sm.find_gait(m, 0.9, (0.20, 0.17430135864948643), phases=None, search=False)
    assert "double_stance" in g.gait_class
    fam = sm.continue_family(g, "speed", span=(0.85, 1.05), max_points=60, rtol=1e-10, atol=1e-10, tol=1e-8)
    assert fam.class_changes, fam
    change = fam.class_changes[0]
    assert "double_stance" in change["before"] and change["after"] == BOUND
    assert fam.gait_classes[change["index"] + 1] == BOUND
