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
import json
import math
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp
from scipy.optimize import root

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


#: Three rimless wheels: (l, alpha, gamma, g); the first is Tedrake's picture (8 spokes).
RIMLESS_CASES = [
    (1.0, math.pi / 8, 0.08, 9.81),
    (0.8, math.pi / 6, 0.12, 9.81),
    (1.3, math.pi / 10, 0.04, 9.81),
]

# =============================================================================================
# Reference 2: an independent scipy stride of the compass gait
# =============================================================================================

#: Goswami et al.'s walker (mass ratio m_H / m = 2, a = b), Drake's defaults but g = 9.81.
CG = dict(m_h=10.0, m=5.0, a=0.5, b=0.5, g=9.81)


def cg_mass_and_bias(q, qd, p):
    """M(q) and the bias C(q, q') q' + G(q) of Goswami et al. (1998, eq. 3), written by hand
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
    ground; the legs switch roles. Two angular momenta are conserved (Goswami et al. 1998,
    sec. 2.2): of the whole walker about the landing foot (the only impulse acts there),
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
CG_GUESS_3DEG = np.array([-0.32, -0.38, -1.1])


def cg_fixed_point(gamma, guess, p=CG, period=1):
    """The period-`period` fixed point of the stride map (scipy.optimize.root, hybr),
    its step times, step lengths and the eigenvalues of the central-difference Jacobian of
    the `period`-fold map (3 x 3, on the section)."""
    def P(z):
        for _ in range(period):
            z = cg_stride_map(z, gamma, p)
        return z
    sol = root(lambda z: P(z) - z, guess, method="hybr", options={"xtol": 1e-13})
    if not sol.success or np.max(np.abs(P(sol.x) - sol.x)) > 1e-10:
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
