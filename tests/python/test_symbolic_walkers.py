"""Two classic passive walkers declared with ``stridemap.symbolic``, against references
that do not use the library: the rimless wheel's closed forms and an independent scipy
stride of the compass-gait walker.

References
----------
* Rimless wheel (McGeer 1990; Coleman 1998; Tedrake, *Underactuated Robotics*, ch. "Simple
  models of walking and running"): point mass at the hub, spokes of length l at 2 alpha
  apart, slope gamma. theta is the stance spoke's angle from the vertical (positive
  downhill), rolling obeys theta'' = (g/l) sin(theta); the next spoke lands at
  theta = gamma + alpha, the new spoke starts at gamma - alpha and the collision keeps
  theta'+ = cos(2 alpha) theta'-. Energy gives the speed map just after collisions,
  omega_{n+1} = cos(2 alpha) sqrt(omega_n^2 + 4 (g/l) sin(alpha) sin(gamma)), its rolling
  fixed point omega* = cot(2 alpha) sqrt(4 (g/l) sin(alpha) sin(gamma)) and multiplier
  d omega_{n+1} / d omega_n at omega* = cos(2 alpha)^2.
* Compass gait (Goswami, Thuilot & Espiau 1998, "A study of the passive gait of a
  compass-like biped robot", IJRR 17(12); the model of Drake's examples/compass_gait):
  hip mass m_H, leg masses m at a from the foot and b from the hip, l = a + b, slope gamma.

Compass-gait conventions (the same in the reference and in the generated model)
------------------------------------------------------------------------------
q = (theta_st, theta_sw): the angles of the stance and swing legs, each the angle of the
leg's foot-to-hip direction from the upward vertical, positive when the hip is downhill
of that foot (the walker walks downhill). Angles are absolute, as in Goswami et al. (their
q = (theta_ns, theta_s) is ours in the other order) and in Drake. With the stance foot at
the origin, x downhill along the horizontal and y up: hip = l (sin theta_st, cos theta_st),
stance-leg mass = a (sin theta_st, cos theta_st), swing-leg mass = hip - b (sin theta_sw,
cos theta_sw), swing foot = hip - l (sin theta_sw, cos theta_sw). The swing foot's height
above the slope is l [cos(theta_st - gamma) - cos(theta_sw - gamma)]: it is zero where the
legs are together (mid-stance scuffing, ignored: the leg passes through the ground) and at
heel strike, theta_st + theta_sw = 2 gamma with theta_st > theta_sw. The stride is one
step: from just after a heel strike to just after the next one. Just after a heel strike
theta_st + theta_sw = 2 gamma again, so the section is 3-dimensional:
z = (theta_st, theta_st', theta_sw') with theta_sw = 2 gamma - theta_st. The inter-leg
angle is theta_sw - theta_st just after the impact and the step length 2 l sin((theta_sw -
theta_st) / 2) (the chord between the two feet).
"""
import ast
import importlib.util
import json
import math
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import quad, solve_ivp
from scipy.optimize import brentq, root

import stridemap as sm

ROOT = pathlib.Path(__file__).resolve().parents[2]
QUICK = os.environ.get("STRIDEMAP_QUICK", "") not in ("", "0")

# =============================================================================================
# Reference 1: the rimless wheel's closed forms
# =============================================================================================


def rimless_speed_map(omega, l, alpha, gamma, g):
    """The post-collision rate of the next step, omega_{n+1}(omega_n) (energy + collision)."""
    return math.cos(2 * alpha) * math.sqrt(omega ** 2 + 4 * g / l * math.sin(alpha) * math.sin(gamma))


def rimless_speed_map_derivative(omega, l, alpha, gamma, g):
    """d omega_{n+1} / d omega_n of the speed map."""
    return math.cos(2 * alpha) * omega / math.sqrt(omega ** 2 + 4 * g / l * math.sin(alpha) * math.sin(gamma))


def rimless_fixed_point(l, alpha, gamma, g):
    """omega* = cot(2 alpha) sqrt(4 (g/l) sin(alpha) sin(gamma)) (Tedrake, Underactuated)."""
    return math.sqrt(4 * g / l * math.sin(alpha) * math.sin(gamma)) / math.tan(2 * alpha)


def rimless_period(omega_plus, l, alpha, gamma, g):
    """Time from theta = gamma - alpha to gamma + alpha starting at rate omega_plus:
    T = integral of dtheta / theta', theta'^2 = omega_plus^2 + 2 (g/l)(cos(gamma - alpha) -
    cos(theta)) (energy)."""
    def inv_rate(th):
        return 1.0 / math.sqrt(omega_plus ** 2 + 2 * g / l * (math.cos(gamma - alpha) - math.cos(th)))
    value, _ = quad(inv_rate, gamma - alpha, gamma + alpha, epsabs=1e-14, epsrel=1e-13)
    return value


#: Three rimless wheels: (l, alpha, gamma, g): 8, 6 and 10 spokes.
#: Each rolls: omega*^2 > 2 (g/l)(1 - cos(gamma - alpha)), the wheel passes over the top
#: (Tedrake; else it rocks back and comes to rest).
RIMLESS_CASES = [
    (1.0, math.pi / 8, 0.08, 9.81),
    (0.8, math.pi / 6, 0.25, 9.81),
    (1.3, math.pi / 10, 0.04, 9.81),
]

# =============================================================================================
# Reference 2: an independent scipy stride of the compass gait
# =============================================================================================

#: Goswami et al.'s walker (mass ratio m_H / m = 2, a = b), with Drake's g = 9.81.
CG = dict(m_h=10.0, m=5.0, a=0.5, b=0.5, g=9.81)


def cg_mass_and_bias(q, qd, p):
    """M(q) and the bias C(q, q') q' + G(q) of Goswami et al. (1998), written by hand
    in our order q = (theta_st, theta_sw)."""
    m_h, m, a, b, g = p["m_h"], p["m"], p["a"], p["b"], p["g"]
    l = a + b
    st, sw = q
    c, s = math.cos(st - sw), math.sin(st - sw)
    M = np.array([[(m_h + m) * l * l + m * a * a, -m * l * b * c],
                  [-m * l * b * c, m * b * b]])
    # C q': the centripetal terms; G: gravity (potential V = (m_h l + m a + m l) g cos st
    # - m b g cos sw + const).
    Cqd = np.array([-m * l * b * s * qd[1] ** 2, m * l * b * s * qd[0] ** 2])
    G = np.array([-(m_h * l + m * a + m * l) * g * math.sin(st), m * b * g * math.sin(sw)])
    return M, Cqd + G


def cg_rhs(_t, x, p):
    M, bias = cg_mass_and_bias(x[:2], x[2:], p)
    return np.concatenate([x[2:], np.linalg.solve(M, -bias)])


def cg_energy(x, p):
    """Kinetic + potential energy (the stance foot at height 0), for the invariant test."""
    m_h, m, a, b, g = p["m_h"], p["m"], p["a"], p["b"], p["g"]
    l = a + b
    st, sw, dst, dsw = x
    T = 0.5 * ((m_h + m) * l * l + m * a * a) * dst ** 2 + 0.5 * m * b * b * dsw ** 2 \
        - m * l * b * math.cos(st - sw) * dst * dsw
    V = g * ((m_h * l + m * a + m * l) * math.cos(st) - m * b * math.cos(sw))
    return T + V


def _point_masses(q, qd, p):
    """Positions and velocities of the three point masses (stance foot at the origin) and
    of the swing foot, from the kinematics in the module docstring."""
    a, b = p["a"], p["b"]
    l = a + b
    st, sw = q
    dst, dsw = qd
    e_st, de_st = np.array([math.sin(st), math.cos(st)]), np.array([math.cos(st), -math.sin(st)]) * dst
    e_sw, de_sw = np.array([math.sin(sw), math.cos(sw)]), np.array([math.cos(sw), -math.sin(sw)]) * dsw
    hip, v_hip = l * e_st, l * de_st
    return {"stance_leg": (a * e_st, a * de_st), "hip": (hip, v_hip),
            "swing_leg": (hip - b * e_sw, v_hip - b * de_sw), "swing_foot": (hip - l * e_sw, v_hip - l * de_sw)}


def _cross(r, v):
    return r[0] * v[1] - r[1] * v[0]


def cg_impact(x, p):
    """Heel strike: the swing foot lands without slip or bounce, the stance foot leaves the
    ground; the legs switch roles. Two angular momenta are conserved (Goswami et al. 1998):
    of the whole walker about the landing foot (the only impulse acts there),
    and of the leaving leg about the hip (the impulse on it passes through the hip).
    Returns the post-impact state (theta_st+, theta_sw+, rates): theta_st+ = theta_sw-,
    theta_sw+ = theta_st-, the rates solving the two linear conservation laws."""
    m_h, m = p["m_h"], p["m"]
    q, qd = x[:2], x[2:]
    pre = _point_masses(q, qd, p)
    foot = pre["swing_foot"][0]
    H_total = sum(mass * _cross(pre[k][0] - foot, pre[k][1])
                  for k, mass in (("stance_leg", m), ("hip", m_h), ("swing_leg", m)))
    H_leg = m * _cross(pre["stance_leg"][0] - pre["hip"][0], pre["stance_leg"][1])
    q_new = np.array([q[1], q[0]])

    def momenta(qd_new):
        post = _point_masses(q_new, qd_new, p)  # new stance foot at the origin
        total = sum(mass * _cross(post[k][0], post[k][1])
                    for k, mass in (("stance_leg", m), ("hip", m_h), ("swing_leg", m)))
        leg = m * _cross(post["swing_leg"][0] - post["hip"][0], post["swing_leg"][1])
        return np.array([total, leg])

    # momenta() is linear in the rates: its columns at unit rates give the matrix.
    A = np.column_stack([momenta(np.array([1.0, 0.0])), momenta(np.array([0.0, 1.0]))])
    return np.concatenate([q_new, np.linalg.solve(A, np.array([H_total, H_leg]))])


def cg_impact_floating_base(x, p):
    """The same impact by a second route (the one of Drake's compass_gait.cc): a floating
    base (x, y, theta_st, theta_sw) with mass matrix sum_i m_i J_i^T J_i, a plastic impulse
    at the swing foot v+ = v- - M^-1 J^T (J M^-1 J^T)^-1 J v-. Used only to check cg_impact."""
    m_h, m, a, b = p["m_h"], p["m"], p["a"], p["b"]
    l = a + b
    st, sw = x[:2]
    es = np.array([math.cos(st), -math.sin(st)])  # d e_st / d theta_st
    ew = np.array([math.cos(sw), -math.sin(sw)])
    I2 = np.eye(2)
    J = {"stance_leg": np.column_stack([I2, a * es, np.zeros(2)]),
         "hip": np.column_stack([I2, l * es, np.zeros(2)]),
         "swing_leg": np.column_stack([I2, l * es, -b * ew])}
    M = m * J["stance_leg"].T @ J["stance_leg"] + m_h * J["hip"].T @ J["hip"] + m * J["swing_leg"].T @ J["swing_leg"]
    Jc = np.column_stack([I2, l * es, -l * ew])
    v = np.array([0.0, 0.0, x[2], x[3]])
    Minv = np.linalg.inv(M)
    v_post = v - Minv @ Jc.T @ np.linalg.solve(Jc @ Minv @ Jc.T, Jc @ v)
    # The hip velocity is common to both parametrisations: the new stance rate follows
    # from the hip moving about the new stance foot, the new swing rate is the old
    # stance leg's rate (its absolute angle, unchanged by the base's translation).
    return np.array([sw, st, v_post[3], v_post[2]])


def _event(fun, direction):
    fun.terminal, fun.direction = True, direction
    return fun


def cg_events(gamma):
    """The events of a step: heel strike and a fall.

    Heel strike: 2 gamma - theta_st - theta_sw, positive while the swing foot is above the
    slope past mid-stance. The scuffing near mid-stance (legs together) is ignored by the
    max with theta_sw - theta_st, positive until the legs have passed each other (as Drake's
    compass_gait.cc does): the guard fires only once the step is long enough.
    Fall: the hip reaches the stance foot's level (cos theta_st = 0)."""
    heel = _event(lambda _t, x: max(2 * gamma - x[0] - x[1], x[1] - x[0]), -1)
    fall = _event(lambda _t, x: math.cos(x[0]), -1)
    return heel, fall


def cg_lift(z, gamma):
    """Full post-impact state from the section coordinates z = (theta_st, theta_st',
    theta_sw')."""
    return np.array([z[0], 2 * gamma - z[0], z[1], z[2]])


class CompassGaitFell(RuntimeError):
    """The reference step ended in a fall or without a heel strike."""


def cg_step(x0, gamma, p=CG, rtol=1e-12, atol=1e-12, dense=False):
    """One step from a post-impact state x0: integrate to the heel strike (DOP853), apply
    the impact. Returns (post-impact state, step time, pre-impact state, solution)."""
    sol = solve_ivp(lambda t, x: cg_rhs(t, x, p), (0.0, 5.0), np.asarray(x0, float), method="DOP853",
                    rtol=rtol, atol=atol, dense_output=dense, events=cg_events(gamma))
    if sol.status != 1 or len(sol.t_events[0]) != 1:
        raise CompassGaitFell(f"no heel strike from x0 = {x0} (status {sol.status})")
    t_hs, x_pre = sol.t_events[0][0], sol.y_events[0][0]
    return cg_impact(x_pre, p), t_hs, x_pre, sol


def cg_stride_map(z, gamma, p=CG, **kw):
    """The stride map on the section, z -> z' (coordinates in cg_lift)."""
    x_post = cg_step(cg_lift(z, gamma), gamma, p, **kw)[0]
    return np.array([x_post[0], x_post[2], x_post[3]])


#: A starting guess of the period-one gait at 3 degrees (post-impact state, our order).
CG_GUESS_3DEG = np.array([-0.2187, 1.0918, 0.3772])


def cg_fixed_point(gamma, guess, p=CG, period=1):
    """The period-`period` fixed point of the stride map (scipy.optimize.root, hybr),
    its step times, step lengths and the eigenvalues of the central-difference Jacobian of
    the `period`-fold map (3 x 3, on the section)."""
    def P(z):
        for _ in range(period):
            z = cg_stride_map(z, gamma, p)
        return z
    sol = root(lambda z: P(z) - z, guess, method="hybr", options={"xtol": 1e-13})
    # hybr may report slow progress once at the integration's noise floor: the residual decides.
    if np.max(np.abs(P(sol.x) - sol.x)) > 1e-10:
        raise CompassGaitFell(f"no fixed point near {guess}: {sol.message}")
    z = sol.x
    h = 1e-6  # central differences: truncation ~h^2 |P'''| ~ 1e-12, rounding ~1e-12/h ~ 1e-6
    J = np.column_stack([(P(z + h * e) - P(z - h * e)) / (2 * h) for e in np.eye(3)])
    times, lengths, zk = [], [], z
    for _ in range(period):
        x_post, t, _, _ = cg_step(cg_lift(zk, gamma), gamma, p)
        times.append(t)
        lengths.append(2 * (p["a"] + p["b"]) * math.sin((x_post[1] - x_post[0]) / 2))
        zk = np.array([x_post[0], x_post[2], x_post[3]])
    eig = np.linalg.eigvals(J)
    return {"z": z, "x": cg_lift(z, gamma), "times": times, "step_lengths": lengths,
            "jacobian": J, "eigenvalues": eig[np.argsort(-np.abs(eig))]}


def cg_period_doubling_slope(lo_deg=4.25, hi_deg=4.5, guess=(-0.231, 1.1486, 0.1747)):
    """The slope (deg) where the reference's most negative real eigenvalue crosses -1,
    by brentq on [lo_deg, hi_deg] (each evaluation a fixed-point solve, warm-started)."""
    z = [np.array(guess)]

    def lam_plus_one(deg):
        fp = cg_fixed_point(math.radians(deg), z[0])
        z[0] = fp["z"]
        e = fp["eigenvalues"]
        return float(e[np.abs(e.imag) < 1e-9].real.min()) + 1.0
    return brentq(lam_plus_one, lo_deg, hi_deg, xtol=1e-7)


def _rimless_step_scipy(omega_plus, l, alpha, gamma, g):
    """One rimless-wheel step integrated with scipy (for the closed forms' own check)."""
    land = _event(lambda _t, x: x[0] - (gamma + alpha), +1)
    sol = solve_ivp(lambda _t, x: [x[1], g / l * math.sin(x[0])], (0.0, 10.0), [gamma - alpha, omega_plus],
                    method="DOP853", rtol=1e-13, atol=1e-13, events=land)
    return math.cos(2 * alpha) * sol.y_events[0][0][1], sol.t_events[0][0]


# =============================================================================================
# The references' own checks (no stridemap involved)
# =============================================================================================


@pytest.mark.parametrize("l, alpha, gamma, g", RIMLESS_CASES)
def test_rimless_closed_forms_against_a_scipy_step(l, alpha, gamma, g):
    w = rimless_fixed_point(l, alpha, gamma, g)
    assert w ** 2 > 2 * g / l * (1 - math.cos(gamma - alpha))  # it rolls
    # omega* is a fixed point of the speed map (the algebra of the closed form): rounding only.
    assert rimless_speed_map(w, l, alpha, gamma, g) == pytest.approx(w, abs=1e-14)
    # A step integrated at rtol = atol = 1e-13 reproduces the speed map and the quadrature period
    # (quad at epsrel 1e-13); 1e-10 leaves three orders for the event location.
    for omega in (w, 1.3 * w):
        w_next, T = _rimless_step_scipy(omega, l, alpha, gamma, g)
        assert w_next == pytest.approx(rimless_speed_map(omega, l, alpha, gamma, g), abs=1e-10)
        assert T == pytest.approx(rimless_period(omega, l, alpha, gamma, g), abs=1e-10)
    # The multiplier: the closed-form derivative at omega* is cos(2 alpha)^2; central
    # differences of the closed-form map (h = 1e-5: error ~h^2 ~ 1e-10).
    d = rimless_speed_map_derivative(w, l, alpha, gamma, g)
    assert d == pytest.approx(math.cos(2 * alpha) ** 2, abs=1e-14)
    h = 1e-5
    fd = (rimless_speed_map(w + h, l, alpha, gamma, g) - rimless_speed_map(w - h, l, alpha, gamma, g)) / (2 * h)
    assert fd == pytest.approx(d, abs=1e-9)


def test_reference_compass_gait_conserves_energy_between_impacts():
    gamma = math.radians(3.0)
    x0 = cg_lift(CG_GUESS_3DEG, gamma)
    _, _, x_pre, sol = cg_step(x0, gamma, dense=True)
    E0 = cg_energy(x0, CG)
    # DOP853 at rtol = atol = 1e-12 over one step: the energy (~150 J) drifts ~1e-10 J.
    for t in np.linspace(0.0, sol.t[-1], 7):
        assert cg_energy(sol.sol(t), CG) == pytest.approx(E0, abs=1e-8)
    assert cg_energy(x_pre, CG) == pytest.approx(E0, abs=1e-8)


def test_reference_impact_two_derivations_agree_and_dissipate():
    rng = np.random.default_rng(7)
    for _ in range(20):
        st = rng.uniform(0.05, 0.4)
        x = np.array([st, 2 * 0.05 - st, *rng.normal(size=2)])
        a, b = cg_impact(x, CG), cg_impact_floating_base(x, CG)
        # Two linear solves of well-conditioned 2 x 2 / 4 x 4 systems: rounding only.
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)
        # A plastic impact loses kinetic energy (g = 0 in cg_energy leaves the kinetic
        # part), and the new state is on the heel-strike surface.
        kinetic = dict(CG, g=0.0)
        assert cg_energy(a, kinetic) < cg_energy(x, kinetic)
        assert a[0] + a[1] == pytest.approx(x[0] + x[1], abs=1e-15)


def test_reference_compass_gait_reproduces_goswami_3deg():
    """The stable 3 deg gait of this walker as quoted for Goswami et al. (1998) (g = 9.8), to four
    decimals, just after heel strike: stance angle 0.2187, swing angle 0.3234, stance rate
    1.0918, swing rate 0.3772 rad, rad/s in magnitude (the signs follow each author's
    conventions); in ours (-0.2187, 0.3234, 1.0918, 0.3772)."""
    p = dict(CG, g=9.8)
    fp = cg_fixed_point(math.radians(3.0), CG_GUESS_3DEG, p)
    # The published values have four decimals: half a unit of the last one.
    np.testing.assert_allclose(fp["x"], [-0.2187, 0.3234, 1.0918, 0.3772], rtol=0, atol=0.5e-4)
    # A stable period-one gait.
    assert np.max(np.abs(fp["eigenvalues"])) < 1.0


# =============================================================================================
# The derivation in examples/compass_gait.py (sympy only: no compiler involved)
# =============================================================================================


def _load_example(name):
    spec = importlib.util.spec_from_file_location(f"example_{name}", ROOT / "examples" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def compass_example():
    return _load_example("compass_gait")


@pytest.fixture(scope="module")
def rimless_example():
    return _load_example("rimless_wheel")


def _user_code_lines(path):
    """Lines of the block between "# --- the model, as a user writes it" and the next rule,
    without blank lines, comments and docstrings."""
    src = path.read_text()
    start = src.index("# --- the model, as a user writes it")
    block = src[start:src.index("# ------------", start + 10)]
    doc = set()
    for node in ast.walk(ast.parse(block)):
        if isinstance(node, ast.FunctionDef) and ast.get_docstring(node):
            doc.update(range(node.body[0].lineno, node.body[0].end_lineno + 1))
    return sum(1 for i, line in enumerate(block.splitlines(), 1)
               if line.strip() and not line.strip().startswith("#") and i not in doc)


@pytest.mark.parametrize("script", ["compass_gait.py", "rimless_wheel.py"])
def test_a_new_model_takes_at_most_40_lines(script):
    # The promise of docs/symbolic_models.md: from nothing to the gait and its eigenvalues in <= 40 lines of user code
    # (the physics, the declaration, the fixed point); the examples mark that block.
    assert _user_code_lines(ROOT / "examples" / script) <= 40


def test_example_mechanics_equal_the_reference(compass_example):
    S = sp.symbols("st sw dst dsw m_h m a b g")
    M, forces, impact, energy = compass_example.walker_mechanics(*S)
    f_M, f_F, f_E = sp.lambdify(S, M), sp.lambdify(S, forces), sp.lambdify(S, energy)
    f_I = sp.lambdify(S, [impact[s] for s in S[:4]])
    rng = np.random.default_rng(3)
    p = dict(m_h=7.0, m=3.0, a=0.4, b=0.55, g=9.81)  # unequal a, b: every term shows
    for _ in range(10):
        x = rng.normal(size=4)
        args = (*x, p["m_h"], p["m"], p["a"], p["b"], p["g"])
        M_ref, bias = cg_mass_and_bias(x[:2], x[2:], p)
        # The same closed forms evaluated in two orders: rounding of O(100) terms.
        np.testing.assert_allclose(np.array(f_M(*args), float), M_ref, rtol=0, atol=1e-12)
        np.testing.assert_allclose(np.array(f_F(*args), float).ravel(), -bias, rtol=0, atol=1e-12)
        np.testing.assert_allclose(np.array(f_I(*args), float), cg_impact(x, p), rtol=0, atol=1e-12)
        assert f_E(*args) == pytest.approx(cg_energy(x, p), abs=1e-12)


# =============================================================================================
# The generated models (stridemap.symbolic: generated C++, compiled or loaded from the cache)
# =============================================================================================


def _symbolic():
    return pytest.importorskip("stridemap.symbolic", reason="stridemap.symbolic not available")


@pytest.fixture(scope="module")
def RimlessWheel(rimless_example):
    _symbolic()
    return rimless_example.rimless_wheel_model()


@pytest.fixture(scope="module")
def CompassGait(compass_example):
    _symbolic()
    return compass_example.compass_gait_model()


def _gait_3deg(CompassGait, slope_deg=3.0, z0=CG_GUESS_3DEG):
    model = CompassGait(gamma=math.radians(slope_deg))
    P = sm.ReturnMap(model, section="heel_strike", rtol=1e-12, atol=1e-12)
    return model, P, sm.fixed_point(P, z0, tol=1e-11)


@pytest.mark.parametrize("l, alpha, gamma, g", RIMLESS_CASES)
def test_rimless_wheel_fixed_point_is_the_closed_form(RimlessWheel, rimless_example, l, alpha, gamma, g):
    r = rimless_example.rolling_gait(RimlessWheel, l=l, alpha=alpha, gamma=gamma, g=g)
    # The stride integrates at rtol = atol = 1e-12 and the fixed point is solved to 1e-12;
    # the map contracts (multiplier cos(2 alpha)^2 < 1), so the error of omega* is
    # ~1e-12 / (1 - cos(2 alpha)^2) <= 1e-11: 1e-10 is the required agreement, with a margin.
    assert r["omega"] == pytest.approx(rimless_fixed_point(l, alpha, gamma, g), abs=1e-10)
    # The multiplier: the library's variational equations (and saltation at the collision)
    # against d omega_{n+1} / d omega_n of the closed-form speed map; integration error ~1e-10.
    assert r["multiplier"] == pytest.approx(rimless_speed_map_derivative(r["omega"], l, alpha, gamma, g), abs=1e-8)
    # The period against the quadrature of the energy integral (quad at epsrel 1e-13).
    assert r["period"] == pytest.approx(rimless_period(r["omega"], l, alpha, gamma, g), abs=1e-9)


def test_rimless_wheel_example_runs(tmp_path):
    _symbolic()
    out = _run_example("rimless_wheel.py", "--json", cwd=tmp_path)
    rows = json.loads(out)["gaits"]
    assert len(rows) == 3
    for r in rows:
        # The example prints the library's omega* beside the closed form (same bound as above).
        assert r["omega"] == pytest.approx(r["closed_form_omega"], abs=1e-10)
        assert r["multiplier"] == pytest.approx(r["closed_form_multiplier"], abs=1e-8)


def test_compass_gait_vector_field_equals_the_reference(CompassGait):
    model = CompassGait(gamma=math.radians(3.0))
    p = model.initial_p()
    rng = np.random.default_rng(11)
    for name in ("legs_behind", "legs_ahead"):
        for _ in range(5):
            x = rng.normal(size=4)
            # Generated C++ against the hand-written Goswami matrices: rounding of a 2 x 2 solve.
            np.testing.assert_allclose(model.vector_field(model.phase_index(name), x, p), cg_rhs(0.0, x, CG),
                                       rtol=0, atol=1e-12)


def test_compass_gait_3deg_against_the_scipy_stride(CompassGait):
    _, P, fp = _gait_3deg(CompassGait)
    ref = cg_fixed_point(math.radians(3.0), CG_GUESS_3DEG)
    # Both strides integrate at rtol = atol = 1e-12 (DOP853 each), both fixed points are
    # solved to <= 1e-11; the fixed point's error is amplified by |(I - DP)^-1| ~ 2.5: 1e-8
    # leaves two orders over that noise.
    np.testing.assert_allclose(fp.z, ref["z"], rtol=0, atol=1e-8)
    assert fp.period == pytest.approx(ref["times"][0], abs=1e-9)
    # Eigenvalues: the library's exact DP (variational equations and saltation) against
    # central differences of the scipy map (h = 1e-6: rounding 1e-12 / 1e-6 = 1e-6 per entry).
    ev = np.linalg.eigvals(fp.jacobian)
    ev = ev[np.argsort(-np.abs(ev))]
    for e in ref["eigenvalues"]:
        assert np.min(np.abs(ev - e)) < 1e-5, (ev, ref["eigenvalues"])
    # A stable period-one gait (Goswami et al. 1998 at 3 deg).
    assert np.max(np.abs(ev)) < 1.0


def test_compass_gait_derivatives_pass_the_factory(CompassGait):
    sy = _symbolic()
    model, P, fp = _gait_3deg(CompassGait)
    gamma = math.radians(3.0)
    x_post = cg_lift(fp.z, gamma)
    x_pre = cg_step(x_post, gamma)[2]
    rng = np.random.default_rng(5)
    off = [x + 0.05 * rng.normal(size=4) for x in (x_post, x_pre)]
    # The derivative factory (central differences, its default bounds: see check_derivatives):
    # vector fields, energy, guard gradients and rates, the heel-strike reset, the lift and
    # projection, and the return map's DP and dP/dalpha, at the gait and off it. It raises
    # DerivativeError naming the first piece out of bounds.
    report = sy.check_derivatives(model, {"legs_behind": [x_post, off[0]], "legs_ahead": [x_pre, off[1]]},
                                  sections={"heel_strike": [fp.z, fp.z + np.array([0.01, -0.02, 0.03])]})
    checked = " ".join(report)
    for piece in ("legs_behind", "legs_ahead", "heel_strike", "legs_pass", "fell"):
        assert piece in checked, sorted(report)
    assert all(err <= bound for err, bound in report.values())


def _run_example(script, *args, cwd):
    # stridemap importable in the child from wherever this process imports it (the
    # installed wheel in CI, the source tree in a development set-up)
    env = dict(os.environ, MPLBACKEND="Agg")
    where = str(pathlib.Path(sm.__file__).resolve().parent.parent)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (where, env.get("PYTHONPATH", "")) if p)
    run = subprocess.run([sys.executable, str(ROOT / "examples" / script), *args], capture_output=True,
                         text=True, cwd=cwd, env=env, timeout=600)
    assert run.returncode == 0, run.stdout + run.stderr
    return run.stdout


def test_compass_gait_example_json_matches_the_reference(tmp_path):
    _symbolic()
    out = json.loads(_run_example("compass_gait.py", "--json", cwd=tmp_path))
    assert set(out["conventions"]) >= {"theta_st", "theta_sw", "theta_st_dot", "theta_sw_dot"}
    gaits = {g["slope_deg"]: g for g in out["gaits"]}
    assert sorted(gaits) == [1.0, 3.0, 5.0]
    refs = {}
    for path in ((3.0, 2.0, 1.0), (3.0, 4.0, 5.0)):  # the reference walks the slopes from 3 deg
        z = CG_GUESS_3DEG
        for deg in path:
            refs[deg] = cg_fixed_point(math.radians(deg), z)
            z = refs[deg]["z"]
    for deg, g in gaits.items():
        ref = refs[deg]
        fp = g["fixed_point"]
        x = [fp["theta_st"], fp["theta_sw"], fp["theta_st_dot"], fp["theta_sw_dot"]]
        # Tolerances as in test_compass_gait_3deg_against_the_scipy_stride (JSON keeps 17 digits).
        np.testing.assert_allclose(x, ref["x"], rtol=0, atol=1e-8)
        assert g["period"] == pytest.approx(ref["times"][0], abs=1e-9)
        assert g["step_length"] == pytest.approx(ref["step_lengths"][0], abs=1e-8)
        ev = np.array([e["re"] + 1j * e["im"] for e in g["eigenvalues"]])
        for e in ref["eigenvalues"]:
            assert np.min(np.abs(ev - e)) < 1e-5
        assert g["spectral_radius"] == pytest.approx(np.max(np.abs(ev)), abs=1e-15)
    # Stable at 1 and 3 deg, past the period doubling at 5 deg (an eigenvalue below -1).
    assert gaits[1.0]["spectral_radius"] < 1 and gaits[3.0]["spectral_radius"] < 1
    assert min(e["re"] for e in gaits[5.0]["eigenvalues"] if abs(e["im"]) < 1e-12) < -1


def _library_period_doubling(CompassGait, lo=3.0, hi=6.0, step=0.25):
    """A loop of fixed-point solves in the slope (each from the last), then brentq on the
    slope where the most negative real eigenvalue of the exact DP crosses -1."""
    z = np.array(CG_GUESS_3DEG)

    def smallest_real_plus_one(deg, z0):
        _, _, fp = _gait_3deg(CompassGait, deg, z0)
        e = np.linalg.eigvals(fp.jacobian)
        real = e[np.abs(e.imag) < 1e-12].real
        return (real.min() + 1.0 if real.size else 1.0), fp.z

    previous = None
    for deg in np.arange(lo, hi + 1e-9, step):
        f, z = smallest_real_plus_one(deg, z)
        if previous is not None and previous[1] > 0 >= f:
            z_lo = previous[2]
            state = {"z": z_lo}

            def f_of(d):
                v, state["z"] = smallest_real_plus_one(d, state["z"])
                return v
            return brentq(f_of, previous[0], deg, xtol=1e-7)
        previous = (deg, f, z)
    raise AssertionError("no eigenvalue crossed -1 on the slopes scanned")


def _period_two_newton(P, z, steps=300, tol=1e-12):
    """The period-2 orbit reached by iterating the stride map (it attracts just past the
    flip), polished by Newton on P(P(z)) - z with the library's exact Jacobians."""
    for _ in range(steps):
        z = P(z)
    for _ in range(20):
        z1, J0 = P.jacobian(z)
        z2, J1 = P.jacobian(z1)
        r = z2 - z
        if np.max(np.abs(r)) < tol:
            break
        z = z - np.linalg.solve(J1 @ J0 - np.eye(len(z)), r)
    return z, z1, J1 @ J0


def test_compass_gait_period_doubling_and_the_period_two_gait(CompassGait):
    slope = _library_period_doubling(CompassGait)
    ref = cg_period_doubling_slope()
    # Both crossings are located to 1e-7 deg; the eigenvalue moves ~1 per deg there and
    # the reference's central-difference eigenvalue is good to ~1e-6: 1e-4 deg.
    assert slope == pytest.approx(ref, abs=1e-4)
    # Past the flip the period-one gait is unstable and a period-two gait (a long and a
    # short step alternating) attracts.
    deg = 4.6
    model = CompassGait(gamma=math.radians(deg))
    P = sm.ReturnMap(model, section="heel_strike", rtol=1e-12, atol=1e-12)
    z_one = sm.fixed_point(P, CG_GUESS_3DEG, tol=1e-11).z
    z0, z1, J2 = _period_two_newton(P, z_one + 1e-3)
    assert np.max(np.abs(z0 - z1)) > 1e-2  # two distinct post-impact states
    assert np.max(np.abs(np.linalg.eigvals(J2))) < 1.0
    # Against the scipy reference's period-two fixed point (tolerances of the 3 deg test).
    ref2 = cg_fixed_point(math.radians(deg), z0, period=2)
    np.testing.assert_allclose(ref2["z"], z0, rtol=0, atol=1e-8)
    ev = np.linalg.eigvals(J2)
    for e in ref2["eigenvalues"]:
        assert np.min(np.abs(ev - e)) < 1e-5
