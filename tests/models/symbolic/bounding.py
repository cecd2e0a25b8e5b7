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
- phases flight (ballistic: in closed form in both, the generator recognises its
  constant accelerations), stance_anterior, stance_posterior, double_stance: a stance leg
  with d = H - T, l = |d|, u = d / l, n = (-u_y, u_x) pushes the torso at its hip with
  F = k (l0 - l) u + (tau / l) n and turns it with -tau:
  m xdd = sum F_x, m ydd = sum F_y - m g, J thetadd = sum [(H - C) x F - tau];
- guards (all + to -, seed eqs 2-5): touchdown_i h = H_i,y - l0 cos(gamma_i), which
  places the toe at H_i,x + l0 sin(gamma_i) and sets had_i; liftoff_i
  h = l0 - |H_i - T_i|; every contact change between the four phases; apex (a marker in
  flight) h = yd; the failures hip_anterior_ground, hip_posterior_ground
  (h = y +- L sin(theta)) and com_ground (h = y) in every phase;
- sections: anterior_touchdown (seed eqs 12-15), z = (y, theta, xd, yd, thetad) just
  after the anterior touchdown, lift with the anterior toe at x = 0:
  x = -L cos(theta) - sqrt(l0^2 - (y + L sin(theta))^2); apex, z = (y, theta, xd,
  thetad) at the top of the flight after both stances. (The hand-written model also
  has the two factors of the map, seed eq. 23, sections from one event to another;
  a symbolic section starts after a guard and ends at its next firing, so they are
  not declared. Its anterior_touchdown section ends only at a touchdown from flight,
  this one at any anterior touchdown: the same strides unless the anterior leg lands
  during a posterior stance.)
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
    m, J, L, l0, k, g = b.parameters(("mass", 20.865, "kg", "positive"), ("inertia", 1.39, "kg m^2", "positive"),
                                     ("hip_to_com", 0.276, "m", "positive"), ("leg_length", 0.323, "m", "positive"),
                                     ("stiffness", 7040.0, "N/m", "positive"), ("gravity", 9.81, "m/s^2", "positive"))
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
        b.phase(phase, {x: xd, y: yd, th: thd, xd: Fx / m, yd: Fy / m - g, thd: M / J},
                timeout="no_touchdown" if phase == "flight" else "no_liftoff")

    # Guards in the hand-written order: touchdowns, liftoffs, apex, failures; each watched
    # in every phase where its leg is in the air (touchdown) or on the ground (liftoff).
    def contact_change(leg_i, down):
        """{phase before: phase after} for leg leg_i touching down (down) or lifting off."""
        out = {}
        for on, phase in PHASES.items():
            if on[leg_i] != down:
                after = tuple(down if j == leg_i else c for j, c in enumerate(on))
                out[phase] = PHASES[after]
        return out

    for leg_i, leg in enumerate(LEGS):
        hx, hy = hip(leg)
        to = contact_change(leg_i, True)
        b.guard(f"touchdown_{leg}", phase=list(to), to=to, expr=hy - l0 * sp.cos(gamma[leg]), direction=-1,
                reset={toe[leg]: hx + l0 * sp.sin(gamma[leg]), had[leg]: 1})
    for leg_i, leg in enumerate(LEGS):
        dx, dy = leg_vector(leg)
        to = contact_change(leg_i, False)
        b.guard(f"liftoff_{leg}", phase=list(to), to=to, expr=l0 - sp.sqrt(dx ** 2 + dy ** 2), direction=-1)
    b.guard("apex", phase="flight", expr=yd, direction=-1)  # a marker: no reset, stays in flight
    every = list(PHASES.values())
    b.failure("hip_anterior_ground", phase=every, expr=y + L * sp.sin(th), direction=-1, status="fell")
    b.failure("hip_posterior_ground", phase=every, expr=y - L * sp.sin(th), direction=-1, status="fell")
    b.failure("com_ground", phase=every, expr=y, direction=-1, status="fell")

    # Sections. anterior_touchdown (seed eqs 12-15): the lift (eq. 13) puts the anterior
    # toe at x = 0 with the leg at rest length, for 0 < y + L sin(theta) < l0.
    hy_a = y + L * sp.sin(th)
    b.section("anterior_touchdown", after="touchdown_anterior", coordinates=[y, th, xd, yd, thd],
              lift={x: -L * sp.cos(th) - sp.sqrt(l0 ** 2 - hy_a ** 2), y: y, th: th, xd: xd, yd: yd, thd: thd,
                    toe_a: 0, had_a: 1, had_p: 0},
              domain=[hy_a, l0 - hy_a])
    # apex after both stances (had_* are 0 or 1: the product is 1 only when both are)
    b.section("apex", after="apex", coordinates=[y, th, xd, thd], when=had_a * had_p - sp.Rational(1, 2),
              lift={x: 0, y: y, th: th, xd: xd, yd: 0, thd: thd, had_a: 0, had_p: 0})

    kinetic = m * (xd ** 2 + yd ** 2) / 2 + J * thd ** 2 / 2 + m * g * y

    def spring(leg):
        dx, dy = leg_vector(leg)
        return k * (l0 - sp.sqrt(dx ** 2 + dy ** 2)) ** 2 / 2

    b.energy({phase: kinetic + sum((spring(leg) for leg, on in zip(LEGS, legs) if on), sp.Integer(0))
              for legs, phase in PHASES.items()})

    b.traits(default_section="anterior_touchdown", sections=("anterior_touchdown", "apex"), forward_speed="xd",
             gait_parameters=("touchdown_anterior", "touchdown_posterior"),
             seeds=[(v, (a, p), z, TABLE_I) for v, a, p, z in SEEDS],
             # 1: energy (the family itself); 0: the anterior touchdown section is a level set
             # of the touchdown guard (the apex section has no such direction)
             trivial_eigenvalues={"anterior_touchdown": (1.0, 0.0), "apex": (1.0,)},
             free_coordinates={"theta": (-0.3, 0.3), "thetad": (-12.0, 12.0)},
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
