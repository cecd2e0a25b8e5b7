"""Every ```python block of the README, and of the sections of the documentation pages
moved out of it (between the marks OPEN and CLOSE below), runs as written, and every claim
it prints is asserted here, against an independent expectation where there is one (a
closed form, an invariant, scipy, the seed's tables). Each block is matched to its checks
by a line that only it contains; a block without checks fails the suite."""
import math
import re
import sys
from pathlib import Path

import matplotlib
import numpy as np
import pytest
import scipy.linalg

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import stridemap as sm  # noqa: E402

if str(Path(__file__).resolve().parents[2]) not in sys.path:  # tests.reference, the scipy models
    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
from tests.reference import scipy_models as ref  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
README = ROOT / "README.md"
#: The marks around the checked sections of a docs page (the README is checked whole).
OPEN = "<!-- checked: every python block from here to the closing mark"
CLOSE = "<!-- end of the checked blocks -->"


def _checked_text(path):
    text = path.read_text()
    if path == README:
        return text
    parts = []
    for piece in text.split(OPEN)[1:]:
        assert CLOSE in piece, f"{path.name}: a checked section without its closing mark"
        parts.append(piece.split(CLOSE)[0])
    return "\n".join(parts)


#: The README, then every docs page with a checked section.
SOURCES = [README] + sorted(p for p in (ROOT / "docs").glob("*.md") if OPEN in p.read_text())
BLOCKS = [(src.relative_to(ROOT).as_posix(), block) for src in SOURCES
          for block in re.findall(r"```python\n(.*?)```", _checked_text(src), flags=re.S)]


def _near(values, target):
    return float(np.min(np.abs(np.asarray(values) - target)))


def quick_start(ns):
    g, A, status, Z1, P, traj = (ns[k] for k in ("g", "A", "status", "Z1", "P", "traj"))
    w = g.eigenvalues
    # Energy conservation: an eigenvalue 1, to the map's energy drift (~rtol 1e-10 per
    # stride, amplified by the conditioning of the eigenvalue: 1e-6 leaves 100x margin).
    assert _near(w, 1.0) < 1e-6
    # The section is a level set of the touchdown guard: an eigenvalue 0 (to rounding).
    assert _near(w, 0.0) < 1e-9
    assert round(float(np.max(np.abs(w))), 2) == 2.95          # "unstable (2.95)"
    # "1: another gait answers this request": find_gaits finds the two
    assert g.alternatives == 1 and len(sm.find_gaits(g.model, 1.2, (0.165, 0.26))) == 2
    assert A.shape == (5, 5)
    # (34) at a symmetric gait: |det DP| = |c|. The gait is symmetric to ~1e-10 and the
    # Jacobian accurate to ~1e-8 (rtol 1e-10): 1e-7.
    assert abs(abs(np.linalg.det(A)) - 0.5) < 1e-7
    cl = np.linalg.eigvals(A)
    at_one = np.abs(cl - 1.0) < 1e-6
    assert at_one.sum() == 2                                   # energy, neighbouring gaits
    rest = np.abs(cl[~at_one])
    # "the rest |.| <= 0.971": the complex pair is 0.9708; its rounding error (~1e-8) is
    # far below the 2e-4 to the stated bound.
    assert rest.max() <= 0.971 and round(float(rest.max()), 3) == 0.971
    # A status per sample; failed rows are NaN and fail serially with the same status.
    assert status.shape == (1000,) and set(status.tolist()) <= set(sm.STATUS)
    assert np.count_nonzero(status == 0) > 900
    Z = ns["g"].z + 1e-3 * np.random.default_rng(0).standard_normal((1000, 5))
    for i in np.flatnonzero(status):
        assert np.all(np.isnan(Z1[i]))
        with pytest.raises(sm.StrideError) as err:
            P(Z[i])
        assert err.value.status == sm.STATUS[int(status[i])]
    # Three strides: four section states, and the time of three periods of the gait (a
    # fixed point of the closed loop, solved to |P(z) - z| <= 1e-8 by find_gait, which
    # moves each period by about as much: 1e-7 relative over three strides).
    assert len(traj.z) == 4
    assert traj.t[-1] == pytest.approx(3 * g.period, rel=1e-7)


def every_gait(ns):
    found, h, m = ns["found"], ns["h"], ns["m"]
    # "2 gaits; 52 attempts from 50 starts": the base gait, then the 7 x 7 grid
    assert len(found) == 2 and found.attempts == 52 and len(found.starts) == 50
    assert found.attempts == len(found) + found.duplicates + sum(found.failures.values())
    for g in found:
        # fixed points (polished to the map's floor) and the same stride in the scipy reference
        assert np.max(np.abs(g.return_map(g.z) - g.z)) <= 1e-9
        np.testing.assert_allclose(ref.bounding_return_map(g.z, 0.20, 0.2033), g.z, rtol=0, atol=1e-8)
        assert g.phases == ["stance_anterior", "flight", "stance_posterior", "flight"]
    # "theta -0.039 rad (1.87) and -0.262 rad (2.36)"
    assert [round(float(g.z[1]), 3) for g in found] == [-0.039, -0.262]
    assert [round(g.nontrivial_spectral_radius, 2) for g in found] == [1.87, 2.36]
    # "the continuation fails here ... the search finds it: search, -0.284 rad", a fixed
    # point of the scipy stride at 7500 N/m too
    b, k = ns["b"], ns["k"]
    assert b.found_by == "search" and round(float(b.z[1]), 3) == -0.284
    np.testing.assert_allclose(ref.bounding_return_map(b.z, 0.20, 0.26, params=ref.BoundingParams(k=7500.0)), b.z,
                               rtol=0, atol=1e-7)
    # "1 bound of seed 003 ... kept apart: an orbit whose anterior leg has two stances"
    bound = ("flight", "stance_anterior", "flight", "stance_posterior")
    assert len(k) == 1 and k[0].gait_class == bound
    other = k.other_classes[0].gait_class
    assert other.count("stance_anterior") == 2 and "double_stance" in other
    # "-0.332 rad: the high-pitch branch", a fixed point of the scipy stride too
    assert round(float(h.z[1]), 3) == -0.332
    np.testing.assert_allclose(ref.bounding_return_map(h.z, 0.20, 0.28626), h.z, rtol=0, atol=1e-7)
    assert m.traits.gait_parameters == ("touchdown_anterior", "touchdown_posterior")
    assert m.traits.default_section == "anterior_touchdown"


def capabilities(ns):
    gs, P, B, fp, ga, Pc, g = (ns[k] for k in ("gs", "P", "B", "fp", "ga", "Pc", "g"))
    # SLIP: "eigenvalues (1.416, 1)".
    w = np.sort(np.abs(gs.eigenvalues))[::-1]
    assert round(float(w[0]), 3) == 1.416 and abs(w[1] - 1.0) < 1e-6
    assert B.shape == (5, len(P.alpha_names))
    # The fixed point holds its equations: the fixed speed and pitch, z = P(z) with the
    # solved posterior angle (checked by one more stride, to the solver's 1e-8).
    assert fp.z[2] == pytest.approx(1.15, abs=1e-8) and fp.z[1] == pytest.approx(-0.023, abs=1e-8)
    alpha = np.array([fp.alpha[k] for k in P.alpha_names])
    np.testing.assert_allclose(P(fp.z, alpha), fp.z, rtol=0, atol=1e-7)
    assert ga.return_map.section_name == "apex" and ga.z.shape == (4,)
    assert ga.forward_speed == pytest.approx(1.0, abs=1e-8)
    # "contains (1 - K)^2 = 0.81": the closed form of the energy controller with K = 0.1.
    assert _near(sm.stability(Pc.jacobian(g.z)[1]).eigenvalues, (1 - 0.1) ** 2) < 1e-6
    # dlqr against scipy's Riccati solver.
    A2, B2 = np.array([[1.1, 0.2], [0.0, 0.9]]), np.array([[0.0], [1.0]])
    X = scipy.linalg.solve_discrete_are(A2, B2, np.eye(2), np.eye(1))
    K_ref = np.linalg.solve(np.eye(1) + B2.T @ X @ B2, B2.T @ X @ A2)
    np.testing.assert_allclose(ns["K"], K_ref, rtol=1e-9)
    np.testing.assert_allclose(ns["Pr"], X, rtol=1e-9)
    np.testing.assert_allclose(np.sort(np.abs(ns["eig"])), np.sort(np.abs(np.linalg.eigvals(A2 - B2 @ K_ref))),
                               rtol=1e-9)
    # The typed failure: a fall, the posterior hip on the ground at the reported state.
    f = ns["failure"]
    assert isinstance(f, sm.FallError) and f.status == "fell" and f.phase == "stance_anterior" and f.time > 0
    L = dict(zip(P.model.parameter_names, P.model.parameter_values))["hip_to_com"]
    assert "hip_posterior_ground" in str(f)
    assert f.state[1] - L * math.sin(f.state[2]) == pytest.approx(0.0, abs=1e-9)


def seed003(ns):
    fam, F, det, level, rl = (ns[k] for k in ("fam", "F", "det", "level", "rl"))
    # "fold near 0.2506 rad": one fold, where the traced angle turns back.
    assert len(fam.folds) == 1
    fold = fam.folds[0]["parameter"]
    assert round(fold, 4) == 0.2506 and abs(fold - fam.values.min()) < 1e-3
    # Each stability change is a change in the number of eigenvalues outside the circle.
    assert fam.stability_changes
    for c in fam.stability_changes:
        i = c["index"]
        outside = [int(np.sum(np.abs(fam.nontrivial[j]) > 1 + 1e-9)) for j in (i, i + 1)]
        assert tuple(outside) == c["outside"] and outside[0] != outside[1]
    # Theorem 2 (P1 o P1 = id with (25)) to integration accuracy at rtol 1e-12: 1e-9.
    assert F.involution_residual(ns["g"].z) < 1e-9
    r = sm.studies.bounding.FactoredMap(ns["g"], posterior=0.27).involution_residual(ns["g"].z)
    assert round(r, 2) == 0.09                                   # "~0.09 when it does not"
    # (31) at c = 0.5: |det| = |c| (34), and equal to the exact det DP of the closed loop
    # (two independent computations; 1e-8 covers the Jacobian's integration error).
    assert abs(abs(det) - 0.5) < 1e-7
    exact = np.linalg.det(sm.studies.bounding.closed_loop.closed_loop_jacobian(ns["g"], 0.5, rtol=1e-12, atol=1e-12))
    assert abs(abs(det) - abs(exact)) < 1e-8
    # "every |c| < 1" on the grid, and no other gain, stabilises.
    np.testing.assert_array_equal(rl.stabilising(), rl.c[np.abs(rl.c) < 1.0 - 1e-12])
    assert level.touchdown == pytest.approx((0.165, 0.26))


def seed000(ns):
    # The design rule against (28) in closed form: (1 + sqrt(1 - 2 b^2 / (m k))) m d^2 / 2.
    k, m, b, d = 14000.0, 13.0, 20.0, 0.25
    eq28 = (1 + math.sqrt(1 - 2 * b * b / (m * k))) * m * d * d / 2
    assert sm.models.Pronking.design_inertia(k, m, b, d) == pytest.approx(eq28, rel=1e-12)
    assert round(eq28, 4) == 0.8116
    z, eig = ns["z"], ns["eig"]
    # A fixed point of the controlled map (the iteration stops at 1e-9 per stride), and
    # "stable: spectral radius 0.49".
    P = sm.ReturnMap(sm.models.Pronking(), sm.policies.PronkPitchControl(0.8, 0.29), rtol=1e-11, atol=1e-11)
    assert np.max(np.abs(P(z) - z)) < 1e-8
    assert round(float(np.max(np.abs(eig))), 2) == 0.49
    s = ns["r"].summary()
    # "no fall, |apex pitch| < 1.81 deg" (measured 1.805 deg; the pitch is integrated to
    # ~1e-8 rad, 1e-6 deg, far below the 0.005 deg margin).
    assert not s["fell"] and s["strides"] == len(ns["r"].commanded_speed)
    assert s["max_abs_apex_pitch_deg"] < 1.81


def minitaur(ns):
    z0, fp, C, d = (ns[k] for k in ("z0", "fp", "C", "d"))
    # "the Table 4.2/4.3 rows are fixed points to their rounding": the printed state is
    # within the rounding of the table (4 decimals: about 1e-3 rad, 3e-2 rad/s after a stride).
    assert np.all(np.abs(fp.z[:3] - z0[:3]) < 1e-3) and np.all(np.abs(fp.z[3:] - z0[3:]) < 3e-2)
    assert C.spectral_radius < 1.0
    # The 4.1 cm step down with alpha_3 + DLQR: back to the gait after 60 strides, and
    # "at 4.1 cm the torque exceeds the 3.5 N m limit".
    assert np.linalg.norm(d.z[-1] - fp.z) < 1e-3
    assert d.peak_torque > sm.studies.minitaur.MOTOR_LIMITS.torque and not d.within()
    # Table 4.1, ours: "alpha_3: 4.2 cm" (bisection to 1 mm).
    depth = sm.studies.minitaur.max_step_down(C)
    assert round(100 * depth, 1) == 4.2


def basins(ns):
    est, smp, r = ns["est"], ns["smp"], ns["r"]
    assert est.rho > 0 and np.all(np.diff(est.semi_axes()) <= 0)
    # Held to the sampling ground truth: no sampled failure inside the SOS set, i.e. the
    # sampled level of the same V is at least the certified one.
    assert smp.rho / est.rho >= 1.0
    # "False: 4.5 N m > 3.5 N m in a direct switch".
    assert not r.succeeded
    assert round(float(r.peak_torque.max()), 1) == 4.5 > sm.studies.minitaur.MOTOR_LIMITS.torque


def walking(ns):
    W = sm.studies.walking
    U, J, l, T = 1.15, 0.0153, 0.3, 0.8
    # (13)-(14) and (17) in closed form.
    assert W.max_stride(U, J, l, T) == pytest.approx(U * l * T * T / (48 * J), rel=1e-12)
    assert round(U * l * T * T / (48 * J), 4) == 0.3007
    r = ns["r"]
    assert r.case == "a" and r.period == T and r.speed == pytest.approx(U * l * T / (24 * J), rel=1e-12)
    assert round(r.speed, 4) == 0.7516
    # The pace optimum in closed form, (C_sw / C_sp)^(1/4); the trot's as a stationary
    # point of (23) (central difference of P at T_opt, step 1e-5: truncation ~1e-8).
    c_pace, c_trot = W.TABLE_A1["pace"], W.TABLE_A1["trot"]
    assert W.optimal_period("pace", 0.25) == pytest.approx((c_pace.C_sw / c_pace.C_sp) ** 0.25, rel=1e-12)
    T_trot = W.optimal_period("trot", 0.25)
    h = 1e-5
    slope = (W.energy_per_distance("trot", T_trot + h, 0.25) - W.energy_per_distance("trot", T_trot - h, 0.25)) / (2 * h)
    assert abs(slope) < 1e-6
    assert (round(T_trot, 4), round(W.optimal_period("pace", 0.25), 4)) == (0.6184, 0.5923)
    # (23) with Table A1's coefficients, written out.
    V, Tt = 0.25, 0.63
    expected = c_trot.C_sw * V / Tt**2 + c_trot.C_up / (V * Tt**4) + c_trot.C_sp * Tt**2 * V + c_trot.C_body / V
    assert W.energy_per_distance("trot", Tt, V) == pytest.approx(expected, rel=1e-12)
    assert (W.choose_gait(0.3).gait, W.choose_gait(0.6).gait) == ("trot", "pace")
    roll, steady = ns["roll"], ns["steady"]
    # (10): T = sqrt(32 xi_limit / b), 0.85 s by the construction of the assumed links.
    assert W.max_period_pace(roll.b, np.radians(10)) == pytest.approx(math.sqrt(32 * np.radians(10) / roll.b))
    assert round(W.max_period_pace(roll.b, np.radians(10)), 2) == 0.85
    # The steady walk satisfies (5)-(6), checked by another simulation of the phase.
    assert np.max(np.abs(W.steady_residual(roll, steady.xi0, steady.xid0, 0.6))) < 1e-9
    assert not ns["phase"].fell
    # The pinned pendulum against Lagrange: (J + M p^2) thetadd = u - M g p sin(theta).
    M, Jp, p, g0, th = (ns[k] for k in ("M", "J", "p", "g0", "th"))
    xdd, f, u = ns["xdd"], ns["f"], ns["u"]
    assert xdd[2] == pytest.approx((0.4 - M * g0 * p * math.sin(th)) / (Jp + M * p * p), rel=1e-12)
    np.testing.assert_allclose(ns["E"] @ xdd + ns["h"], 0.0, atol=1e-12)       # (A5)
    assert u == pytest.approx([0.4], rel=1e-12)                                 # "(27): recovers 0.4"
    # (b.1)-(b.2): f_n = f[1] >= 0 and |f[0]| <= 0.6 f[1].
    check = ns["check"]
    assert check.ok == (f[1] >= 0 and abs(f[0]) <= 0.6 * f[1]) == True  # noqa: E712
    assert check.friction_margin[0] == pytest.approx(0.6 * f[1] - abs(f[0]), rel=1e-12)


def tuning(ns):
    r, rg, rho, gl = ns["r"], ns["rg"], ns["rho"], ns["gl"]
    # Independent expectation: the 301-gain root locus (closed_loop.root_locus) bounds the
    # minimum from above; the tuner reaches it to the map's rounding.
    c_grid, rho_grid = sm.studies.bounding.root_locus(gl).best()
    assert (round(c_grid, 2), round(rho_grid, 4)) == (0.25, 0.965)
    assert r.fun <= rho_grid + 1e-9 and abs(r.x[0] - c_grid) <= 0.01
    # Which of NLopt's success codes BOBYQA stops with (1 success, 4 xtol) turns on the
    # map's last bits (a rounding-level change of a stride switched it): the claim is success.
    assert round(float(r.x[0]), 3) == 0.251 and round(r.fun, 4) == 0.965 and 1 <= r.code <= 4
    assert round(rho([0.5]), 4) == 0.9708                                  # "c = 0.5: 0.9708"
    assert abs(rg.x[0] - r.x[0]) < 1e-3 and abs(rg.fun - r.fun) < 1e-8     # "the same gain"


#: The checks of each block, keyed by a line only that block contains.
def sweeps(ns):
    atlas, again, remote = ns["atlas"], ns["again"], ns["remote"]
    assert dict(atlas.sizes) == {"forward_speed": 3, "touchdown_anterior": 2, "touchdown_posterior": 1,
                                 "coordinate": 5, "mode": 5}
    assert (atlas.status == 0).all()
    # "> 1 everywhere": the non-trivial radius of every passive gait (notebook 01)
    assert float(atlas.spectral_radius.min()) > 1
    # "True True": from the store and from the cluster, value for value
    assert again.identical(atlas) and remote.identical(atlas)
    # the first point of a chunk is sm.find_gait's own gait; every point has the speed asked
    g = sm.find_gait(sm.models.Bounding(), 1.15, (0.19, 0.26))
    np.testing.assert_array_equal(atlas.z.values[0, 0, 0], g.z)
    np.testing.assert_allclose(atlas.z.sel(coordinate="xd").values.squeeze(-1),
                               np.repeat([[1.15], [1.2], [1.25]], 2, axis=1), atol=1e-9)


CHECKS = {
    "g = sm.find_gait(m, forward_speed=1.2, touchdown=(0.165, 0.26))": quick_start,
    "gs = sm.find_gait(slip, forward_speed=3.0, touchdown=0.3)": capabilities,
    "found = sm.find_gaits(m, forward_speed=1.0, touchdown=(0.20, 0.2033))": every_gait,
    "fam = sm.continue_family(g, \"touchdown_posterior\", direction=-1, max_points=60)": seed003,
    "r = sm.tune(rho, x0=[0.5], bounds=[(-0.99, 0.99)])": tuning,
    "print(sm.models.Pronking.design_inertia(14000, 13, 20, 0.25))": seed000,
    "pol = sm.policies.VirtualPivot(": minitaur,
    "T, g, est = minitaur.minitaur_estimate(C)": basins,
    "print(W.max_stride(1.15, 0.0153, 0.3, 0.8))": walking,
    "atlas = sm.sweep.gaits(sm.models.Bounding, grid, chunks=3, store=store, progress=False)": sweeps,
}


def _checks_of(block):
    found = [fn for marker, fn in CHECKS.items() if marker in block]
    assert len(found) == 1, f"README block needs exactly one entry in CHECKS, found {len(found)}:\n{block[:200]}"
    return found[0]


def test_readme_has_snippets():
    assert len(BLOCKS) >= 3
    # the README keeps its quick start; the other blocks moved to the pages
    assert sum(src == "README.md" for src, _ in BLOCKS) >= 1
    assert len(SOURCES) >= 2


def test_every_check_matches_one_block():
    for marker in CHECKS:
        assert sum(marker in b for _, b in BLOCKS) == 1, marker


@pytest.mark.parametrize("i", range(len(BLOCKS)), ids=[f"{src}-{i}" for i, (src, _) in enumerate(BLOCKS)])
def test_readme_snippet_runs_and_its_claims_hold(i):
    src, block = BLOCKS[i]
    check = _checks_of(block)
    ns = {"__name__": "__readme__"}
    exec(compile(block, f"{src} python block {i}", "exec"), ns)
    try:
        check(ns)
    finally:
        plt.close("all")
