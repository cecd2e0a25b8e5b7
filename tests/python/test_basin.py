"""Basins of attraction of the DLQR-stabilised Minitaur gaits (seed 002, section 3.4,
Appendix B) and the speed transitions of section 4.2 (Table 4.4, Figs 4.10-4.11).

Sizes: 200 sampled initial states per speed (``STRIDEMAP_FULL=1``: 2000 in ten chunks,
the full check; the numbers of a full run are in docs/basin.md).
"""
import os
import re

import numpy as np
import pytest

import stridemap as sm
from stridemap import basin

#: 200 samples per chunk; STRIDEMAP_FULL=1 runs 10 chunks (2000 samples) per speed, each
#: chunk its own test (the suite's per-test time guard is 300 s)
CHUNKS = 10 if os.environ.get("STRIDEMAP_FULL") == "1" else 1
SPEEDS = sm.studies.minitaur.TABLE_4_2_SPEEDS

_CACHE = {}


def gait(speed):
    """(controller, Taylor model, SOS estimate with the touchdown-clearance domain
    constraint) at a Table 4.2 speed, built once."""
    if speed not in _CACHE:
        C = sm.studies.minitaur.table_controller(speed)
        T, _, est = sm.studies.minitaur.minitaur_estimate(C)
        _CACHE[speed] = (C, T, est)
    return _CACHE[speed]


# --- Taylor model -------------------------------------------------------------------------

def test_taylor_hessian_against_direct_finite_differences():
    # H comes from differences of the exact Jacobian; here the directional second
    # derivative v' H_i v is taken from values of F alone (central second difference).
    # Error budget of the direct difference: truncation h^2 |F''''| / 12 and round-off
    # ~ 4 * 1e-11 |F| / h^2 (rtol 1e-12 integration); with h = 1e-3 of the coordinate
    # scale both are below 1e-4 of |v' H v|, which is the tolerance.
    C, T, _ = gait(2.25)
    F = basin.ClosedLoop(C)
    z = T.z_star
    scale = np.maximum(0.05, 0.05 * np.abs(z))
    rng = np.random.default_rng(3)
    h = 1e-3
    for _ in range(4):
        v = rng.standard_normal(6) * scale
        d2 = (F(z + h * v) - 2 * F(z) + F(z - h * v)) / h ** 2
        expected = np.einsum("ijk,j,k->i", T.H, v, v)
        assert np.max(np.abs(d2 - expected)) <= 1e-4 * np.max(np.abs(expected)), (d2, expected)
    # the FD step was verified against half of it, and H is symmetric before symmetrising
    assert T.step_discrepancy < 1e-6 and T.asymmetry < 1e-6
    # A is the closed-loop Jacobian A - B K of the DLQR (3.24)
    np.testing.assert_allclose(T.A, C.A - C.B @ C.K, atol=1e-9)


def test_taylor_model_reproduces_one_stride():
    # F(z* + dx) - z* - f(dx) is third order: halving dx divides it by ~8.
    C, T, _ = gait(2.25)
    F = basin.ClosedLoop(C)
    dx = 0.02 * np.maximum(0.05, 0.05 * np.abs(T.z_star)) * np.array([1, -1, 0.5, 1, 0.3, -0.7])
    e1 = np.linalg.norm(F(T.z_star + dx) - T.z_star - T(dx))
    e2 = np.linalg.norm(F(T.z_star + dx / 2) - T.z_star - T(dx / 2))
    assert 5.0 < e1 / e2 < 11.0


def test_taylor_step_is_verified():
    C, _, _ = gait(2.25)
    # a step of 1e-13 is all round-off: H(step) and H(step/2) disagree
    with pytest.raises(ValueError, match="step"):
        basin.taylor_model(C, step=1e-13)
    with pytest.raises(ValueError, match="step"):
        basin.taylor_model(C, step=-1.0)


# --- SOS certificate ----------------------------------------------------------------------

def gram_basis(x):
    n = len(x)
    return np.concatenate([x, [x[i] * x[j] for i in range(n) for j in range(i, n)]])


@pytest.mark.parametrize("speed", [1.15, 2.25])
def test_sos_certificate_holds_pointwise(speed):
    # (3.22): -(V(f(x)) - V(x) + eps|x|^2) - s(x)(rho - V(x)) = m(x)' G m(x), evaluated at
    # random points directly from the Taylor model (not from the coefficient matrices the
    # program was built with); G and M positive semidefinite.
    _, T, est = gait(speed)
    rng = np.random.default_rng(1)
    for x in basin.sample_ellipsoid(est.S, 4 * est.rho, 50, rng):
        fx = T(x)
        V, Vf, s = x @ est.S @ x, fx @ est.S @ fx, x @ est.M @ x
        lhs = -(Vf - V + est.eps * x @ x) - s * (est.rho - V)
        m = gram_basis(x / est.scale)    # the program's basis is in xi = x / D
        # round-off: the terms of lhs are up to |Vf| + |V| + |s V|; the solver's
        # equality residual is < 1e-8 (asserted below) per coefficient
        size = abs(Vf) + abs(V) + abs(s * V) + abs(s * est.rho)
        assert abs(m @ est.gram @ m - lhs) <= 1e-6 * size, (m @ est.gram @ m, lhs)
    assert est.gram_min_eigenvalue > -1e-9
    assert est.certificate_residual < 1e-8


@pytest.mark.parametrize("speed", SPEEDS)
def test_sos_set_satisfies_the_decrease_on_the_taylor_model(speed):
    # Independent check of the certificate: no sampled point of {V <= rho} (uniform in
    # the volume, plus the boundary) violates V(f(x)) - V(x) <= -eps |x|^2.
    _, T, est = gait(speed)
    inner = basin.sample_ellipsoid(est.S, est.rho, 20000, 2)
    shell = inner / np.sqrt(est.V(inner) / est.rho)[:, None]     # on the boundary
    assert np.max(est.decrease(inner)) <= 0.0
    assert np.max(est.decrease(shell)) <= 0.0
    # rho and trace(S)/rho improve monotonically over the rho- and V-steps
    rhos = [h[1] for h in est.history]
    quality = [h[2] for h in est.history]
    assert all(b >= a for a, b in zip(rhos, rhos[1:]))
    assert all(b <= a * (1 + 1e-6) for a, b in zip(quality, quality[1:]))


def test_rho_step_is_maximal():
    # The bisection stops within rho_rtol = 1e-3: 1% above rho the program is infeasible.
    _, T, est = gait(2.25)
    prog = basin.sos._SosProgram(T, est.scale, est.eps, "CLARABEL", est.constraints)
    St = est.S * est.scale[:, None] * est.scale[None, :]
    prob, rho, _, _, _ = prog.rho_problem(St)
    rho.value = 0.99 * est.rho
    assert prog.solve(prob)
    rho.value = 1.01 * est.rho
    assert not prog.solve(prob)


# --- sampling: the SOS set against the true map --------------------------------------------

@pytest.mark.parametrize("chunk", range(CHUNKS))
@pytest.mark.parametrize("speed", SPEEDS)
def test_every_sample_inside_the_sos_estimate_converges(speed, chunk):
    # The ground truth: 200 initial states per chunk, uniform in the volume of
    # {V <= rho} (most of them near its boundary), iterated on the true closed-loop map
    # (all cores), all converge: every stride completes and V drops by 1e-4 within 400.
    C, _, est = gait(speed)
    smp = basin.sampling_estimate(C, est.S, est.rho, samples=200, distribution="volume",
                                  max_strides=400, seed=10 + chunk)
    bad = np.flatnonzero(~smp.converged)
    assert len(bad) == 0, (f"{len(bad)} counterexamples, status "
                           f"{[sm.STATUS.get(s, s) for s in smp.status[bad][:5]]}, "
                           f"V/rho {smp.V(smp.dx0[bad][:5]) / est.rho}")
    # the largest sublevel set inside the converged set then contains the estimate
    assert smp.rho >= 0.99 * est.rho


@pytest.mark.parametrize("speed", [1.15, 2.25])
def test_domain_constraint_holds_on_the_set(speed):
    # The touchdown clearance g (anterior hip above its touchdown height at the start of
    # the stride) is certified >= 1 mm on {V <= rho} for its quadratic model; the exact
    # g stays positive there and its quadratic model errs by less than the 1 mm margin.
    C, _, est = gait(speed)
    (g,) = est.constraints
    assert g.fun(C.z_star) == pytest.approx(g.g0)
    dx = basin.sample_ellipsoid(est.S, est.rho, 300, 6)
    exact = np.array([g.fun(C.z_star + d) for d in dx])
    assert np.min(g(dx)) >= -1e-9                     # the certificate, pointwise
    assert np.max(np.abs(exact - (g(dx) + g.margin))) < g.margin
    assert np.min(exact) > 0.0


def test_without_the_domain_constraint_sos_sets_leave_the_basin():
    # The thesis' program (3.22) on the Taylor model alone, at 1.15 m/s: some states near
    # the boundary of its set fall in the first stride (the anterior hip reaches the
    # ground), measured 23 of 2000 (min V/rho 0.67). Each counterexample is a failed
    # stride that starts with a negative touchdown clearance, at a point where the
    # certificate is right about the Taylor model (V decreases there).
    C, T, _ = gait(1.15)
    raw = basin.sos_estimate(T)
    smp = basin.sampling_estimate(C, raw.S, raw.rho, samples=200, distribution="volume",
                                  max_strides=60, seed=99)
    bad = ~smp.converged
    assert np.any(bad)
    assert np.all(smp.status[bad] == 1)               # STATUS 1: fell
    g = sm.studies.minitaur.touchdown_clearance(C)
    assert all(g(C.z_star + d) < 0 for d in smp.dx0[bad])
    assert np.all(raw.decrease(smp.dx0[bad]) <= 0.0)


def test_sampling_estimate_finds_the_edge_of_the_basin():
    # Beyond the SOS set: sampled up to 16 rho, some states fail (at 2.25 m/s), and the
    # reported level is the smallest V of a failure, below which every sample converged.
    C, _, est = gait(2.25)
    smp = basin.sampling_estimate(C, est.S, 16 * est.rho, samples=200, seed=4)
    v = smp.V(smp.dx0)
    assert np.any(~smp.converged)
    assert smp.rho == pytest.approx(np.min(v[~smp.converged]))
    assert np.all(smp.converged[v < smp.rho])
    assert est.rho <= smp.rho < smp.rho_sampled
    with pytest.raises(ValueError, match="rho_max"):
        basin.sampling_estimate(C, est.S, 0.0)


def test_sample_ellipsoid_distributions():
    S = np.diag([1.0, 4.0, 9.0])
    rng = np.random.default_rng(0)
    x = basin.sample_ellipsoid(S, 2.0, 20000, rng)
    v = np.einsum("ij,jk,ik->i", x, S, x) / 2.0
    assert v.max() <= 1.0 + 1e-12
    # uniform in the volume of a 3-D ellipsoid: P(V <= t rho) = t^(3/2)
    assert abs(np.mean(v <= 0.25) - 0.125) < 0.01
    y = basin.sample_ellipsoid(S, 2.0, 20000, rng, distribution="level")
    w = np.einsum("ij,jk,ik->i", y, S, y) / 2.0
    assert abs(np.mean(w <= 0.25) - 0.25) < 0.015
    with pytest.raises(ValueError, match="distribution"):
        basin.sample_ellipsoid(S, 1.0, 3, distribution="box")


# --- transition matrix (Table 4.4) ----------------------------------------------------------

def test_transition_matrix_closed_form():
    # unit balls around 0, 1.5 and 3 on a line (radius^2 rho = 4): neighbours inside,
    # the ends not.
    z = np.array([[0.0, 0.0], [1.5, 0.0], [3.0, 0.0]])
    est = [(zi, np.eye(2), 4.0) for zi in z]
    T = basin.transition_matrix(z, est)
    np.testing.assert_array_equal(T, [[1, 1, 0], [1, 1, 1], [0, 1, 1]])


def test_appendix_b_transcription():
    # Each V of Appendix B has the 21 monomials of a quadratic form in 6 variables;
    # evaluating S against the text (an independent reading by Python's eval) agrees.
    rng = np.random.default_rng(5)
    for speed, (text, rho) in sm.studies.minitaur.APPENDIX_B.items():
        S, r = sm.studies.minitaur.appendix_b_quadratic(speed)
        assert r == rho
        # B.1.3 (1.2 m/s) prints 20: its x4x5 term is missing (taken as 0)
        assert len(re.findall(r"x\d(?:\^2|x\d)", text)) == (20 if speed == 1.2 else 21)
        x = rng.standard_normal(6)
        expr = re.sub(r"x(\d)\^2", r"*x[\1-1]**2", text)
        expr = re.sub(r"x(\d)x(\d)", r"*x[\1-1]*x[\2-1]", expr)
        assert eval(expr, {"x": x}) == pytest.approx(x @ S @ x, rel=1e-12)
    with pytest.raises(ValueError, match="speed"):
        sm.studies.minitaur.appendix_b_quadratic(3.0)


# --- transition simulation (Figs 4.10-4.11) -------------------------------------------------

def test_transition_2_25_to_1_15():
    # Figs 4.10-4.11 report the direct switch 2.25 -> 1.15 m/s as successful. In our
    # model the direct switch ends in double stance on the first stride after it
    # (docs/basin.md), while the switch through 2.05, 1.75 and 1.4 m/s (a path of the
    # simulated transition matrix) converges to the 1.15 m/s gait (|z - z*| < 1e-3)
    # with every stride inside the torque, motor speed and friction limits
    # (sm.studies.minitaur.MOTOR_LIMITS).
    a, _, _ = gait(2.25)
    b, _, _ = gait(1.15)
    direct = sm.studies.minitaur.transition_simulation(a, b, strides_before=2, strides_after=40)
    assert not direct.succeeded
    assert direct.failure is not None and "double_stance" in direct.failure
    assert len(direct.forward_speed) == 2       # it fails on the first switched stride
    via = [sm.studies.minitaur.table_controller(v) for v in (2.05, 1.75, 1.4)]
    r = sm.studies.minitaur.transition_simulation(a, b, via=via, strides_before=2, strides_via=15, strides_after=40)
    assert r.failure is None
    assert r.converged, r.distance
    assert np.all(r.within_limits), (r.peak_torque.max(), r.peak_friction_ratio.max())
    assert r.succeeded
    # the forward speed goes from ~2.2 to ~1.15 m/s
    assert r.forward_speed[0] > 2.0 and abs(r.forward_speed[-1] - 1.15) < 0.1


def test_transition_2_25_to_0_8_fails_or_violates_a_limit():
    # Section 4.2.3: the larger jump 2.25 -> 0.8 m/s fails (or exceeds a motor limit).
    a, _, _ = gait(2.25)
    b, _, _ = gait(0.8)
    r = sm.studies.minitaur.transition_simulation(a, b, strides_before=2, strides_after=40)
    assert not r.succeeded
    assert r.failure is not None or not np.all(r.within_limits)


def test_table_4_4_constant_matches_the_data_file():
    # sm.studies.minitaur.TABLE_4_4 (transcribed from the seed) against the shipped clean table
    data = sm.studies.minitaur.thesis_tables()["transition_map_table_4_4"]
    assert tuple(data["speeds"]) == sm.studies.minitaur.TABLE_4_2_SPEEDS
    assert data["from_row_to_column_reachable"] == sm.studies.minitaur.TABLE_4_4


def toy_taylor(a=0.5, b=1.0):
    """x+ = a x + b x^2 (1-D; H = 2b)."""
    return basin.TaylorModel(z_star=np.zeros(1), A=np.array([[a]]), H=np.array([[[2 * b]]]),
                             step=np.ones(1), step_discrepancy=0.0, asymmetry=0.0, residual=0.0)


def test_a_solver_panic_counts_as_infeasible_and_is_counted(monkeypatch):
    # Clarabel (Rust) reports internal failures as pyo3's PanicException, a BaseException.
    # sos_estimate must not let it escape (it is not an Exception), and it proves nothing,
    # so it counts as infeasible: a panic at the first probe may only make the bisection's
    # answer smaller (conservative; here 0.158 against the closed form 0.245 of the next
    # test), never larger, and it is counted in solver_failures.
    import cvxpy as cp

    class PanicException(BaseException):
        pass

    solve, calls = cp.Problem.solve, []

    def panics_once(self, *args, **kwargs):
        calls.append(1)
        if len(calls) == 1:
            raise PanicException("Eigval error: Eigen(1)")
        return solve(self, *args, **kwargs)

    ref = basin.sos_estimate(toy_taylor(), S0=np.eye(1), eps=0.01, iterations=1)
    monkeypatch.setattr(cp.Problem, "solve", panics_once)
    est = basin.sos_estimate(toy_taylor(), S0=np.eye(1), eps=0.01, iterations=1)
    assert est.solver_failures == 1 and ref.solver_failures == 0
    assert ref.rho == pytest.approx((np.sqrt(0.99) - 0.5) ** 2, rel=2e-3)
    assert 0 < est.rho <= ref.rho

    class Other(BaseException):
        pass

    def other(self, *args, **kwargs):
        raise Other()

    monkeypatch.setattr(cp.Problem, "solve", other)
    with pytest.raises(Other):
        basin.sos_estimate(toy_taylor(), S0=np.eye(1), eps=0.01, iterations=1)


def test_sos_rho_step_closed_form_in_one_dimension():
    # x+ = 0.5 x + x^2, V = x^2: V(f) - V <= -eps x^2  <=>  |0.5 + x| <= sqrt(1 - eps),
    # so the largest {x^2 <= rho} is rho = (sqrt(1 - eps) - 0.5)^2. In one variable a
    # nonnegative polynomial is SOS and the S-procedure is lossless: the program must
    # find that rho to its bisection tolerance (1e-3 relative).
    eps = 0.01
    est = basin.sos_estimate(toy_taylor(), S0=np.eye(1), eps=eps, iterations=1)
    exact = (np.sqrt(1 - eps) - 0.5) ** 2
    assert exact * (1 - 2e-3) <= est.rho <= exact * (1 + 1e-6)


def test_sos_domain_constraint_closed_form():
    # With g(x) = 0.3 - x >= 0 on the set, {x^2 <= rho} must stay left of 0.3: rho = 0.09.
    g = basin.QuadraticConstraint("wall", 0.3, np.array([-1.0]), np.zeros((1, 1)))
    est = basin.sos_estimate(toy_taylor(), S0=np.eye(1), eps=0.01, constraints=[g], iterations=1)
    assert 0.09 * (1 - 2e-3) <= est.rho <= 0.09 * (1 + 1e-6)
    with pytest.raises(ValueError, match="constraints"):
        basin.sos_estimate(toy_taylor(), constraints=[basin.QuadraticConstraint("x", -1.0, np.zeros(1),
                                                                                 np.zeros((1, 1)))])
    with pytest.raises(ValueError, match="objective"):
        basin.sos_estimate(toy_taylor(), objective="volume")
    with pytest.raises(ValueError, match="taylor"):
        basin.sos_estimate(toy_taylor(a=1.2))


def test_sos_transitions_are_confirmed_by_simulation():
    # Two independent routes: where our SOS estimates put fixed point i inside the basin
    # of gait j (Table 4.4 "O"), the simulated switch i -> j converges to z*_j (the
    # estimate says nothing about the motor limits, so only convergence is asserted).
    ctrl = [gait(v)[0] for v in SPEEDS]
    est = [gait(v)[2] for v in SPEEDS]
    T = basin.transition_matrix([e.z_star for e in est], est)
    cells = [(i, j) for i in range(8) for j in range(8) if i != j and T[i, j]]
    assert cells                        # measured: 1.6 <-> 1.75 m/s
    for i, j in cells:
        r = sm.studies.minitaur.transition_simulation(ctrl[i], ctrl[j], strides_before=1, strides_after=40)
        assert r.converged, (SPEEDS[i], SPEEDS[j], r.failure, r.distance)
    # the simulated matrix of one row agrees with the single simulations it is made of
    i = SPEEDS.index(1.6)
    M, res = sm.studies.minitaur.simulated_transition_matrix(ctrl, rows=[i], strides_after=40, dense_dt=1e-3)
    assert M[i, i] == -1 and np.all(np.delete(M, i, axis=0) == -1)
    for j in range(8):
        if j != i:
            assert M[i, j] == int(res[(i, j)].succeeded)
    for i2, j in cells:
        if i2 == i:
            assert res[(i, j)].converged


def test_bad_inputs_name_the_parameter():
    with pytest.raises(ValueError, match="speed"):
        sm.studies.minitaur.table_controller(3.0)
    with pytest.raises(TypeError, match="controller"):
        basin.ClosedLoop(object())
    with pytest.raises(TypeError, match="taylor"):
        basin.sos_estimate(np.eye(2))
    with pytest.raises(ValueError, match="S0"):
        basin.sos_estimate(toy_taylor(), S0=-np.eye(1))
    with pytest.raises(TypeError, match="constraints"):
        basin.sos_estimate(toy_taylor(), constraints=[lambda x: 1.0])
