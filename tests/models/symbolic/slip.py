"""The SLIP (spring-loaded inverted pendulum) declared symbolically.

The same model as the hand-written one (cpp/include/stridemap/models/slip.hpp,
python/stridemap/models/slip.py), piece by piece:

- state (x, y, xd, yd): the mass's horizontal and vertical position (y above flat
  ground) and their rates;
- parameters mass m = 80 kg, stiffness k = 20 kN/m, leg_length l0 = 1 m, gravity
  g = 9.81 m/s^2;
- internal slots touchdown_angle (the control the touchdown policy writes, rad from
  the vertical, toe ahead positive: hip->toe = l (sin gamma, -cos gamma)), toe_x (the
  toe's position, written at touchdown), had_stance (1 once the stride has had its
  stance);
- phases flight (ballistic: in closed form in both, the generator recognises its
  constant accelerations) and stance, m xdd = k (l0 - l) (x - toe_x) / l,
  m ydd = k (l0 - l) y / l - m g with l = |(x - toe_x, y)|;
- guards (all fire + to -): touchdown (flight -> stance) h = y - l0 cos(gamma), which
  places the toe at x + l0 sin(gamma); liftoff (stance -> flight)
  h = l0 - |(x - toe_x, y)|; apex (a marker in flight) h = yd; the failure fall h = y in
  both phases;
- section apex: z = (y, xd) at the flight apex after a stance, lift
  x0 = (0, y, xd, 0) with toe_x = had_stance = 0;
- traits: the apex section, forward speed xd, the gait parameter touchdown_angle (the
  policy FixedTouchdown(angle=...) writes it) and the seed gait of the hand-written
  model.
"""
import sympy as sp

from stridemap import symbolic as sy

#: The hand-written model's seed gait: apex height 1 m, gamma = 0.3 (python/stridemap/models/slip.py).
SEED_SPEED = 2.9907541507601008
SEED_Z = (1.0, SEED_SPEED)
SEED_TOUCHDOWN = 0.30


def declare(name="SymbolicSLIP"):
    """The SLIP's :class:`~stridemap.symbolic.ModelBuilder` (not yet built)."""
    b = sy.ModelBuilder(name)
    x, y, xd, yd = b.states(("x", "m"), ("y", "m"), ("xd", "m/s"), ("yd", "m/s"))
    m, k, l0, g = b.parameters(("mass", 80.0, "kg", "positive"), ("stiffness", 20000.0, "N/m", "positive"),
                               ("leg_length", 1.0, "m", "positive"), ("gravity", 9.81, "m/s^2", "positive"))
    gamma, toe_x, had = b.internal(("touchdown_angle", 0.0), ("toe_x", 0.0), ("had_stance", 0.0))

    l = sp.sqrt((x - toe_x) ** 2 + y ** 2)  # leg length in stance
    c = k * (l0 - l) / (m * l)
    b.phase("flight", {x: xd, y: yd, xd: 0, yd: -g}, timeout="no_touchdown")
    b.phase("stance", {x: xd, y: yd, xd: c * (x - toe_x), yd: c * y - g}, timeout="no_liftoff")

    b.guard("touchdown", phase="flight", to="stance", expr=y - l0 * sp.cos(gamma), direction=-1,
            reset={toe_x: x + l0 * sp.sin(gamma), had: 1})
    b.guard("liftoff", phase="stance", to="flight", expr=l0 - l, direction=-1)
    b.guard("apex", phase="flight", expr=yd, direction=-1)  # a marker: no reset, stays in flight
    b.failure("fall", phase=["flight", "stance"], expr=y, direction=-1, status="fell")

    # the apex after the stance (had_stance is 0 or 1)
    b.section("apex", after="apex", coordinates=[y, xd], when=had - sp.Rational(1, 2),
              lift={x: 0, y: y, xd: xd, yd: 0, toe_x: 0, had: 0}, domain=[y])

    kinetic = m * (xd ** 2 + yd ** 2) / 2 + m * g * y
    b.energy({"flight": kinetic, "stance": kinetic + k * (l0 - l) ** 2 / 2})

    b.traits(default_section="apex", forward_speed="xd", gait_parameters=("touchdown_angle",),
             seeds=[(SEED_SPEED, (SEED_TOUCHDOWN,), SEED_Z, (80.0, 20000.0, 1.0, 9.81))],
             # one eigenvalue 1: the energy (the apex map has no section eigenvalue 0)
             trivial_eigenvalues=(1.0,), free_coordinates={"y": (0.5, 2.0)},
             nominal_phases=[("flight", "stance")])
    return b


def build(name="SymbolicSLIP"):
    """The generated SLIP model class (compiled, or loaded from the cache)."""
    return declare(name).build()
