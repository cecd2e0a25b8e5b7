"""sweep.gaits around the documented atlas: gait classes kept apart, every branch with
branches="all", and a status that tells "no gait here (a global search made)" from
"the continuation lost the branch".

The requests are those of the bounding model (seed 003, Table I) at gamma_a = 0.20 where
find_gaits finds two gaits, one, a gait of another class only, or none. Each gait the
sweep returns is checked as a fixed point on CVODES at 1e-12 (solved to 1e-8 at the
default 1e-10: 1e-7 is a wide margin) and against find_gaits at the same point (the same
gaits, 1e-6 in z: both are solved to 1e-8 and the fixed point is isolated at fixed speed).
"""
import warnings

import numpy as np
import pytest

import stridemap as sm

pytestmark = pytest.mark.filterwarnings("ignore::stridemap.MultipleGaitsWarning")

GRID = {"stiffness": [7040.0, 7500.0], "forward_speed": [1.1, 1.2], "touchdown_anterior": [0.20],
        "touchdown_posterior": [0.26]}


def _cvodes_residual(model, z, td):
    P = sm.ReturnMap(model, sm.policies.FixedTouchdown(anterior=td[0], posterior=td[1]), integrator="cvodes",
                     rtol=1e-12, atol=1e-12)
    return float(np.max(np.abs(P(z) - z)))


@pytest.fixture(scope="module")
def one():
    return sm.sweep.gaits(sm.models.Bounding, GRID, progress=False, threads=1)


@pytest.fixture(scope="module")
def every():
    return sm.sweep.gaits(sm.models.Bounding, GRID, progress=False, threads=1, phases=None)


@pytest.fixture(scope="module")
def branches():
    return sm.sweep.gaits(sm.models.Bounding, GRID, progress=False, threads=1, branches="all", chunks=2)


def test_a_gait_of_another_class_is_not_mixed_into_the_atlas(one, every):
    # (7500 N/m, 1.1 m/s): the only gait is a bound with a double stance. By default the
    # point says so (status 7, other_class); with phases=None the gait is there, labelled.
    st = one.status.sel(touchdown_anterior=0.20, touchdown_posterior=0.26)
    assert int(st.sel(stiffness=7500.0, forward_speed=1.1)) == 7
    assert sm.sweep.STATUS[7] == "other_class"
    cls = every.gait_class.sel(stiffness=7500.0, forward_speed=1.1, touchdown_anterior=0.20,
                               touchdown_posterior=0.26).item()
    assert "double_stance" in cls
    # every point that is a bound has the bound's label in both runs
    bound = "flight > stance_anterior > flight > stance_posterior"
    ok = one.status.values == 0
    assert np.all(one.gait_class.values[ok] == bound) and ok.sum() == 3


def test_a_point_the_continuation_cannot_reach_is_found_by_the_search(one):
    # (7500 N/m, 1.2 m/s): no continuation from the seeds reaches it, the search does
    # (theta_td = -0.2836 rad), as find_gaits.
    p = dict(stiffness=7500.0, forward_speed=1.2, touchdown_anterior=0.20, touchdown_posterior=0.26)
    assert int(one.status.sel(**p)) == 0
    z = one.z.sel(**p).values
    assert z[1] == pytest.approx(-0.2836, abs=1e-4)
    assert _cvodes_residual(sm.models.Bounding(stiffness=7500.0), z, (0.20, 0.26)) < 1e-7


def test_branches_all_keeps_every_gait_of_the_request(branches):
    # (7040 N/m, 1.2 m/s) has two bounds (theta_td -0.0232 and -0.2470): both are there,
    # each in its slot of the branch dimension, equal to find_gaits' gaits.
    assert branches.sizes["branch"] == 4
    p = dict(stiffness=7040.0, forward_speed=1.2, touchdown_anterior=0.20, touchdown_posterior=0.26)
    bs = branches.branch_status.sel(**p).values
    z = branches.z.sel(**p).values[bs == 0]
    assert len(z) == 2
    found = sm.find_gaits(sm.models.Bounding(), 1.2, (0.20, 0.26), rtol=1e-10, atol=1e-10, tol=1e-8)
    assert len(found) == 2
    for g in found:
        assert min(np.linalg.norm(g.z - zz) for zz in z) < 1e-6
    for zz in z:
        assert _cvodes_residual(sm.models.Bounding(), zz, (0.20, 0.26)) < 1e-7
    # the chunk's first point (1.1 m/s) has one bound (theta_td = -0.337), whose warm start
    # at 1.2 m/s does not converge: that slot says branch_lost, the two gaits of 1.2 m/s
    # take new slots, the last slot is not used
    assert sorted(bs) == [0, 0, 5, 8] and sm.sweep.STATUS[8] == "no_branch"
    # the point that has only another class: no branch, status 7 with the search in the message
    q = dict(p, stiffness=7500.0, forward_speed=1.1)
    assert int(branches.status.sel(**q)) == 7 and "attempts from" in branches.message.sel(**q).item()


def test_a_lost_branch_is_told_from_a_point_without_gaits():
    # Along gamma_p at 1.2 m/s (7040 N/m) the two bounds of gamma_p = 0.26 meet at a fold
    # near 0.2506 rad and vanish: at 0.25 both branches are lost (branch_status 5) and the
    # global search made there finds no gait (status 6, no_gait, with its attempts).
    grid = {"forward_speed": [1.2], "touchdown_anterior": [0.20], "touchdown_posterior": [0.26, 0.25]}
    ds = sm.sweep.gaits(sm.models.Bounding, grid, progress=False, threads=1, branches="all", chunks=2)
    first = ds.isel(touchdown_posterior=0).squeeze()
    last = ds.isel(touchdown_posterior=1).squeeze()
    assert int(first.status) == 0 and int((first.branch_status == 0).sum()) == 2
    assert int(last.status) == 6 and sm.sweep.STATUS[6] == "no_gait"
    assert list(last.branch_status.values[:2]) == [5, 5] and sm.sweep.STATUS[5] == "branch_lost"
    assert "attempts from" in last.message.item() and "branch 0" in last.message.item()
    # find_gait agrees: no bound at gamma_p = 0.25
    with pytest.raises(sm.NoGaitError):
        sm.find_gait(sm.models.Bounding(), 1.2, (0.20, 0.25))


@pytest.mark.parametrize("kw, name", [(dict(branches="some"), "branches"), (dict(max_branches=0), "max_branches"),
                                      (dict(phases=["flight", "nope"]), "phases"),
                                      (dict(search_every=-1), "search_every")])
def test_bad_branch_options_are_refused_by_name(kw, name):
    with pytest.raises(ValueError, match=name):
        sm.sweep.gaits(sm.models.Bounding, {"forward_speed": [1.2], "touchdown_anterior": [0.2],
                                            "touchdown_posterior": [0.26]}, progress=False, **kw)


def test_the_atlas_of_the_issue_grid_counts_its_gaits_and_keeps_both_branches():
    # docs/gait_search.md: stiffness {6600, 7040, 7500} x speed {1.1, 1.15, 1.2, 1.25} x
    # gamma_a 0.20 x gamma_p {0.25, 0.26}: 19 points with a bound of seed 003, one with only
    # a bound with a double stance (7500 N/m, 1.1 m/s, 0.26), four with none; seven points
    # have two bounds, and branches="all" keeps both (each a fixed point on CVODES).
    grid = {"stiffness": [6600.0, 7040.0, 7500.0], "forward_speed": [1.1, 1.15, 1.2, 1.25],
            "touchdown_anterior": [0.20], "touchdown_posterior": [0.25, 0.26]}
    ds = sm.sweep.gaits(sm.models.Bounding, grid, progress=False, branches="all")
    st = ds.status.values.ravel()
    assert (st == 0).sum() == 19 and (st == 6).sum() == 4 and (st == 7).sum() == 1
    assert int(ds.status.sel(stiffness=7500.0, forward_speed=1.1, touchdown_anterior=0.20,
                             touchdown_posterior=0.26)) == 7
    n = (ds.branch_status == 0).sum("branch").values.ravel()
    assert (n == 2).sum() == 7 and n.max() == 2
    for idx in zip(*np.nonzero((ds.branch_status == 0).values)):
        p = {d: float(ds[d].values[i]) for d, i in zip(ds.branch_status.dims[:-1], idx[:-1])}
        z = ds.z.values[idx]
        model = sm.models.Bounding(stiffness=p["stiffness"])
        assert _cvodes_residual(model, z, (p["touchdown_anterior"], p["touchdown_posterior"])) < 1e-7


def test_branches_round_trip_through_a_store(tmp_path):
    # the branch dimension, the classes and the per-slot statuses (kept at a point that has
    # no gait) read back from the store as the run returned them, and a rerun computes nothing
    grid = {"forward_speed": [1.2], "touchdown_anterior": [0.20], "touchdown_posterior": [0.26, 0.25]}
    store = str(tmp_path / "branches.zarr")
    ds = sm.sweep.gaits(sm.models.Bounding, grid, progress=False, threads=1, branches="all", chunks=2, store=store)
    back = sm.sweep.open_store(store)
    for name in ("z", "branch_status", "gait_class", "status", "spectral_radius"):
        np.testing.assert_array_equal(back[name].values, ds[name].values)
    assert list(ds.branch_status.isel(touchdown_posterior=1).values.ravel()[:2]) == [5, 5]
    again = sm.sweep.gaits(sm.models.Bounding, grid, progress=False, threads=1, branches="all", chunks=2,
                           store=store)
    np.testing.assert_array_equal(again.z.values, ds.z.values)
