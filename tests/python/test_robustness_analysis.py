"""Hostile inputs through the analysis tools over the return maps (the property and the
sandbox of test_robustness.py): continuation, the root locus and the closed loops of
seed 003, the factored map and the analytic determinant, the Minitaur's DLQR and step
down, and the basin tools of seed 002. Each call returns a result that keeps its
contract, or raises a documented exception; it never crashes or hangs. Most drawn
inputs are valid (near a gait), so that the computations run."""
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import stridemap as sm
from stridemap import basin
from test_robustness import (NO_SHRINK, arguments, around, assert_reaches_computation, check, hostile_angle,
                             hostile_coordinate, hostile_number, near, not_a_number, special, vector)

#: Limit of the calls that trace or iterate (a few dozen strides at rtol 1e-12), s.
SLOW = 40.0

# -- gaits and controllers, found once per worker process -----------------------------------

#: Bounding gaits (speed, touchdown angles): gamma_a = 0.2 at 1.2 m/s, the level-touchdown gait.
GAITS = [(1.2, (0.20, 0.26)), (1.2, (0.165, 0.26))]
_CACHE = {}


def _gait(i):
    if ("gait", i) not in _CACHE:
        v, td = GAITS[i]
        _CACHE["gait", i] = sm.find_gait(sm.models.Bounding(), forward_speed=v, touchdown=td)
    return _CACHE["gait", i]


def _controller():
    """The DLQR closed loop (alpha_3) at the 2.25 m/s Minitaur gait of Table 4.2."""
    if "ctrl" not in _CACHE:
        _CACHE["ctrl"] = sm.studies.minitaur.table_controller(2.25)
    return _CACHE["ctrl"]


def _finite(name, a):
    a = np.asarray(a)
    assert np.all(np.isfinite(a)), f"{name}: non-finite result {a}"


BOUNDING_SCALE = (0.002, 0.005, 0.05, 0.05, 0.2)
gait_index = st.sampled_from([0, 1])
small_offset = near((0.0,) * 5, tuple(s / 10 for s in BOUNDING_SCALE))
hostile_offset = vector((0.0,) * 5, BOUNDING_SCALE, hostile_coordinate)

# -- seed 003: continuation, root locus, closed loops -------------------------------------------


def call_continue_family(i, parameter, kw):
    g = _gait(i)
    fam = sm.continue_family(g, parameter, **kw)
    # Returned: every point a fixed point to tol, the start among them.
    n = len(fam)
    assert 1 <= n <= kw.get("max_points", 200)
    assert np.all(fam.residual <= kw.get("tol", 1e-10))
    assert fam.z.shape == (n, 5) and fam.values.shape == (n,)
    _finite("continue_family", [*fam.z.ravel(), *fam.values])
    return True


@settings(max_examples=30, deadline=None, phases=NO_SHRINK)
@given(i=gait_index,
       parameter=st.sampled_from(["speed", "energy", "touchdown_anterior", "touchdown_posterior", "stiffness",
                                  "mass", "xd"]),
       kw=arguments(dict(max_points=st.integers(2, 4), step=st.floats(0.002, 0.02), direction=st.sampled_from([1, -1])),
                    dict(max_points=st.sampled_from([1, 0, 2.5, True]), step=special,
                         direction=st.sampled_from([0, 2, "up", True]), tol=special,
                         span=st.sampled_from([(2.0, 1.0), (0.0, float("inf")), "wide", (1.0,)]),
                         parameter_typo=st.just(1))))
def test_continue_family(sandbox, i, parameter, kw):
    if kw.pop("parameter_typo", None):
        parameter = parameter.upper()
    check(sandbox, call_continue_family, i, parameter, kw, limit=SLOW)


def call_root_locus(i, c, check_affinity):
    rl = sm.studies.bounding.root_locus(_gait(i), c, check=check_affinity)
    n = len(rl.c)
    assert rl.eigenvalues.shape == (n, 5) and rl.nontrivial.shape == (n, 3)
    _finite("root_locus", [*np.abs(rl.eigenvalues).ravel(), *rl.abs_det])
    # (34): |det DP(c)| = |c| at a symmetric gait (the locus is affine in c; 1e-6 covers
    # the Jacobians at rtol 1e-11 times |c| up to the drawn 10)
    assert np.all(np.abs(rl.abs_det - np.abs(rl.c)) <= 1e-6 * (1 + np.abs(rl.c))), (rl.c, rl.abs_det)
    return True


@settings(max_examples=30, deadline=None, phases=NO_SHRINK)
@given(i=gait_index,
       kw=arguments(dict(c=st.one_of(st.none(), st.lists(st.floats(-10, 10), min_size=1, max_size=5),
                                     st.floats(-2, 2)),
                         check_affinity=st.booleans()),
                    dict(c=st.sampled_from([[], "c", [float("nan")], [1 + 1j], [[0.5]], [True]]),
                         check_affinity=st.sampled_from(["yes", None, 1]))))
def test_root_locus(sandbox, i, kw):
    check(sandbox, call_root_locus, i, kw["c"], kw["check_affinity"])


def call_closed_loop(i, c, K, K_vel, offset, strides):
    g = _gait(i)
    P = sm.studies.bounding.closed_loop.closed_loop_map(g, c, K, K_vel)
    z = g.z + np.asarray(offset, dtype=float)
    z1, A = P.jacobian(z)
    _finite("closed_loop_map", [*z1, *A.ravel()])
    Z, err = sm.studies.bounding.closed_loop.iterate(P, z, strides)
    assert len(Z) <= strides + 1 and (err is not None or len(Z) == strides + 1)
    zp = sm.studies.bounding.closed_loop.perturb_at_energy(P, g.z, offset)
    # Returned: the perturbation keeps the gait's energy (the energy is quadratic in xd:
    # rounding of the root, 1e-9 relative).
    assert abs(P.energy(zp) - g.energy) <= 1e-9 * abs(g.energy)
    return True


@settings(max_examples=40, deadline=None, phases=NO_SHRINK)
@given(i=gait_index,
       kw=arguments(dict(c=st.floats(-1.5, 1.5), K=st.floats(0, 1), K_vel=st.floats(-0.1, 0.1), offset=small_offset,
                         strides=st.integers(0, 4)),
                    dict(c=st.one_of(special, not_a_number), K=special, K_vel=special, offset=hostile_offset,
                         strides=st.sampled_from([-1, 1.5, True, "3"]))))
def test_closed_loops(sandbox, i, kw):
    check(sandbox, call_closed_loop, i, kw["c"], kw["K"], kw["K_vel"], kw["offset"], kw["strides"])


# -- the factored map and the analytic determinant --------------------------------------------


def call_factored_map(i, c, posterior, offset, what):
    g = _gait(i)
    F = sm.studies.bounding.FactoredMap(g, c, posterior=posterior)
    z = g.z + np.asarray(offset, dtype=float)
    if what == "P":
        _finite("F(z)", F(z))
    elif what == "jacobian":
        z1, J = F.jacobian(z)
        _finite("F.jacobian", [*z1, *J.ravel()])
        if posterior is None:
            # Returned: P2 o P1 is the core's full map under (32)-(33) with the same c (the
            # factors integrate the same stride at rtol 1e-12: 1e-7).
            full = sm.studies.bounding.closed_loop.closed_loop_map(g, c, rtol=1e-12, atol=1e-12)
            np.testing.assert_allclose(z1, full(z), rtol=0, atol=1e-7)
    else:
        r = F.involution_residual(z)
        assert r >= 0 and math.isfinite(r)
    return True


@settings(max_examples=40, deadline=None, phases=NO_SHRINK)
@given(i=gait_index,
       kw=arguments(dict(c=st.floats(-1.5, 1.5), posterior=st.one_of(st.none(), st.none(), around(0.26, 0.05)),
                         offset=small_offset, what=st.sampled_from(["P", "jacobian", "involution"])),
                    dict(c=st.one_of(special, not_a_number), posterior=st.one_of(hostile_angle, not_a_number),
                         offset=hostile_offset)))
def test_factored_map(sandbox, i, kw):
    check(sandbox, call_factored_map, i, kw["c"], kw["posterior"], kw["offset"], kw["what"])


def call_determinant(i, offset, law, c, t_max):
    from stridemap.studies.bounding.determinant import flight_map_determinant, flight_time, symmetric_law
    g = _gait(i)
    m = g.model
    w0 = np.array([e for e in g.events if e["guard"] == "liftoff_posterior"][0]["x"][1:]) + np.asarray(offset, float)
    if law == "symmetric":
        law = symmetric_law(m, g.touchdown[0], g.liftoff[1], c)
    det, d1, d2, T = flight_map_determinant(m, w0, law)
    assert T > 0
    _finite("flight_map_determinant", [det, d1, d2, T])
    gamma = law.value(w0) if hasattr(law, "value") else law
    assert flight_time(m, w0, gamma, t_max) > 0
    return True


@settings(max_examples=40, deadline=None, phases=NO_SHRINK)
@given(i=gait_index,
       kw=arguments(dict(offset=small_offset, law=st.sampled_from(["symmetric", "symmetric", 0.2, 0.165]),
                         c=st.floats(-1.5, 1.5), t_max=st.sampled_from([10.0, 1.0])),
                    dict(offset=hostile_offset, law=st.sampled_from([float("nan"), "law", None, 3.0]),
                         c=special, t_max=st.sampled_from([0.0, -1.0, float("inf"), 1e-9]))))
def test_determinant(sandbox, i, kw):
    check(sandbox, call_determinant, i, kw["offset"], kw["law"], kw["c"], kw["t_max"])


# -- the Minitaur: DLQR and the step down ----------------------------------------------------

Z_MINITAUR = (3.1784, 0.1305, 0.0288, -16.6392, 12.4912, -6.7321)


def _passive_map():
    if "passive" not in _CACHE:
        P = sm.ReturnMap(sm.models.Minitaur(), sm.policies.VirtualPivot(), rtol=1e-12, atol=1e-12)
        _CACHE["passive"] = (P, sm.fixed_point(P, Z_MINITAUR, tol=1e-10).z)
    return _CACHE["passive"]


def call_vpp_dlqr(inputs, Q, R, offset):
    P, z = _passive_map()
    C = sm.studies.minitaur.VppDlqr(P, z + np.asarray(offset, float), inputs=inputs, Q=Q, R=R)
    # Returned: the closed-loop eigenvalues are those of A - B K (3.24), and u = -K dz
    # stabilises the linearisation (dlqr's contract; 1e-6 |A - B K| for rounding).
    M = C.A - C.B @ C.K
    slack = 1e-6 * max(1.0, np.linalg.norm(M))
    assert np.max(np.abs(np.linalg.eigvals(M))) < 1 + slack
    np.testing.assert_allclose(np.sort(np.abs(C.closed_loop_eigenvalues)), np.sort(np.abs(np.linalg.eigvals(M))),
                               atol=slack)
    return True


@settings(max_examples=30, deadline=None, phases=NO_SHRINK)
@given(kw=arguments(
    dict(inputs=st.sampled_from([None, list(sm.studies.minitaur.ALPHA_SETS["alpha_3"]), ["k_p", "d_p", "d_a"], ["d_p", "d_a"]]),
         Q=st.sampled_from([None, None, np.eye(6).tolist()]), R=st.just(None),
         offset=near((0.0,) * 6, (1e-6,) * 6)),
    dict(inputs=st.sampled_from([[], ["k_p", "k_p"], ["colour"], "k_p", [1, 2], ["mass"]]),
         Q=st.sampled_from([np.eye(5).tolist(), (-np.eye(6)).tolist(), [[float("nan")] * 6] * 6, "Q"]),
         R=st.sampled_from([[[1.0]], [[0.0]], [[-1.0]], [[float("inf")]]]),
         offset=vector((0.0,) * 6, (0.01,) * 6, hostile_coordinate))))
def test_vpp_dlqr(sandbox, kw):
    check(sandbox, call_vpp_dlqr, kw["inputs"], kw["Q"], kw["R"], kw["offset"], limit=SLOW)


def call_step_down(depth, at, strides):
    m = sm.models.Minitaur.step_down(depth, at=at)
    if at + 1.0 > at > at - 1.0:            # 1 m either side of the step (not lost to rounding)
        assert m.terrain.height(at + 1.0) == -depth and m.terrain.height(at - 1.0) == 0.0
    P = sm.ReturnMap(m, sm.policies.VirtualPivot())
    z1 = P(Z_MINITAUR)
    _finite("P(z) on the step", z1)
    C = _controller()
    r = sm.studies.minitaur.recovers(C, depth, at=at, strides=strides)
    assert isinstance(r, bool)
    return True


@settings(max_examples=30, deadline=None, phases=NO_SHRINK)
@given(kw=arguments(dict(depth=st.floats(0.0, 0.06), at=st.floats(-0.5, 1.0), strides=st.integers(1, 5)),
                    dict(depth=st.one_of(special, not_a_number, st.just(-0.01)), at=st.one_of(special, not_a_number),
                         strides=st.sampled_from([0, -1, 2.5, True]))))
def test_step_down(sandbox, kw):
    check(sandbox, call_step_down, kw["depth"], kw["at"], kw["strides"], limit=SLOW)


# -- basins (seed 002, part 2) ------------------------------------------------------------------


#: The 2.25 m/s fixed point of Table 4.2 (to its 4 decimals) and a scale of deltas.
Z225 = (3.3848, 0.3174, 0.0958, -25.8173, 21.4245, -9.696)
D225 = (0.01, 0.01, 0.01, 0.5, 0.5, 0.5)


def call_closed_loop_map(z, rows):
    F = basin.ClosedLoop(_controller())
    z1, J = F.jacobian(z)
    _finite("ClosedLoop.jacobian", [*z1, *J.ravel()])
    Z1, status = F.batch(rows, threads=1)
    Z = np.asarray(rows, float).reshape(-1, 6)
    assert Z1.shape == Z.shape and status.shape == (len(Z),)
    for zr, z1r, s in zip(Z, Z1, status):
        if s == 0:
            np.testing.assert_array_equal(z1r, F(zr))
    return True


@settings(max_examples=30, deadline=None, phases=NO_SHRINK)
@given(kw=arguments(dict(z=near(Z225, D225), rows=st.lists(near(Z225, D225), min_size=1, max_size=3)),
                    dict(z=vector(Z225, D225, hostile_coordinate),
                         rows=st.sampled_from([[[1.0] * 5], "rows", [[float("nan")] * 6], [[1 + 1j] * 6], []]))))
def test_basin_closed_loop(sandbox, kw):
    check(sandbox, call_closed_loop_map, kw["z"], kw["rows"], limit=SLOW)


def _quadratic(kind):
    """Scalar functions of a 2-D state: a quadratic (whose model must be exact), and hostile ones."""
    return {"quadratic": lambda z: 1.0 + z[0] - 0.5 * z[1] + z[0] * z[1] + 2.0 * z[0] ** 2,
            "nan": lambda z: float("nan"), "string": lambda z: "g", "vector": lambda z: np.ones(2),
            "raises": lambda z: 1.0 / 0.0}[kind]


def call_quadratic_constraint(kind, z_star, margin, scale, step):
    g = basin.quadratic_constraint(_quadratic(kind), z_star, name="g", margin=margin, scale=scale, step=step)
    # Returned: for the quadratic the central differences are exact up to rounding
    # (~eps |g| / h^2 for the Hessian, h >= 5e-7: 1e-3 absolute covers it).
    z = np.asarray(z_star, float)
    np.testing.assert_allclose(g.grad, [1.0 + z[1] + 4.0 * z[0], -0.5 + z[0]], atol=1e-3)
    np.testing.assert_allclose(g.hess, [[4.0, 1.0], [1.0, 0.0]], atol=1e-3)
    dx = np.array([1e-3, -2e-3])
    assert abs(g(dx) + margin - _quadratic("quadratic")(z + dx)) < 1e-3
    return True


@settings(max_examples=60, deadline=None, phases=NO_SHRINK)
@given(kw=arguments(dict(kind=st.just("quadratic"), z_star=near((0.1, -0.2), (1.0, 1.0)), margin=st.floats(-1, 1),
                         scale=st.one_of(st.none(), st.floats(0.01, 1.0)), step=st.floats(1e-4, 1e-2)),
                    dict(kind=st.sampled_from(["nan", "string", "vector", "raises"]),
                         z_star=st.sampled_from([[], "z", [float("nan"), 0.0], [[0.1, 0.2]]]),
                         margin=st.one_of(special, not_a_number), scale=st.sampled_from([0.0, -1.0, [1.0], "s"]),
                         step=special)))
def test_quadratic_constraint(sandbox, kw):
    check(sandbox, call_quadratic_constraint, kw["kind"], kw["z_star"], kw["margin"], kw["scale"], kw["step"])


def call_sos_estimate(n, a, h, iterations, objective, rho_rtol):
    """SOS (3.22) on a synthetic Taylor model: f(dx) = a dx + h (dx_0^2) e_0 in n dimensions."""
    A = a * np.eye(n)
    H = np.zeros((n, n, n))
    H[0, 0, 0] = 2.0 * h
    T = basin.TaylorModel(z_star=np.zeros(n), A=A, H=H, step=np.full(n, 1e-4), step_discrepancy=0.0,
                          asymmetry=0.0, residual=0.0)
    est = basin.sos_estimate(T, iterations=iterations, objective=objective, rho_rtol=rho_rtol)
    # Returned: a bounded ellipsoid with a numerically valid certificate (residual ~1e-9 of
    # the scaled coefficients, Gram eigenvalues >= -1e-7: the solver's tolerance), on which
    # the Taylor model's V decreases at sampled points.
    assert est.rho > 0 and np.linalg.eigvalsh(est.S)[0] > 0
    assert est.certificate_residual < 1e-6 and est.gram_min_eigenvalue > -1e-6
    dx = basin.sample_ellipsoid(est.S, est.rho, 200, 0)
    assert np.all(est.decrease(dx) <= 1e-6 * (1 + est.rho))
    return True


@settings(max_examples=20, deadline=None, phases=NO_SHRINK)
@given(kw=arguments(dict(n=st.integers(1, 3), a=st.floats(-0.9, 0.9), h=st.floats(-2.0, 2.0),
                         iterations=st.integers(1, 2), objective=st.sampled_from(["trace", "ball"]),
                         rho_rtol=st.sampled_from([1e-3, 1e-2])),
                    dict(a=st.sampled_from([1.0, 1.5, float("nan")]), iterations=st.sampled_from([0, -1, 1.5]),
                         objective=st.sampled_from(["volume", None, 3]), rho_rtol=special)))
def test_sos_estimate(sandbox, kw):
    check(sandbox, call_sos_estimate, kw["n"], kw["a"], kw["h"], kw["iterations"], kw["objective"],
          kw["rho_rtol"], limit=SLOW)


def call_sampling(S, rho, n, seed, distribution, max_strides):
    dx = basin.sample_ellipsoid(S, rho, n, seed, distribution=distribution)
    S = np.asarray(S, float)
    assert dx.shape == (n, len(S))
    assert np.all(np.einsum("...i,ij,...j->...", dx, S, dx) <= rho * (1 + 1e-9))
    C = _controller()
    Sc = np.eye(6) * np.asarray(S, float)[0, 0]
    e = basin.sampling_estimate(C, Sc, min(rho, 1e-3), samples=max(n, 1), seed=seed, max_strides=max_strides,
                                threads=1)
    assert e.converged.shape == (max(n, 1),) and 0 <= e.rho <= e.rho_sampled * (1 + 1e-12)
    return True


@settings(max_examples=30, deadline=None, phases=NO_SHRINK)
@given(kw=arguments(dict(S=st.sampled_from([np.eye(2).tolist(), [[2.0, 0.5], [0.5, 1.0]], [[1e-3]]]),
                         rho=st.floats(1e-6, 10.0), n=st.integers(0, 4), seed=st.integers(0, 5),
                         distribution=st.sampled_from(["volume", "level"]), max_strides=st.integers(1, 3)),
                    dict(S=st.sampled_from([[[1.0, 2.0], [2.0, 1.0]], [[0.0]], "S", [[float("nan")]], [[1.0, 0.0]]]),
                         rho=special, n=st.sampled_from([-1, 2.5, True]), seed=st.sampled_from([-1, "seed", 1.5]),
                         distribution=st.sampled_from(["uniform", None]), max_strides=st.sampled_from([-1, 1.5]))))
def test_sampling(sandbox, kw):
    check(sandbox, call_sampling, kw["S"], kw["rho"], kw["n"], kw["seed"], kw["distribution"], kw["max_strides"],
          limit=SLOW)


def call_transition_matrix(z_stars, estimates):
    T = basin.transition_matrix(z_stars, estimates)
    assert T.shape == (len(z_stars), len(estimates)) and T.dtype == bool
    return True


@settings(max_examples=60, deadline=None, phases=NO_SHRINK)
@given(kw=arguments(dict(z_stars=st.lists(near((0.0, 0.0), (1.0, 1.0)), min_size=1, max_size=3),
                         estimates=st.lists(st.tuples(near((0.0, 0.0), (1.0, 1.0)), st.just([[1.0, 0.0], [0.0, 2.0]]),
                                                      st.floats(0.0, 4.0)), min_size=1, max_size=3)),
                    dict(z_stars=st.sampled_from([[[1.0]], "z", [[float("nan"), 0.0]], [1.0, 2.0]]),
                         estimates=st.sampled_from([[((0.0, 0.0), [[1.0]], 1.0)], [(1.0, 2.0)], ["e"],
                                                    [((0.0, 0.0), np.eye(2), float("nan"))]]))))
def test_transition_matrix(sandbox, kw):
    check(sandbox, call_transition_matrix, kw["z_stars"], kw["estimates"])


def call_table(speed, what):
    if what == "appendix_b":
        S, rho = sm.studies.minitaur.appendix_b_quadratic(speed)
        assert S.shape == (6, 6) and np.allclose(S, S.T) and (rho is None or rho > 0)
    else:
        C = sm.studies.minitaur.table_controller(speed)
        assert C.spectral_radius < 1
    return True


@settings(max_examples=30, deadline=None, phases=NO_SHRINK)
@given(speed=st.one_of(st.sampled_from(sm.studies.minitaur.TABLE_4_2_SPEEDS), st.sampled_from(sm.studies.minitaur.TABLE_4_2_SPEEDS),
                       st.sampled_from([1.0, 2.5, "1.2", None, float("nan"), True])),
       what=st.sampled_from(["appendix_b", "appendix_b", "controller"]))
def test_thesis_tables(sandbox, speed, what):
    check(sandbox, call_table, speed, what, limit=SLOW)




def call_basin_runs(what, kw):
    C = _controller()
    if what == "iterate":
        conv, status, strides, Z = basin.iterate(C, **kw)
        assert conv.shape == status.shape == strides.shape == (len(Z),)
        assert np.all(strides <= kw.get("max_strides", 300))
    elif what == "transition":
        r = sm.studies.minitaur.transition_simulation(C, C, via=[C] * kw.pop("n_via"), **kw)
        # Returned: from the gait to itself the switch stays on it, inside the limits.
        assert r.failure is None and r.converged and r.succeeded
    else:
        T = basin.taylor_model(C, **kw)
        assert T.A.shape == (6, 6) and T.H.shape == (6, 6, 6) and T.step_discrepancy <= kw.get("max_discrepancy", 1e-3)
        np.testing.assert_array_equal(T.H, T.H.transpose(0, 2, 1))
    return True


@settings(max_examples=24, deadline=None, phases=NO_SHRINK)
@given(what=st.sampled_from(["iterate", "transition", "taylor"]), data=st.data())
def test_basin_runs(sandbox, what, data):
    if what == "iterate":
        kw = data.draw(arguments(dict(Z0=st.lists(near(Z225, D225), min_size=1, max_size=3), tol=st.floats(1e-6, 1e-2),
                                      max_strides=st.integers(0, 3)),
                                 dict(Z0=st.sampled_from([[[1.0] * 5], "Z", [[float("nan")] * 6]]), tol=special,
                                      max_strides=st.sampled_from([-1, 1.5, True]), S=st.sampled_from([np.eye(5), "S"]))))
    elif what == "transition":
        kw = data.draw(arguments(dict(n_via=st.integers(0, 1), strides_before=st.integers(0, 2), strides_via=st.integers(0, 1),
                                      strides_after=st.integers(1, 2), dense_dt=st.sampled_from([0.0, 1e-3])),
                                 dict(strides_after=st.sampled_from([0, -1, 1.5]), tol=special,
                                      dense_dt=st.sampled_from([1e-9, -1.0]), limits=st.sampled_from(["limits", 3.5]))))
    else:
        kw = data.draw(arguments(dict(max_discrepancy=st.sampled_from([1e-3, 1e-2])),
                                 dict(step=st.sampled_from([0.0, -1e-4, [1e-4] * 5, "h"]), scale=st.sampled_from([0.0, [1.0]]),
                                      max_discrepancy=special)))
    check(sandbox, call_basin_runs, what, kw, limit=SLOW)


def test_most_inputs_reach_the_computation():
    assert_reaches_computation("tests/python/test_robustness_analysis.py")
