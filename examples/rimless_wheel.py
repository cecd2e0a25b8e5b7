"""The rimless wheel as a symbolic user model: its rolling gait against the closed form.

McGeer (1990), Coleman (1998), Tedrake's *Underactuated Robotics* (ch. "Simple models of
walking and running"): a point mass at the hub of spokes of length l, 2 alpha apart,
rolling down a slope gamma. theta is the stance spoke's angle from the upward vertical,
positive downhill (rad), omega its rate (rad/s): theta'' = (g/l) sin(theta). The next
spoke lands at theta = gamma + alpha; the collision keeps the angular momentum about the
landing foot, omega+ = cos(2 alpha) omega-, and the new stance spoke starts at
theta = gamma - alpha. The section is the state just after a collision, z = (omega).
The rolling fixed point is omega* = cot(2 alpha) sqrt(4 (g/l) sin(alpha) sin(gamma)) and its
multiplier cos(2 alpha)^2.

Run::

    python examples/rimless_wheel.py [--json]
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


# --- the model, as a user writes it -----------------------------------------------------------
def rimless_wheel_model():
    m = sy.ModelBuilder("RimlessWheel")
    th, w = m.states(("theta", "rad"), ("omega", "rad/s"))
    l, alpha, gamma, g = m.parameters(("l", 1.0, "m", "positive"), ("alpha", sp.pi / 8, "rad", (0, sp.pi / 2)),
                                      ("gamma", 0.08, "rad", (-sp.pi / 2, sp.pi / 2)), ("g", 9.81, "m/s^2", "positive"))
    m.phase("roll", {th: w, w: g / l * sp.sin(th)})
    m.guard("collision", phase="roll", to="roll", expr=th - (gamma + alpha), direction=+1,
            reset={th: th - 2 * alpha, w: sp.cos(2 * alpha) * w})
    m.failure("stalled", phase="roll", expr=w, direction=-1, status="fell")
    m.section("collision", after="collision", coordinates=[w], lift={th: gamma - alpha, w: w})
    m.energy(l ** 2 * w ** 2 / 2 + g * l * sp.cos(th))  # per unit mass
    m.traits(forward_speed="omega", nominal_phases=[("roll",)], trivial_eigenvalues=(),
             seeds=[(1.0954, (), (1.0954,), (1.0, math.pi / 8, 0.08, 9.81))])
    return m.build()


def rolling_gait(RimlessWheel, **parameters):
    """The rolling fixed point, its multiplier and period for the given parameters."""
    model = RimlessWheel(**parameters)
    P = sm.ReturnMap(model, section="collision", rtol=1e-12, atol=1e-12)
    fp = sm.fixed_point(P, [2.0], tol=1e-12)
    return {"parameters": dict(zip(model.parameter_names, map(float, model.parameter_values))),
            "omega": float(fp.z[0]), "multiplier": float(fp.jacobian[0, 0]), "period": float(fp.period)}
# ----------------------------------------------------------------------------------------------


def closed_form(l, alpha, gamma, g):
    """omega* and the multiplier cos(2 alpha)^2 (module docstring)."""
    return math.sqrt(4 * g / l * math.sin(alpha) * math.sin(gamma)) / math.tan(2 * alpha), math.cos(2 * alpha) ** 2


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print the gaits as JSON")
    args = ap.parse_args(argv)
    if sy is None:
        print("stridemap.symbolic not available: this stridemap has no symbolic front end", file=sys.stderr)
        return 2
    RimlessWheel = rimless_wheel_model()
    rows = []
    for l, alpha, gamma in ((1.0, math.pi / 8, 0.08), (0.8, math.pi / 6, 0.25), (1.3, math.pi / 10, 0.04)):
        r = rolling_gait(RimlessWheel, l=l, alpha=alpha, gamma=gamma)
        r["closed_form_omega"], r["closed_form_multiplier"] = closed_form(l, alpha, gamma, 9.81)
        rows.append(r)
    if args.json:
        print(json.dumps({"model": "rimless wheel", "gaits": rows}, indent=2))
        return 0
    for r in rows:
        p = r["parameters"]
        print(f"l = {p['l']:.3f} m, alpha = {p['alpha']:.4f} rad, gamma = {p['gamma']:.3f} rad: "
              f"omega* = {r['omega']:.12f} rad/s (closed form {r['closed_form_omega']:.12f}), "
              f"multiplier {r['multiplier']:.10f} (cos(2 alpha)^2 = {r['closed_form_multiplier']:.10f}), "
              f"period {r['period']:.6f} s")
    return 0 if np.all([abs(r["omega"] - r["closed_form_omega"]) < 1e-9 for r in rows]) else 1


if __name__ == "__main__":
    raise SystemExit(main())
