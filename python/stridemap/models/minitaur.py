"""The Minitaur of seed 002 (a thesis): massless virtual spring legs on five-bar linkages,
and its traits.

Conventions (SI units; the C++ header ``models/minitaur.hpp`` is the reference):

- state ``x = (x, y, theta, xd, yd, thetad)`` of the torso (pitch counter-clockwise);
- leg angles: the toe-to-hip vector from the ground's +x axis, pi/2 vertical;
- section ``"posterior_liftoff"``: ``z = (q1p, q2p, q3, dq1p, dq2p, dq3)`` (Table 2.1);
- default preset: half of Table 2.2's torso (2.3 kg, 0.027232 kg m^2), the torso whose
  fixed points the thesis' tables are; :meth:`Minitaur.full_torso` gives Table 2.2's.

The thesis' controllers, diagnostics, tables and basins are the study
:mod:`stridemap.studies.minitaur`.
"""
import math

import numpy as np

from .. import _core
from .._util import validate as check
from .._util.validate import finite as _finite
from ..maps.drawing import Drawing, Ground, rectangle
from ..maps.traits import ModelTraits, Seed, register
from ..policies.minitaur import VirtualPivot

__all__ = ["Minitaur", "FiveBarLeg", "Terrain", "PASSIVE_LEGS"]


FiveBarLeg = _core.FiveBarLeg
Terrain = _core.Terrain


class Minitaur(_core.Minitaur):
    """Sagittal Minitaur with massless virtual spring legs (seed 002).

    Defaults: the half-torso preset (2.3 kg, 0.027232 kg m^2; hip spacing 0.4344 m;
    g = 9.8), the five-bar leg l_u = 0.1, l_l = 0.2, l_f = 0.025 m, flat terrain.
    ``start_x`` (m) is where the posterior toe stands at the start of a stride; it only
    matters on a terrain that is not flat.

    Parameters
    ----------
    mass : float
        Torso mass (kg), positive.
    inertia : float
        Torso pitch moment of inertia (kg m^2).
    hip_spacing : float
        Distance between the hips (m).
    gravity : float
        Gravitational acceleration (m/s^2).
    start_x : float
        Horizontal position of the posterior toe at the start of a stride (m).
    leg : FiveBarLeg, optional
        The five-bar linkage's link lengths (m); default the thesis' leg.
    terrain : Terrain, optional
        The ground profile (heights in m); default flat.

    Raises
    ------
    ValueError
        A parameter that is not positive and finite, naming it.

    See Also
    --------
    Minitaur.full_torso, Minitaur.step_down : the other presets.
    """

    def __init__(self, mass=2.3, inertia=0.027232, hip_spacing=0.4344, gravity=9.8, start_x=0.0,
                 *, leg=None, terrain=None):
        args = {name: check.positive(name, v) for name, v in (
            ("mass", mass), ("inertia", inertia), ("hip_spacing", hip_spacing), ("gravity", gravity))}
        args["start_x"] = _finite("start_x", start_x)
        if leg is not None and not isinstance(leg, _core.FiveBarLeg):
            raise TypeError(f"leg: expected sm.models.FiveBarLeg, got {check.show(leg)} ({type(leg).__name__})")
        if terrain is not None and not isinstance(terrain, _core.Terrain):
            raise TypeError(f"terrain: expected sm.models.Terrain, got {check.show(terrain)} ({type(terrain).__name__})")
        super().__init__(**args, leg=leg if leg is not None else _core.FiveBarLeg(),
                         terrain=terrain if terrain is not None else _core.Terrain())

    @classmethod
    def full_torso(cls, **kwargs):
        """The full torso of Table 2.2 (4.6 kg, 0.054464 kg m^2)."""
        return cls(mass=4.6, inertia=0.054464, **kwargs)

    @classmethod
    def step_down(cls, depth, at, **kwargs):
        """The half-torso preset on a step down of ``depth`` (m) at x = ``at`` (m)."""
        return cls(terrain=_core.Terrain.step(_finite("at", at), _finite("depth", depth)), **kwargs)


# -- traits (stridemap.maps.traits) ---------------------------------------------------------

#: The passive policy of the generic gait workflows: VirtualPivot with d_p = d_a = 0 and
#: both touchdown angles given (symmetric=False), the stiffnesses and leg lengths of the
#: passive fixed point (4.1) (k = 2300 N/m, l = 0.2 m).
PASSIVE_LEGS = dict(k_p=2300.0, k_a=2300.0, l_p=0.2, l_a=0.2)


def _passive_policy(td):
    return VirtualPivot(PASSIVE_LEGS["k_p"], PASSIVE_LEGS["k_a"], 0.0, 0.0, PASSIVE_LEGS["l_p"], td[0],
                        l_a=PASSIVE_LEGS["l_a"], theta_td_a=td[1], symmetric=False)


def _passive_seed():
    # The thesis' passive fixed point (4.1), refined by this library (rtol = atol = 1e-12,
    # max |P(z) - z| = 2e-11); its forward speed is the torso's xd at posterior liftoff.
    z = (3.178390560232373, 0.130490753547642, 0.0287685975631137, -16.64028494892457,
         12.490606937158786, -6.73233970862439)
    return Seed(speed=1.0642756210050337, gait_parameters=(1.8294, 1.5632), z=z,
                parameters=(2.3, 0.027232, 0.4344, 9.8, 0.0))


def _e(a):
    return np.array([np.cos(a), np.sin(a)])


def _minitaur_drawing(model):
    """The torso, both five-bar legs and the terrain (minitaur.hpp, five_bar_leg.hpp).

    Hips H_a,p = C +- (L/2) e(theta). The virtual leg's toe T: in stance the memory slots
    (toe_i_x, toe_i_y); in the air the leg held at its touchdown angle and length,
    T = H - l_i e(theta_td_i). The linkage follows from the virtual leg (length |H - T|,
    angle phi = atan2(H - T) - theta) through ``FiveBarLeg.inverse``: knees K_i = H +
    l_u e(theta - q_i), the lower links' joint E = H + rho e(theta + b), b = -(q1 + q2)/2,
    rho = l_u cos(psi) + sqrt(l_l^2 - l_u^2 sin^2(psi)), psi = (q1 - q2)/2, and the foot
    F = K1 + (1 + l_f / l_l)(E - K1), drawn as the toe (it is T: the linkage closes).
    """
    q = dict(zip(model.parameter_names, model.parameter_values))
    leg, terrain = model.leg, model.terrain
    lu, ll, lf = leg.upper, leg.lower, leg.foot
    kappa = 1.0 + lf / ll

    def hip(s):
        return lambda x, p: x[:2] + s * 0.5 * q["hip_spacing"] * _e(x[2])

    def virtual_toe(name, s, stance):
        h = hip(s)
        tx, ty = model.internal_index(f"toe_{name}_x"), model.internal_index(f"toe_{name}_y")
        length, angle = model.internal_index(f"rest_length_{name}"), model.internal_index(f"touchdown_{name}")
        on_ground = lambda x, p: np.array([p[tx], p[ty]])   # noqa: E731
        return {stance: on_ground, f"{stance}_thrust": on_ground,
                "*": lambda x, p: h(x, p) - p[length] * _e(p[angle])}

    def linkage(name, s, stance):
        h, toes = hip(s), virtual_toe(name, s, stance)

        def joints(f):
            def g(x, p):
                H, T = h(x, p), f(x, p)
                v = H - T
                q1, q2 = leg.inverse(float(np.hypot(*v)), float(math.atan2(v[1], v[0]) - x[2]))
                k1, k2 = H + lu * _e(x[2] - q1), H + lu * _e(x[2] - q2)
                psi = 0.5 * (q1 - q2)
                E = H + (lu * np.cos(psi) + np.sqrt(ll ** 2 - (lu * np.sin(psi)) ** 2)) * _e(x[2] - 0.5 * (q1 + q2))
                return {"knee_1": k1, "knee_2": k2, "joint": E, "toe": k1 + kappa * (E - k1)}
            return g

        def part(key):
            return {phase: (lambda g: lambda x, p: g(x, p)[key])(joints(f)) for phase, f in toes.items()}
        return {f"{key}_{name}": part(key) for key in ("knee_1", "knee_2", "joint", "toe")}

    legs = (("posterior", -1.0, "stance_posterior"), ("anterior", 1.0, "stance_anterior"))
    points = {"com": lambda x, p: x[:2], **rectangle(lambda x, p: x[:2], lambda x, p: x[2], 0.5 * q["hip_spacing"],
                                                     0.06 * q["hip_spacing"], "torso")}
    segments = []
    for name, s, stance in legs:
        points[f"hip_{name}"] = hip(s)
        points.update(linkage(name, s, stance))
        segments += [(f"hip_{name}", f"knee_1_{name}", f"toe_{name}"), (f"hip_{name}", f"knee_2_{name}", f"joint_{name}")]
    return Drawing(points=points, segments=tuple(segments), body=("torso_1", "torso_2", "torso_3", "torso_4"),
                   masses={"com": 0.04 * q["hip_spacing"]}, toes=tuple(f"toe_{name}" for name, _, _ in legs),
                   ground=Ground(heights=tuple(terrain.heights), edges=tuple(terrain.edges)))


register(_core.Minitaur, ModelTraits(
    default_section="posterior_liftoff", forward_speed="xd", gait_parameters=("theta_td_p", "theta_td_a"),
    # leg angles from the +x axis: pi/2 is vertical
    gait_parameter_range=(0.0, math.pi), policy=_passive_policy, seeds=(_passive_seed(),),
    # 1: energy; 0, 0: the two invariant directions of the passive map (docs/minitaur.md)
    trivial_eigenvalues=(1.0, 0.0, 0.0),
    free_coordinates={"q3": (-0.3, 0.3), "dq3": (-12.0, 12.0)},
    # the bound of the passive fixed point (4.1): each stance (compression, then thrust)
    # followed by a flight
    nominal_phases=(("flight_1", "stance_anterior", "stance_anterior_thrust", "flight_2", "stance_posterior",
                     "stance_posterior_thrust"),), drawing=_minitaur_drawing))
