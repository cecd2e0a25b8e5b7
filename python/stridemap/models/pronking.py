"""The pronking model of seed 000 (Cherouvim & Papadopoulos) and its design rule.

State ``(x, y, theta, xd, yd, thetad, clock_back, clock_front)``: body CoM, pitch
(nose up positive) and their rates, and the time since each leg's liftoff. Leg angles
are absolute, from the vertical, toe ahead positive. Section ``"apex"``:
``z = (y, theta, xd, thetad, gamma_b_td, gamma_f_td)``. The conventions are written
once in ``cpp/include/stridemap/models/pronking.hpp``.
"""
import numpy as np

from .. import _core
from .._util import validate as check
from ..maps.drawing import Drawing, rectangle
from ..maps.traits import ModelTraits, Seed, register

__all__ = ["Pronking", "PRONKING_DEFAULTS"]

#: Default parameters (seed 000, section V; leg_inertia and leg_com are our choice: each
#: physical leg a uniform rod of length L, hip at one end; positioning_time is ours).
PRONKING_DEFAULTS = dict(
    body_mass=13.0, body_inertia=0.81, half_hip_spacing=0.25, leg_length=0.25,
    stiffness=14000.0, damping=20.0, leg_mass=2 * 0.61, leg_inertia=2 * 0.61 * 0.25 ** 2 / 12,
    leg_com=0.125, gravity=9.81, positioning_time=0.05)


def _parameters(values):
    q = _core.PronkingParameters()
    for name, v in values.items():
        if name not in PRONKING_DEFAULTS:
            raise TypeError(f"{name}: unknown pronking parameter, got {name}={check.show(v)} "
                            f"(known: {', '.join(PRONKING_DEFAULTS)})")
        setattr(q, name, check.finite(name, v))
    return q


class Pronking(_core.Pronking):
    """Planar pronking robot with leg mass, leg damping and hip torques (seed 000).

    Keyword arguments are the physical parameters of :data:`PRONKING_DEFAULTS` (SI
    units). ``seed_mass_form=True`` keeps the seed's stance equations (1)-(2), which weigh
    the body mass m_b against the total weight m g; ``False`` uses m on both sides.

    Parameters
    ----------
    seed_mass_form : bool
        Keep the seed's form of the stance equations (above).
    **parameters : float
        Physical parameters by name, in SI units (kg, kg m^2, m, N/m, N s/m, m/s^2, s);
        the others keep their values in :data:`PRONKING_DEFAULTS`.

    Raises
    ------
    TypeError
        An unknown parameter name.
    ValueError
        A parameter out of its range, naming it.
    """

    def __init__(self, seed_mass_form=True, **parameters):
        values = dict(PRONKING_DEFAULTS)
        values.update(parameters)
        super().__init__(_parameters(values), check.flag("seed_mass_form", seed_mass_form))

    @property
    def parameters(self):
        """The physical parameters as a dict."""
        return dict(zip(self.parameter_names, self.parameter_values))

    def with_parameters(self, **changes):
        """A new model with some parameters changed (same mass form)."""
        values = self.parameters
        values.update(changes)
        return Pronking(seed_mass_form=self.seed_mass_form, **values)

    @staticmethod
    def design_inertia(stiffness, mass, damping, half_hip_spacing):
        """Body inertia (kg m^2) of the design rule, seed eqs (25)-(28).

        omega T_st = pi with omega of (16) and T_st = pi sqrt(m / 2k) (the seed's (27),
        ``pi m / (2k)``, is dimensionally garbled); the larger root equals (28),
        ``(1 + sqrt(1 - 2 b^2 / (m k))) m d^2 / 2``.
        """
        return _core.Pronking.design_inertia(check.positive("stiffness", stiffness), check.positive("mass", mass),
                                             check.nonnegative("damping", damping),
                                             check.positive("half_hip_spacing", half_hip_spacing))

    def __repr__(self):
        return f"Pronking({', '.join(f'{k}={v:g}' for k, v in self.parameters.items())})"


# -- traits (stridemap.maps.traits) ---------------------------------------------------------

#: The passive pronk: no damping and massless legs (leg_mass = leg_inertia = 0), the
#: model whose stride conserves energy (:meth:`Pronking.passive`). With leg mass, the
#: legs' kinetic energy is lost at each touchdown; with damping, in stance.
PASSIVE_CHANGES = dict(damping=0.0, leg_mass=0.0, leg_inertia=0.0)


def _passive(cls, **changes):
    """The passive pronk (:data:`PASSIVE_CHANGES`), other parameters at their defaults
    or as given. Damping, leg mass and leg inertia are what make a pronk lose energy, so
    giving any of them a value other than 0 is an error (build ``Pronking(...)`` for such a
    robot)."""
    for name, passive in PASSIVE_CHANGES.items():
        if name in changes and check.finite(name, changes[name]) != passive:
            raise ValueError(f"{name}: the passive pronk has {name} = {passive:g} (no damping, massless legs: "
                             f"the model whose stride conserves energy), got {changes[name]!r}; "
                             f"use Pronking({name}=...) for a robot that loses energy")
    values = dict(PASSIVE_CHANGES)
    values.update(changes)
    return cls(**values)


Pronking.passive = classmethod(_passive)


def _no_policy(td):
    # the commanded touchdown angles are section coordinates: no policy writes them
    return None


def _pronking_drawing(model):
    """The body between its hips, the two legs and, with leg mass, each leg's mass
    (pronking.hpp): hips at C + s d (cos theta, sin theta), s = -1 back, +1 front; a leg
    in stance has its toe on the ground at its memory slot (toe_back, toe_front); a leg
    in the air is at rest length L on its prescribed trajectory
    (``Pronking.air_leg_angle``), hip->toe = L (sin gamma, -cos gamma); the leg's mass
    sits on the leg axis at leg_com l1 from the hip."""
    q = dict(zip(model.parameter_names, model.parameter_values))
    d, L, l1 = (model.parameter_names.index(n) for n in ("half_hip_spacing", "leg_length", "leg_com"))

    def hip(s):
        return lambda x, p: x[:2] + s * p[d] * np.array([np.cos(x[2]), np.sin(x[2])])

    def toe(leg, s, stance):
        slot, h = model.internal_index(f"toe_{leg}"), hip(s)
        on_ground = lambda x, p: np.array([p[slot], 0.0])    # noqa: E731

        def in_air(x, p):
            gamma = _core.Pronking.air_leg_angle(leg, x, p)[0]
            return h(x, p) + p[L] * np.array([np.sin(gamma), -np.cos(gamma)])
        return {stance: on_ground, "double_stance": on_ground, "*": in_air}

    def leg_mass(leg, s, stance):
        h, t = hip(s), toe(leg, s, stance)

        def at(f):
            def g(x, p):
                a, b = h(x, p), f(x, p)
                return a + p[l1] * (b - a) / np.linalg.norm(b - a)
            return g
        return {phase: at(f) for phase, f in t.items()}

    legs = (("back", -1.0, "stance_back"), ("front", 1.0, "stance_front"))
    points = {"com": lambda x, p: x[:2], **rectangle(lambda x, p: x[:2], lambda x, p: x[2], q["half_hip_spacing"],
                                                     0.1 * q["half_hip_spacing"], "body")}
    masses = {"com": 0.08 * q["leg_length"]}
    for leg, s, stance in legs:
        points[f"hip_{leg}"], points[f"toe_{leg}"] = hip(s), toe(leg, s, stance)
        if q["leg_mass"] > 0:
            points[f"leg_mass_{leg}"] = leg_mass(leg, s, stance)
            masses[f"leg_mass_{leg}"] = 0.05 * q["leg_length"]
    return Drawing(points=points, segments=tuple((f"hip_{leg}", f"toe_{leg}") for leg, _, _ in legs),
                   body=("body_1", "body_2", "body_3", "body_4"), masses=masses,
                   toes=tuple(f"toe_{leg}" for leg, _, _ in legs))


register(_core.Pronking, ModelTraits(
    default_section="apex", forward_speed="xd", gait_parameters=("gamma_b_td", "gamma_f_td"),
    policy=_no_policy,
    # the symmetric passive pronk at 0.8 m/s, gamma = 0.12 rad (this library, rtol = atol =
    # 1e-12, max |P(z) - z| = 3e-11), for Pronking.passive()
    seeds=(Seed(0.8, (0.12, 0.12), (0.268565437016606, 0.0, 0.8, 0.0, 0.12, 0.12),
                tuple({**PRONKING_DEFAULTS, **PASSIVE_CHANGES}.values())),),
    # 1: energy; 1, 1: the commanded touchdown angles, carried unchanged by the passive stride
    trivial_eigenvalues=(1.0, 1.0, 1.0),
    free_coordinates={"theta": (-0.2, 0.2), "thetad": (-3.0, 3.0)},
    # the pronk (seed 000): both legs in stance together between two flights; the legs
    # touch down (and lift off) one after the other, in either order, or at one instant
    # (a stance of zero length)
    nominal_phases=tuple(("flight", a, "double_stance", b) for a in ("stance_back", "stance_front")
                         for b in ("stance_back", "stance_front")), drawing=_pronking_drawing))
