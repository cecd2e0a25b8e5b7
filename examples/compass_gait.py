"""The compass-gait walker as a symbolic user model: its passive gaits down slopes of 1, 3, 5 deg.

The walker of Goswami, Thuilot & Espiau (1998, "A study of the passive gait of a
compass-like biped robot", IJRR 17(12)) and of Drake's ``examples/compass_gait``: two
straight legs of length l = a + b joined at the hip, a point mass m_H at the hip and one
m on each leg, a from its foot; no knees, no feet, walking down a slope gamma.

Conventions (written once here and in docs/symbolic_models.md):
* theta_st, theta_sw: the stance and swing legs' angles, each the angle of the leg's
  foot-to-hip direction from the upward vertical, positive when the hip is downhill of
  that foot (rad); theta_st_dot, theta_sw_dot their rates (rad/s). The angles are
  absolute, as in Goswami et al. (their (theta_ns, theta_s) is ours in the other order).
* The swing foot is on the slope where the legs are together (mid-stance; the foot passes
  through the ground, as in the paper) and at heel strike, theta_st + theta_sw = 2 gamma
  with theta_st > theta_sw. A step is two phases: ``legs_behind`` until the legs pass each
  other (theta_sw = theta_st), ``legs_ahead`` until the heel strike; so the heel-strike
  guard is watched only once the step is long enough.
* Heel strike: the swing foot lands without slip or bounce, the legs switch; the angular
  momentum of the walker about the landing foot and that of the leaving leg about the hip
  are conserved (as in Goswami et al.).
* The section is the state just after a heel strike, z = (theta_st, theta_st_dot,
  theta_sw_dot), theta_sw = 2 gamma - theta_st; the step length is the chord between the
  feet, 2 l sin((theta_sw - theta_st) / 2), and the period the time of one step.

Run::

    python examples/compass_gait.py            # a table
    python examples/compass_gait.py --json     # the same as JSON
"""
import argparse
import json
import math
import sys

import numpy as np
import sympy as sp

import stridemap as sm

try:
    from stridemap import symbolic as sy
except ImportError:  # a stridemap without the symbolic front end
    sy = None

#: Post-impact fixed point at 3 deg (z = theta_st, theta_st_dot, theta_sw_dot): the seed.
SEED_3DEG = (-0.2187, 1.0924, 0.3774)

CONVENTIONS = {
    "theta_st": "stance leg angle, rad: foot-to-hip direction from the upward vertical, + when the hip is downhill",
    "theta_sw": "swing leg angle, rad, measured as theta_st (theta_sw = 2 gamma - theta_st just after heel strike)",
    "theta_st_dot": "rate of theta_st, rad/s",
    "theta_sw_dot": "rate of theta_sw, rad/s",
    "state": "just after the heel strike (legs switched: the stance leg is the one that just landed)",
    "step_length": "chord between the feet at heel strike, 2 l sin((theta_sw - theta_st) / 2), m",
    "period": "time of one step, s",
    "eigenvalues": "of the Jacobian of the step-to-step map on z = (theta_st, theta_st_dot, theta_sw_dot)",
}


# --- the model, as a user writes it (40 lines from nothing to the gait and its eigenvalues) -----
def walker_mechanics(st, sw, dst, dsw, m_h, m, a, b, g):
    """M(q), the generalised forces (Lagrange's equations M q'' = forces), the heel-strike reset
    and the energy, derived from the three point masses."""
    q, u, l = sp.Matrix([st, sw]), sp.Matrix([dst, dsw]), a + b
    unit = lambda th: sp.Matrix([sp.sin(th), sp.cos(th)])  # foot-to-hip direction
    cross = lambda r, v: r[0] * v[1] - r[1] * v[0]

    def masses(q, u):  # (mass, position, velocity), stance foot at the origin; and the swing foot
        hip = l * unit(q[0])
        r = [(m, a * unit(q[0])), (m_h, hip), (m, hip - b * unit(q[1]))]
        return [(mi, ri, ri.jacobian(q) * u) for mi, ri in r], hip - l * unit(q[1])

    pts, foot = masses(q, u)
    T, V = sum(mi * v.dot(v) / 2 for mi, _, v in pts), sum(mi * g * r[1] for mi, r, _ in pts)
    M = sp.hessian(T, u).applyfunc(sp.trigsimp)
    forces = (sp.Matrix([T - V]).jacobian(q).T - (M * u).jacobian(q) * u).applyfunc(sp.trigsimp)
    # Heel strike: q+ = (theta_sw, theta_st); the rates u+ conserve the angular momentum of all
    # about the landing foot and of the leaving leg (stance leg before, swing leg after) about the hip.
    up = sp.Matrix(sp.symbols("u_st u_sw"))
    post, _ = masses(sp.Matrix([sw, st]), up)
    laws = [sum(mi * cross(r, v) for mi, r, v in post) - sum(mi * cross(r - foot, v) for mi, r, v in pts),
            m * cross(post[2][1] - post[1][1], post[2][2]) - m * cross(pts[0][1] - pts[1][1], pts[0][2])]
    sol = sp.Matrix.LUsolve(*sp.linear_eq_to_matrix([sp.trigsimp(sp.expand(e)) for e in laws], list(up)))
    return M, forces, {st: sw, sw: st, dst: sol[0], dsw: sol[1]}, T + V


def compass_gait_model():
    mb = sy.ModelBuilder("CompassGait")
    st, sw, dst, dsw = mb.states(("theta_st", "rad"), ("theta_sw", "rad"),
                                 ("theta_st_dot", "rad/s"), ("theta_sw_dot", "rad/s"))
    m_h, m, a, b, gamma, g = mb.parameters(
        ("m_h", 10.0, "kg", "positive"), ("m", 5.0, "kg", "positive"), ("a", 0.5, "m", "positive"),
        ("b", 0.5, "m", "positive"), ("gamma", sp.pi / 60, "rad", (-0.5, 0.5)), ("g", 9.81, "m/s^2", "positive"))
    M, forces, impact, energy = walker_mechanics(st, sw, dst, dsw, m_h, m, a, b, g)
    for phase in ("legs_behind", "legs_ahead"):
        mb.mechanical_phase(phase, q=[st, sw], qd=[dst, dsw], M=M, forces=forces)
    mb.guard("legs_pass", phase="legs_behind", to="legs_ahead", expr=sw - st, direction=-1)
    mb.guard("heel_strike", phase="legs_ahead", to="legs_behind", expr=2 * gamma - st - sw, direction=-1, reset=impact)
    mb.failure("fell", phase=["legs_behind", "legs_ahead"], expr=sp.cos(st), direction=-1, status="fell")
    mb.section("heel_strike", after="heel_strike", coordinates=[st, dst, dsw],
               lift={st: st, sw: 2 * gamma - st, dst: dst, dsw: dsw})
    mb.energy(energy)
    mb.traits(forward_speed="theta_st_dot", nominal_phases=[("legs_behind", "legs_ahead")], trivial_eigenvalues=())
    return mb.build()


def passive_gait(CompassGait, slope_deg, z0):
    """The walker at ``slope_deg``, its period-one fixed point from the guess ``z0`` and the eigenvalues."""
    P = sm.ReturnMap(CompassGait(gamma=math.radians(slope_deg)), section="heel_strike", rtol=1e-12, atol=1e-12)
    fp = sm.fixed_point(P, z0, tol=1e-11)
    return P.model, fp, np.linalg.eigvals(fp.jacobian)
# ----------------------------------------------------------------------------------------------


def gait(CompassGait, slope_deg, z0):
    """The period-one gait at ``slope_deg`` from the guess ``z0``: a dict of its numbers."""
    model, fp, eig = passive_gait(CompassGait, slope_deg, z0)
    st, dst, dsw = fp.z
    sw = 2 * math.radians(slope_deg) - st
    eig = eig[np.argsort(-np.abs(eig))]
    par = dict(zip(model.parameter_names, model.parameter_values))
    return {"slope_deg": slope_deg, "gamma": math.radians(slope_deg),
            "fixed_point": {"theta_st": st, "theta_sw": sw, "theta_st_dot": dst, "theta_sw_dot": dsw},
            "period": fp.period, "step_length": 2 * (par["a"] + par["b"]) * math.sin((sw - st) / 2),
            "eigenvalues": [{"re": float(e.real), "im": float(e.imag)} for e in eig],
            "spectral_radius": float(np.max(np.abs(eig))), "residual": fp.residual, "z": list(fp.z)}


def gaits(slopes, step=0.5):
    """The gaits at ``slopes`` (deg), each reached from the 3 deg seed by steps of at most
    ``step`` deg in the slope (the last gait the next guess)."""
    CompassGait = compass_gait_model()
    out = []
    for target in slopes:
        here, z = 3.0, np.array(SEED_3DEG)
        n = max(1, math.ceil(abs(target - here) / step))
        for k in range(1, n + 1):
            z = np.array(gait(CompassGait, here + (target - here) * k / n, z)["z"])
        out.append(gait(CompassGait, target, z))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print the gaits as JSON")
    ap.add_argument("--slopes", type=float, nargs="+", default=[1.0, 3.0, 5.0], help="slopes, deg")
    args = ap.parse_args(argv)
    if sy is None:
        print("stridemap.symbolic not available: this stridemap has no symbolic front end", file=sys.stderr)
        return 2
    result = gaits(args.slopes)
    if args.json:
        print(json.dumps({"model": "compass gait (Goswami, Thuilot & Espiau 1998)",
                          "parameters": {"m_h": 10.0, "m": 5.0, "a": 0.5, "b": 0.5, "g": 9.81},
                          "conventions": CONVENTIONS, "gaits": result}, indent=2))
        return 0
    for r in result:
        fp = r["fixed_point"]
        ev = ", ".join(f"{e['re']:+.4f}{e['im']:+.4f}j" for e in r["eigenvalues"])
        print(f"slope {r['slope_deg']:.2f} deg: theta_st = {fp['theta_st']:+.5f} rad, theta_sw = {fp['theta_sw']:+.5f} rad, "
              f"rates = ({fp['theta_st_dot']:+.5f}, {fp['theta_sw_dot']:+.5f}) rad/s, period = {r['period']:.5f} s, "
              f"step = {r['step_length']:.5f} m, eigenvalues [{ev}]")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
