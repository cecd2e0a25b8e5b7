"""The tuned leg-positioning pitch controller of the pronk (seed 000): its claims checked by
simulation of the speed staircase, the exact parameter Jacobian of its new gains, and a quick
re-run of the tuner (docs/pronking.md, "Tuned leg-positioning pitch control"); the robust
tuning's held-out set, dense pitch and trade-off (docs/tuning.md, demonstration 2).

Cost (measured at load 2.6 on 2 cores): about 15 s with STRIDEMAP_QUICK=1; the tests marked
long (the held-out sweeps of TUNED_X, the dense pitch, the per-case table, the trade-off:
3-26 s each, 55 s in all) run without it."""
import math
import os

import numpy as np
import pytest

import stridemap as sm
from stridemap.studies.pronking import scenarios as ps
from stridemap.studies.pronking import tuning as pt

from fd import five_point_jacobian

SEED_GAINS = (1.0, 0.0, 0.0)


@pytest.fixture(scope="module")
def tuned_runs():
    return {name: r for (name, _), r in pt.StaircasePitch().run(pt.TUNED_X).items()}


def test_the_defaults_are_the_seed_controller():
    m = sm.models.Pronking()
    x = np.array([0.2, 0.245, 0.02, 0.75, 0.65, 0.3, 0.0, 0.003])
    p = np.array(m.initial_p())
    seed = sm.policies.PronkPitchControl(0.8, 0.29).build(m)
    same = sm.policies.PronkPitchControl(0.8, 0.29, seed_law_gain=1.0, pitch_gain=0.0,
                                         pitch_rate_gain=0.0).build(m)
    fb = sm.policies.PronkPitchControl(0.8, 0.29, **pt.TUNED_GAINS).build(m)
    assert seed.touchdown_command(x, p) == same.touchdown_command(x, p)
    gb, gf = fb.touchdown_command(x, p)
    assert abs(gb - gf) <= math.radians(10) + 1e-12
    assert (gb - gf) != pytest.approx(seed.touchdown_command(x, p)[0] - seed.touchdown_command(x, p)[1])


def test_tuned_controller_meets_the_seed_bounds_over_the_staircase(tuned_runs):
    # The claim, by simulation: the seed's staircase at k = 14 and 7 kN/m and at 7 kN/m with
    # the 10 % model error runs to its end with |apex pitch| <= 2 deg (measured 1.02, 1.43,
    # 1.74 deg) and |gamma_dif| <= 10 deg (measured at most 6.3 deg). The quick staircase
    # (steps twice as often, not the seed's) stays within 2.05 deg (measured 1.02, 1.64 and
    # 2.004 deg with the model error: the one run above 2 deg).
    assert len(tuned_runs) == 6
    for name, r in tuned_runs.items():
        s = r.summary()
        assert not r.fell, (name, r.failure)
        assert r.strides == len(pt.tuning_scenarios()[name][1]), name
        bound = 2.05 if name.endswith("_fast_steps") else 2.0
        assert s["max_abs_apex_pitch_deg"] <= bound, (name, s)
        assert s["max_abs_gamma_dif_deg"] <= 10.0 + 1e-9, (name, s)
        # The command is tracked: the reached speeds span the staircase (within 0.25 m/s;
        # measured 0.24-1.40 m/s).
        lo, hi = s["speed_range_m_s"]
        assert lo > 0.35 - 0.25 and 1.3 - 1e-3 < hi < 1.3 + 0.25, (name, s)


@pytest.mark.parametrize("options", [dict(), dict(confirm_failures="none"),
                                     dict(integrator="cvodes", rtol=1e-12, atol=1e-12),
                                     dict(integrator="arkode", rtol=1e-12, atol=1e-12),
                                     dict(rtol=1e-11, atol=1e-11), dict(rtol=1e-13, atol=1e-13)],
                         ids=["default", "unconfirmed", "cvodes-1e-12", "arkode-1e-12", "dop853-1e-11",
                              "dop853-1e-13"])
def test_a_start_tilted_by_minus_0_7_deg_runs_the_staircase_on_every_backend(options):
    # k = 7 kN/m, the tuned law, the seed's staircase, outer speed loop gain 0.3, start pitch
    # -0.7 deg. The native backend at its default tolerance used to report a fall at stride 6
    # ("the apex came before the legs had been positioned"): it lifted the back toe's
    # touchdown mask at the end of a step that also held the front leg's end of positioning,
    # and a touchdown was invented there. Every backend and tolerance now runs the 64 strides,
    # without the confirmation of failures too, to the same peak: 1.4027 deg (the 1e-12
    # backends agree to 1e-7 deg; 1e-5 deg covers the default tolerance's ~1e-9 rad/stride).
    m = sm.models.Pronking(stiffness=7000.0)
    speeds = ps.speed_profile(0.35, 1.3, hold=12, ramp_strides=40, steps=5)
    z0 = pt.start_state(m, speeds[0], math.radians(-0.7))
    r = ps.run_scenario(m, speeds, z0, speed_integral_gain=0.3, map_options=options, **pt.TUNED_GAINS)
    assert not r.fell, r.failure
    assert r.strides == 64
    assert r.summary()["max_abs_apex_pitch_deg"] == pytest.approx(1.4027416, abs=1e-5)


def test_the_model_error_run_is_not_chaotic_under_the_tuned_controller():
    # The seed controller's 10 % model-error loop is chaotic (runs 1e-9 apart diverge, a
    # quarter fall). Under the tuned gains, 12 initial pitches perturbed by 1e-9 all stay
    # up, and their peak pitches agree to 0.01 deg (measured: 60 runs, spread < 1e-3 deg).
    name = "k7_full_range_10pct_model_error"
    model, speeds, kw = pt.tuning_scenarios("seed")[name]
    rng = np.random.default_rng(1)
    peaks = []
    for _ in range(12):
        z0 = pt.start_state(model, speeds[0], 1e-9 * rng.standard_normal())
        r = ps.run_scenario(model, speeds, z0, speed_integral_gain=0.3, **kw, **pt.TUNED_GAINS)
        assert not r.fell, r.failure
        peaks.append(r.summary()["max_abs_apex_pitch_deg"])
    assert max(peaks) <= 2.0 and max(peaks) - min(peaks) < 0.01, peaks


def test_the_seed_gains_are_infeasible_points_not_a_crash():
    # At the seed's gains every staircase falls (the k = 14 kN/m one survives but pitches
    # 10.4 deg in the seed's staircase; k = 7 kN/m falls at 1.3 m/s): the objective returns
    # the finite fall penalty, so NLopt can go on.
    v = pt.StaircasePitch()(SEED_GAINS)
    assert math.isfinite(v) and v > 90.0


def test_parameter_jacobian_of_the_new_gains_matches_central_differences():
    m = sm.models.Pronking()
    P = sm.ReturnMap(m, sm.policies.PronkPitchControl(0.8, 0.29, **pt.TUNED_GAINS), rtol=1e-12, atol=1e-12)
    z = np.array([0.2864, -0.0012, 0.7003, 0.0325, 0.1492, 0.1956])
    idx = [len(P.alpha_names) - 1 - P.alpha_names[::-1].index(n) for n in pt.GAINS]
    _, _, dPda = P.parameter_jacobian(z)
    a0 = np.array(P.alpha)

    def f(x):
        a = a0.copy()
        a[idx] = x
        return P(z, a)

    # Five-point stencil, h = 1e-4: truncation O(h^4) and integration noise ~1e-12 / h, far
    # below the budget (measured worst difference 9e-10; the largest entry, d gamma_b_td /
    # d seed_law_gain, is 0.027: the gains act on the touchdown angles the apex carries).
    fd = five_point_jacobian(f, a0[idx], 1e-4)
    assert np.all(np.abs(dPda[:, idx] - fd) <= 1e-6 + 1e-5 * np.abs(fd)), (dPda[:, idx], fd)
    assert np.abs(dPda[:, idx]).max() > 1e-2       # the gains do act on the apex map


def test_steady_gaits_of_the_tuned_controller_are_stable():
    # Eigenvalues, besides the simulation: the exact DP at the steady pronk for a constant
    # command (the policy alone, no outer speed loop), where iterating the map from the
    # cold start settles: k = 14 kN/m at 0.35, 0.8 and 1.3 m/s (measured radii 0.51, 0.64,
    # 0.75), k = 7 kN/m at 0.6 and 0.8 m/s (0.71, 0.65).
    for k, v in ((14000.0, 0.35), (14000.0, 0.8), (14000.0, 1.3), (7000.0, 0.6), (7000.0, 0.8)):
        m = sm.models.Pronking(stiffness=k)
        rho, z = pt.steady_spectral_radius(m, v, pt.TUNED_X, strides=300)
        P = sm.ReturnMap(m, sm.policies.PronkPitchControl(v, 0.29, **pt.TUNED_GAINS))
        assert np.max(np.abs(P(z) - z)) < 1e-6, (k, v)
        assert rho < 0.8, (k, v, rho)


def test_a_quick_rerun_of_the_tuner_reaches_the_bound():
    # Stage 1 of tune_pitch_feedback with a grid of 8 points and 40 BOBYQA evaluations
    # (the stored gains came from 48 points, BOBYQA to convergence and a robust second
    # stage) finds gains that meet 2 deg on the seed's three staircases without a fall --
    # in most runs, not in every one. The stage-1 objective (the peak apex pitch of one
    # staircase run) is rough at the scale of rounding: from (0.5, 0.1, 0.03) to
    # (0.5, 0.2, 0.03) to (0.5, 0.3, 0.03) it goes 3.04, 2.16, 5.69 deg, and BOBYQA's path
    # from one start depends on the last bits of the strides (the start itself ended at
    # 1.398 deg with one build of the integrator and at 2.116 deg with the next, whose
    # event states differ by 1e-15). So the claim is tested on five runs: the grid's best
    # point and four starts within 1e-9 of it. Measured: 2.116, 1.660, 1.435, 1.489,
    # 1.439 deg (median 1.489; 11 of 12 such runs <= 2 deg, the worst 2.116).
    rs, x0, v0, n = pt.tune_pitch_feedback(max_evaluations=40, grid=((0.5, 1.0), (0.0, 0.5), (0.0, 0.03)),
                                           robust=False)
    (r,) = rs
    assert n == 8 and r.evaluations <= 40 and r.code in (1, 3, 4, 5)
    nominal = pt.StaircasePitch(pt.tuning_scenarios("seed"))
    funs = [r.fun]
    for k in range(1, 5):
        start = np.asarray(x0, float) + 1e-9 * np.random.default_rng(k).normal(size=3)
        rk = sm.tune(nominal, start, pt.BOUNDS, max_evaluations=40, initial_step=[0.1, 0.2, 0.01])
        assert rk.evaluations <= 40 and rk.code in (1, 3, 4, 5)
        funs.append(rk.fun)
    assert max(funs) <= v0, (funs, v0)           # every run improves on the grid's best point
    assert np.median(funs) <= 2.0, funs          # and the typical run meets the bound


@pytest.mark.parametrize("name", pt.GAINS)
def test_a_non_finite_gain_is_named(name):
    with pytest.raises(ValueError, match=name):
        sm.policies.PronkPitchControl(**{name: float("nan")})


# --- the numbers of the tables of docs/tuning.md (demonstration 2) and docs/pronking.md ------------
# Deterministic runs (the default map, rtol 1e-10, reproduces them to ~1e-9 deg); a number
# printed to d decimals is asserted to half a unit of its last decimal.

SEED_STAIRCASE = ps.speed_profile(0.35, 1.3, hold=12, ramp_strides=40, steps=5)


@pytest.mark.parametrize("name, fell_at, pitch, gdif", [
    ("k14_full_range", None, 10.38, 10.0), ("k7_full_range", 54, 3.39, 10.0),
    ("k7_full_range_10pct_model_error", 5, 3.76, 10.0)])
def test_the_seed_law_row_of_the_table(name, fell_at, pitch, gdif):
    # docs/tuning.md: the seed's law (18) on the seed's staircase: max |apex pitch| 10.38 deg
    # (no fall), 3.39 deg (falls at stride 54), 3.76 deg (falls at stride 5); |gamma_dif| at
    # its 10 deg limit. Converged in the tolerance: dop853 at 1e-10, 1e-12 and 1e-13 give
    # 10.3803, 10.3803, 10.3803 and 3.3918, 3.3917, 3.3917; the other backends at 1e-12 differ
    # by the run's sensitivity (CVODES 10.3804, 3.3874; ARKODE 10.3714, 3.3744; docs/pronking.md).
    model, speeds, kw = pt.tuning_scenarios("seed")[name]
    r = ps.run_scenario(model, speeds, pt.start_state(model, speeds[0]), speed_integral_gain=0.3, **kw)
    s = r.summary()
    assert r.fell == (fell_at is not None) and (fell_at is None or r.strides == fell_at), (r.strides, r.failure)
    assert s["max_abs_apex_pitch_deg"] == pytest.approx(pitch, abs=5e-3)
    assert s["max_abs_gamma_dif_deg"] == pytest.approx(gdif, abs=1e-9)


def test_the_tuned_law_row_of_the_table(tuned_runs):
    # docs/tuning.md and docs/pronking.md: TUNED_X on the seed's staircase: max |apex pitch|
    # 1.02, 1.43, 1.74 deg and max |gamma_dif| 5.61, 4.03, 6.25 deg (docs/pronking.md: 5.6,
    # 4.0, 6.3); speeds reached 0.31-1.35, 0.24-1.35, 0.25-1.38 m/s; worst steady speed
    # errors 0.035, 0.050, 0.045 m/s; on the quick staircase 1.02, 1.64, 2.004 deg.
    table = {"k14_full_range": (1.02, 5.61, (0.31, 1.35), 0.035), "k7_full_range": (1.43, 4.03, (0.24, 1.35), 0.050),
             "k7_full_range_10pct_model_error": (1.74, 6.25, (0.25, 1.38), 0.045)}
    for name, (pitch, gdif, (lo, hi), err) in table.items():
        s = tuned_runs[name].summary()
        assert s["max_abs_apex_pitch_deg"] == pytest.approx(pitch, abs=5e-3), name
        assert s["max_abs_gamma_dif_deg"] == pytest.approx(gdif, abs=5e-3), name
        assert s["speed_range_m_s"] == pytest.approx([lo, hi], abs=5e-3), name
        assert s["max_steady_speed_error_m_s"] == pytest.approx(err, abs=5e-4), name
    quick = {"k14_full_range_fast_steps": 1.02, "k7_full_range_fast_steps": 1.64,
             "k7_full_range_10pct_model_error_fast_steps": 2.004}
    for name, pitch in quick.items():
        digits = len(str(pitch).split(".")[1])
        assert tuned_runs[name].summary()["max_abs_apex_pitch_deg"] == pytest.approx(pitch, abs=0.5 * 10.0 ** -digits)
    # the gains as printed: (0.4995, 0.2019, 0.0199 s)
    np.testing.assert_allclose(pt.TUNED_X, [0.4995, 0.2019, 0.0199], atol=5e-5)


def test_the_worst_peak_from_tilted_starts():
    # docs/tuning.md: from initial pitches of -0.5, 0 and +0.5 deg on both staircases nothing
    # falls, and the worst peak is 2.26 deg (2.2595 printed in TUNED_X's comment).
    wide = pt.StaircasePitch(initial_pitch_deg=(-0.5, 0.0, 0.5))
    assert wide(pt.TUNED_X) == pytest.approx(2.2595, abs=5e-5)
    assert not any(s["fell"] for s in wide.last.values())


# --- robust tuning: starts x stiffness errors, the held-out set (docs/tuning.md, demonstration 2) ---

QUICK = os.environ.get("STRIDEMAP_QUICK") == "1"
long = pytest.mark.skipif(QUICK, reason="long (20-60 s): runs without STRIDEMAP_QUICK=1")


def held_out_report(x, names, dense_dt=None):
    return pt.robust_objective(names=names, dense_dt=dense_dt).report(x, "held_out")


def test_the_held_out_set_is_the_claims_grid_and_apart_from_the_training_set():
    obj = pt.robust_objective(names=pt.ROBUST_NAMES)
    assert len(obj.held_out) == 3 * 21 * 3 and len(obj.training) == 3 * 22 * 3
    pitches = sorted({s[1] for s in obj.held_out})
    np.testing.assert_allclose(pitches, np.arange(-10, 11) / 10, atol=1e-12)       # every 0.1 deg in [-1, 1]
    assert {s[2] for s in obj.held_out} == {0.9, 1.0, 1.1} and {s[0] for s in obj.held_out} == set(pt.CASES)
    assert not set(obj.training) & set(obj.held_out)
    # the plant's stiffness is scaled, the controller keeps its belief
    r = pt.run_robust_scenario(pt.ROBUST_X, ("k7", 0.0, 0.9), names=pt.ROBUST_NAMES, speeds=SEED_STAIRCASE[:3])
    assert r.strides == 3


def test_the_robust_gains_meet_the_goal_on_the_held_out_set():
    # The goal: every held-out case (initial pitch every 0.1 deg in [-1, 1] deg x plant
    # stiffness x 0.9, 1, 1.1, for k = 14 kN/m, 7 kN/m and 7 kN/m with the 10 % model error;
    # 189 staircases) within 2 deg at the apex, none falling. ROBUST_X: worst 1.844 deg
    # (to 5e-4, half a unit of the printed decimal), the same as its worst training peak.
    # The price: the steady speed error reaches 0.42 m/s (the pronk lags the staircase's top).
    rep = held_out_report(pt.ROBUST_X, pt.ROBUST_NAMES)
    assert rep.fell == 0 and not any(d["fell"] for d in rep.details)
    assert rep.within(2.0) == 1.0
    assert rep.worst == pytest.approx(1.844, abs=5e-4)
    assert max(d["steady_speed_error_m_s"] for d in rep.details) == pytest.approx(0.42, abs=5e-3)


@long
def test_the_nominally_tuned_gains_are_brittle_on_the_held_out_set():
    # TUNED_X (tuned from three starts on the nominal plants) on the same 189 staircases:
    # 18 fall (9 at k = 7 kN/m, 9 with the model error; stiffness x 0.9 mostly) and only 120
    # (63.5 %) stay within 2 deg; k = 14 kN/m is robust (worst 1.45 deg).
    rep = held_out_report(pt.TUNED_X, pt.GAINS)
    falls = [s for s, d in zip(rep.scenarios, rep.details) if d["fell"]]
    assert len(falls) == 18 and {s[0] for s in falls} == {"k7", "k7_model_error"}
    assert sum(s[2] == 0.9 for s in falls) == 15
    assert round(189 * rep.within(2.0)) == 120
    k14 = [d["apex_peak_deg"] for s, d in zip(rep.scenarios, rep.details) if s[0] == "k14"]
    assert max(k14) == pytest.approx(1.453, abs=5e-4)


@long
def test_the_dense_pitch_of_the_robust_gains():
    # Between the apexes: sampled every 0.1 ms (and at every event), the held-out staircases
    # pitch up to 3.841 deg (k = 7 kN/m with the model error, stiffness x 0.9, from -0.1 deg),
    # twice the apex peak of 1.844 deg (measured 3.8412 at 0.02 ms sampling: the 0.1 ms
    # samples are within 1e-5 deg of the continuous peak). The dense peak is at least the
    # apex peak in every scenario (the apexes are samples of the trajectory).
    rep = held_out_report(pt.ROBUST_X, pt.ROBUST_NAMES, dense_dt=1e-4)
    dense = np.array([d["dense_peak_deg"] for d in rep.details])
    apex = np.array([d["apex_peak_deg"] for d in rep.details])
    assert np.all(dense >= apex - 1e-9)
    assert dense.max() == pytest.approx(3.841, abs=5e-4)
    assert rep.scenarios[int(np.argmax(dense))] == ("k7_model_error", -0.1, 0.9)


@long
def test_the_held_out_table_per_case():
    # docs/tuning.md, demonstration 2: per case (63 held-out staircases each): falls, runs
    # within 2 deg, and over the runs that stay up the worst apex peak, dense peak (every
    # 0.1 ms and at every event) and steady speed error; three decimals (5e-4).
    table = {
        ("TUNED_X", "k14"): (0, 63, 1.453, 3.312, 0.092), ("ROBUST_X", "k14"): (0, 63, 1.490, 3.553, 0.280),
        ("TUNED_X", "k7"): (9, 40, 4.871, 11.645, 0.631), ("ROBUST_X", "k7"): (0, 63, 1.844, 3.808, 0.425),
        ("TUNED_X", "k7_model_error"): (9, 17, 5.554, 9.338, 0.571),
        ("ROBUST_X", "k7_model_error"): (0, 63, 1.821, 3.841, 0.366),
    }
    reps = {"TUNED_X": held_out_report(pt.TUNED_X, pt.GAINS, dense_dt=1e-4),
            "ROBUST_X": held_out_report(pt.ROBUST_X, pt.ROBUST_NAMES, dense_dt=1e-4)}
    for (label, case), (falls, within, apex, dense, speed) in table.items():
        ds = [d for s, d in zip(reps[label].scenarios, reps[label].details) if s[0] == case]
        ran = [d for d in ds if not d["fell"]]
        assert len(ds) - len(ran) == falls and sum(d["apex_peak_deg"] <= 2.0 for d in ran) == within, (label, case)
        got = [max(d[k] for d in ran) for k in ("apex_peak_deg", "dense_peak_deg", "steady_speed_error_m_s")]
        np.testing.assert_allclose(got, [apex, dense, speed], atol=5e-4, err_msg=f"{label} {case}")


def test_the_robust_gains_on_the_level_start():
    # docs/tuning.md: on the level start of the nominal plants ROBUST_X pitches 0.97, 1.06 and
    # 1.30 deg (two decimals: 5e-3) and lags the staircase by 0.205, 0.320 and 0.287 m/s (5e-4).
    for case, pitch, err in (("k14", 0.97, 0.205), ("k7", 1.06, 0.320), ("k7_model_error", 1.30, 0.287)):
        s = pt.run_robust_scenario(pt.ROBUST_X, (case, 0.0, 1.0), names=pt.ROBUST_NAMES).summary()
        assert not s["fell"] and s["max_abs_apex_pitch_deg"] == pytest.approx(pitch, abs=5e-3), (case, s)
        assert s["max_steady_speed_error_m_s"] == pytest.approx(err, abs=5e-4), (case, s)
    # its outer speed loop gain 0.0027 and speed gain 0.088, as printed; docs/pronking.md prints
    # ROBUST_X as (0.305, 0.302, 0.0361 s, 0.088, 0.337, 0.0027)
    g = pt.robust_parameters(pt.ROBUST_X, pt.ROBUST_NAMES)
    assert round(g["speed_integral_gain"], 4) == 0.0027 and round(g["speed_gain"], 3) == 0.088
    for v, printed in zip(pt.ROBUST_X, ("0.305", "0.302", "0.0361", "0.088", "0.337", "0.0027")):
        assert v == pytest.approx(float(printed), abs=0.5 * 10.0 ** -len(printed.split(".")[1])), (v, printed)


@long
def test_the_trade_off_between_pitch_and_tracking():
    # docs/tuning.md: the points of TRADEOFF on the 189 held-out staircases: worst steady
    # speed error, worst apex pitch (three decimals: 5e-4), within 2 deg (a count of 189),
    # falls. Tighter tracking costs pitch; no point tracks within 0.2 m/s.
    table = [(0.425, 1.844, 189, 0), (0.270, 2.890, 128, 0), (0.236, 3.973, 104, 0), (0.236, 3.974, 104, 0)]
    for (bound, x), (speed, apex, within, falls) in zip(pt.TRADEOFF, table):
        rep = held_out_report(x, pt.ROBUST_NAMES)
        ran = [d for d in rep.details if not d["fell"]]
        assert sum(d["fell"] for d in rep.details) == falls, bound       # a fall is a graded value, not a failure
        assert max(d["steady_speed_error_m_s"] for d in ran) == pytest.approx(speed, abs=5e-4), bound
        assert max(d["apex_peak_deg"] for d in ran) == pytest.approx(apex, abs=5e-4), bound
        assert sum(d["apex_peak_deg"] <= 2.0 for d in ran) == within, bound
    assert pt.TRADEOFF[0] == (None, pt.ROBUST_X)
