"""The Scout II bounding model (seed 003, Liu & Poulakakis, section II; Table I)
declared symbolically.

The same model as the hand-written one (cpp/include/stridemap/models/bounding.hpp,
python/stridemap/models/bounding.py), piece by piece:

- state (x, y, theta, xd, yd, thetad): CoM position, torso pitch (nose up > 0) and
  their rates;
- parameters (Table I, g = 9.81): mass 20.865 kg, inertia 1.39 kg m^2, hip_to_com
  L = 0.276 m, leg_length l0 = 0.323 m, stiffness k = 7040 N/m, gravity 9.81 m/s^2;
- internal slots touchdown_anterior, touchdown_posterior (the touchdown angles the
  policy writes, rad from the vertical, toe ahead positive), torque_anterior,
  torque_posterior (hip torques, N m, torso on leg, counter-clockwise positive),
  toe_anterior, toe_posterior (toe x positions, written at touchdown), had_anterior,
  had_posterior (1 once the leg has had a stance in this stride);
- hips H_i = (x + s L cos(theta), y + s L sin(theta)), s = +1 anterior, -1 posterior;
- phases flight (ballistic; closed form in the hand-written model, integrated
  numerically here), stance_anterior, stance_posterior, double_stance: a stance leg
  with d = H - T, l = |d|, u = d / l, n = (-u_y, u_x) pushes the torso at its hip with
  F = k (l0 - l) u + (tau / l) n and turns it with -tau:
  m xdd = sum F_x, m ydd = sum F_y - m g, J thetadd = sum [(H - C) x F - tau];
- guards (all + to -, seed eqs 2-5): touchdown_i h = H_i,y - l0 cos(gamma_i), which
  places the toe at H_i,x + l0 sin(gamma_i) and sets had_i; liftoff_i
  h = l0 - |H_i - T_i|; every contact change between the four phases; apex (a marker in
  flight) h = yd; the failures hip_anterior_ground, hip_posterior_ground
  (h = y +- L sin(theta)) and com_ground (h = y) in every phase;
- sections: anterior_touchdown (seed eqs 12-15), z = (y, theta, xd, yd, thetad) at the
  anterior touchdown from flight, lift with the anterior toe at x = 0:
  x = -L cos(theta) - sqrt(l0^2 - (y + L sin(theta))^2); apex, z = (y, theta, xd,
  thetad) at the top of the flight after both stances; the two factors of the map
  (seed eq. 23), anterior_touchdown_to_posterior_liftoff and
  posterior_liftoff_to_anterior_touchdown;
- traits: the gait parameters (touchdown_anterior, touchdown_posterior), the seed
  gaits at 1.2 m/s of the hand-written model, its trivial eigenvalues and symmetry
  (seed eq. 16) and the nominal gait "bounding without double stance".
"""
import numpy as np
import sympy as sp

from stridemap import symbolic as sy

#: Phases in the hand-written model's order, by the legs on the ground (anterior, posterior).
PHASES = {(False, False): "flight", (True, False): "stance_anterior", (False, True): "stance_posterior",
          (True, True): "double_stance"}
LEGS = ("anterior", "posterior")
SIGN = {"anterior": +1, "posterior": -1}

#: Two seed gaits of the hand-written model (python/stridemap/models/bounding.py), rows
#: (xd, gamma_a, gamma_p, z on anterior_touchdown).
SEEDS = (
    (1.2, 0.20, 0.26002687687946846, (0.3229089450775241, -0.023, 1.2, -0.04815599393093451, -4.685398080863915)),
    (1.2, 0.165, 0.26, (0.3203568696697252, -0.006317943673201115, 1.2, -0.008450241351349754, -7.334586685190416)),
)
TABLE_I = (20.865, 1.39, 0.276, 0.323, 7040.0, 9.81)


def declare(name="SymbolicBounding"):
    """The bounding model's :class:`~stridemap.symbolic.ModelBuilder` (not yet built)."""
    b = sy.ModelBuilder(name)
    x, y, th, xd, yd, thd = b.states(("x", "m"), ("y", "m"), ("theta", "rad"), ("xd", "m/s"), ("yd", "m/s"),
                                     ("thetad", "rad/s"))
    m, J, L, l0, k, g = b.parameters(("mass", 20.865, "kg"), ("inertia", 1.39, "kg m^2"),
                                     ("hip_to_com", 0.276, "m"), ("leg_length", 0.323, "m"),
                                     ("stiffness", 7040.0, "N/m"), ("gravity", 9.81, "m/s^2"))
    ga, gp, ta, tp, toe_a, toe_p, had_a, had_p = b.internal(
        ("touchdown_anterior", 0.0), ("touchdown_posterior", 0.0), ("torque_anterior", 0.0),
        ("torque_posterior", 0.0), ("toe_anterior", 0.0), ("toe_posterior", 0.0), ("had_anterior", 0.0),
        ("had_posterior", 0.0))
    gamma, tau, toe, had = dict(anterior=ga, posterior=gp), dict(anterior=ta, posterior=tp), \
        dict(anterior=toe_a, posterior=toe_p), dict(anterior=had_a, posterior=had_p)

    def hip(leg):
        s = SIGN[leg]
        return x + s * L * sp.cos(th), y + s * L * sp.sin(th)

    def leg_vector(leg):  # d = H - T
        hx, hy = hip(leg)
        return hx - toe[leg], hy

    def force_and_moment(leg):
        """F = k (l0 - l) u + (tau / l) n on the torso at the hip; M = (H - C) x F - tau."""
        dx, dy = leg_vector(leg)
        l = sp.sqrt(dx ** 2 + dy ** 2)
        ux, uy = dx / l, dy / l
        fx = k * (l0 - l) * ux - tau[leg] / l * uy
        fy = k * (l0 - l) * uy + tau[leg] / l * ux
        s = SIGN[leg]
        rx, ry = s * L * sp.cos(th), s * L * sp.sin(th)
        return fx, fy, rx * fy - ry * fx - tau[leg]

    for (on_a, on_p), phase in PHASES.items():
        Fx = Fy = M = 0
        for leg, on in zip(LEGS, (on_a, on_p)):
            if on:
                fx, fy, mo = force_and_moment(leg)
                Fx, Fy, M = Fx + fx, Fy + fy, M + mo
        b.phase(phase, {x: xd, y: yd, th: thd, xd: Fx / m, yd: Fy / m - g, thd: M / J})

    # Guards in the hand-written order: touchdowns, liftoffs, apex, failures.
    contacts = list(PHASES)
    for leg_i, leg in enumerate(LEGS):  # touchdown of a leg in the air, from every phase
        hx, hy = hip(leg)
        for on in contacts:
            if on[leg_i]:
                continue
            after = tuple(True if j == leg_i else c for j, c in enumerate(on))
            b.guard(f"touchdown_{leg}", phase=PHASES[on], to=PHASES[after],
                    expr=hy - l0 * sp.cos(gamma[leg]), direction=-1,
                    reset={toe[leg]: hx + l0 * sp.sin(gamma[leg]), had[leg]: 1})
    for leg_i, leg in enumerate(LEGS):  # liftoff of a leg on the ground, from every phase
        dx, dy = leg_vector(leg)
        for on in contacts:
            if not on[leg_i]:
                continue
            after = tuple(False if j == leg_i else c for j, c in enumerate(on))
            b.guard(f"liftoff_{leg}", phase=PHASES[on], to=PHASES[after],
                    expr=l0 - sp.sqrt(dx ** 2 + dy ** 2), direction=-1)
    b.guard("apex", phase="flight", to="flight", expr=yd, direction=-1, marker=True)
    for phase in PHASES.values():
        b.failure("hip_anterior_ground", phase=phase, expr=y + L * sp.sin(th), direction=-1, status="fall")
        b.failure("hip_posterior_ground", phase=phase, expr=y - L * sp.sin(th), direction=-1, status="fall")
        b.failure("com_ground", phase=phase, expr=y, direction=-1, status="fall")

    # Sections (hand-written order). The anterior touchdown lift (seed eq. 13) puts the
    # anterior toe at x = 0 with the leg at rest length: valid for 0 < y + L sin(theta) < l0.
    hy_a = y + L * sp.sin(th)
    touchdown_lift = {x: -L * sp.cos(th) - sp.sqrt(l0 ** 2 - hy_a ** 2), y: y, th: th, xd: xd, yd: yd, thd: thd,
                      toe_a: 0, had_a: 1, had_p: 0}
    z5 = [y, th, xd, yd, thd]
    b.section("anterior_touchdown", after=("touchdown_anterior", "flight"), coordinates=z5,
              lift=touchdown_lift, domain=[hy_a > 0, hy_a < l0])
    half = sp.Rational(1, 2)
    b.section("apex", after="apex", coordinates=[y, th, xd, thd],
              when=sp.And(had_a > half, had_p > half),
              lift={x: 0, y: y, th: th, xd: xd, yd: 0, thd: thd, had_a: 0, had_p: 0})
    b.section("anterior_touchdown_to_posterior_liftoff", after=("touchdown_anterior", "flight"),
              until=("liftoff_posterior", "stance_posterior"), coordinates=z5, lift=touchdown_lift,
              domain=[hy_a > 0, hy_a < l0])
    b.section("posterior_liftoff_to_anterior_touchdown", after=("liftoff_posterior", "stance_posterior"),
              until=("touchdown_anterior", "flight"), coordinates=z5,
              lift={x: 0, y: y, th: th, xd: xd, yd: yd, thd: thd, had_a: 0, had_p: 1})

    b.traits(default_section="anterior_touchdown", sections=("anterior_touchdown", "apex"), forward_speed="xd",
             gait_parameters=("touchdown_anterior", "touchdown_posterior"),
             seeds=[dict(speed=v, gait_parameters=(a, p), z=z, parameters=TABLE_I) for v, a, p, z in SEEDS],
             trivial_eigenvalues={"anterior_touchdown": (1.0, 0.0), "apex": (1.0,)},
             # seed 003, eq. 16: G = diag(1, -1, 1, -1, 1) maps the posterior-liftoff state of a
             # symmetric gait to its anterior-touchdown state
             symmetry=(np.array([1.0, -1.0, 1.0, -1.0, 1.0]), "liftoff_posterior", "anterior_touchdown",
                       slice(1, None)),
             # seed 003 (section II): "bounding without double stance phase"
             nominal_phases=[("stance_anterior", "flight", "stance_posterior", "flight")])
    return b


def build(name="SymbolicBounding"):
    """The generated bounding model class (compiled, or loaded from the cache)."""
    return declare(name).build()
