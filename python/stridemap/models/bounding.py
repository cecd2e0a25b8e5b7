"""Sagittal quadruped bounding with massless springy legs (seed 003, Scout II, Table I),
and its traits.

State ``(x, y, theta, xd, yd, thetad)``, theta > 0 nose up; leg angles from the vertical,
toe ahead positive (touchdown angles positive, liftoff negative). Sections
``"anterior_touchdown"`` (``z = (y, theta, xd, yd, thetad)``, seed eqs 12-15) and
``"apex"`` (``z = (y, theta, xd, thetad)``).
"""
import numpy as np

from .. import _core
from .._util.validate import positive
from ..maps.drawing import Drawing, rectangle
from ..maps.traits import ModelTraits, Seed, register
from ..policies.fixed import FixedTouchdown
from .parameters import parameters

__all__ = ["Bounding"]


class Bounding(_core.Bounding):
    __doc__ = _core.Bounding.__doc__ + """

    Parameters
    ----------
    mass : float
        Body mass (kg), positive.
    inertia : float
        Pitch moment of inertia about the centre of mass (kg m^2).
    hip_to_com : float
        Distance from each hip to the centre of mass (m).
    leg_length : float
        Rest length of the legs (m).
    stiffness : float
        Leg spring stiffness (N/m).
    gravity : float
        Gravitational acceleration (m/s^2).

    Raises
    ------
    ValueError
        A parameter that is not positive and finite, naming it.

    Examples
    --------
    >>> import stridemap as sm
    >>> m = sm.models.Bounding(stiffness=7500)
    >>> m.section_names()[:2]
    ['anterior_touchdown', 'apex']
    """

    def __init__(self, mass=20.865, inertia=1.39, hip_to_com=0.276, leg_length=0.323,
                 stiffness=7040.0, gravity=9.81):
        super().__init__(positive("mass", mass), positive("inertia", inertia),
                         positive("hip_to_com", hip_to_com), positive("leg_length", leg_length),
                         positive("stiffness", stiffness), positive("gravity", gravity))

    def __repr__(self):
        return f"Bounding({', '.join(f'{k}={v:g}' for k, v in parameters(self).items())})"


# -- traits (stridemap.maps.traits) ---------------------------------------------------

def _bounding_policy(td):
    return FixedTouchdown(anterior=td[0], posterior=td[1])


def _bounding_describe(P, z, stride):
    """Liftoff angles, stance sweeps (the change of each leg's angle relative to the
    torso over its stance)."""
    ev = {e["guard"]: e for e in stride.events}
    if "liftoff_anterior" not in ev or "liftoff_posterior" not in ev:
        raise _core.ConvergenceError(f"the gait's stride has no liftoff of both legs (phases {stride.phases})")
    lo_a, lo_p = ev["liftoff_anterior"], ev["liftoff_posterior"]
    ga_lo = _core.Bounding.leg_angle("anterior", lo_a["x"], lo_a["p"])
    gp_lo = _core.Bounding.leg_angle("posterior", lo_p["x"], lo_p["p"])
    ga_td, gp_td = P.policy.anterior, P.policy.posterior
    td_p = ev.get("touchdown_posterior")
    theta_td_a = z[1] if P.section_name == "anterior_touchdown" else np.nan
    theta_td_p = td_p["x"][2] if td_p is not None else np.nan
    sweep = ((ga_lo - lo_a["x"][2]) - (ga_td - theta_td_a), (gp_lo - lo_p["x"][2]) - (gp_td - theta_td_p))
    return dict(liftoff=(ga_lo, gp_lo), stance_sweep=sweep)


def _bounding_to_section(gait, section):
    """A guess on the apex section (the top of the flight after both stances) from a
    gait on the anterior touchdown section."""
    lo_p = [e for e in gait.events if e["guard"] == "liftoff_posterior"][0]["x"]
    g = parameters(gait.model)["gravity"]
    y, th, xd, yd, thd = lo_p[1:]
    if yd <= 0:
        raise _core.ConvergenceError("the gait has no flight apex after the posterior stance")
    t = yd / g
    return np.array([y + yd * t - 0.5 * g * t * t, th + thd * t, xd, thd])


def _bounding_in_domain(P, z, alpha):
    """On the anterior touchdown section the anterior hip, y + d sin(theta), is above
    the ground and below the leg length."""
    if P.section_name != "anterior_touchdown":
        return True
    return bool(0.0 < z[0] + alpha[2] * np.sin(z[1]) < alpha[3])


def _bounding_complete(P, z, touchdown):
    """A guess on the anterior touchdown section from its pitch and pitch rate: the
    height that puts the anterior toe at rest length on the ground (seed 003, eq. 4),
    y = l cos(gamma_a) - d sin(theta), and the vertical speed of a G-symmetric gait
    (eq. 16) whose flight from posterior liftoff, (y, -theta, xd, -yd, thetad), takes
    T = 2 theta / thetad to reach the pitch theta: yd = -g T / 2 = -g theta / thetad
    (kept as it is where theta / thetad <= 0, no such flight)."""
    if P.section_name != "anterior_touchdown":
        return z
    q = parameters(P.model)
    z = np.array(z, dtype=float)
    z[0] = q["leg_length"] * np.cos(touchdown[0]) - q["hip_to_com"] * np.sin(z[1])
    if z[4] != 0.0 and z[1] / z[4] > 0.0:
        z[3] = -q["gravity"] * z[1] / z[4]
    return z


def _bounding_drawing(model):
    """The torso between its hips and the two legs (bounding.hpp): hips H_a,p = C +- L
    (cos theta, sin theta); a leg in stance has its toe on the ground at its memory slot
    (toe_anterior, toe_posterior); a leg in the air is held at its touchdown angle,
    hip->toe = l0 (sin gamma, -cos gamma)."""
    L, l0 = (model.parameter_names.index(n) for n in ("hip_to_com", "leg_length"))
    q = dict(zip(model.parameter_names, model.parameter_values))

    def hip(s):
        return lambda x, p: x[:2] + s * p[L] * np.array([np.cos(x[2]), np.sin(x[2])])

    def toe(leg, s, stance):
        gamma, slot, h = model.internal_index(f"touchdown_{leg}"), model.internal_index(f"toe_{leg}"), hip(s)
        on_ground = lambda x, p: np.array([p[slot], 0.0])    # noqa: E731
        return {stance: on_ground, "double_stance": on_ground,
                "*": lambda x, p: h(x, p) + p[l0] * np.array([np.sin(p[gamma]), -np.cos(p[gamma])])}

    torso = rectangle(lambda x, p: x[:2], lambda x, p: x[2], q["hip_to_com"], 0.12 * q["hip_to_com"], "torso")
    return Drawing(
        points={"com": lambda x, p: x[:2], "hip_anterior": hip(1.0), "hip_posterior": hip(-1.0),
                "toe_anterior": toe("anterior", 1.0, "stance_anterior"),
                "toe_posterior": toe("posterior", -1.0, "stance_posterior"), **torso},
        segments=(("hip_anterior", "toe_anterior"), ("hip_posterior", "toe_posterior")), body=tuple(torso),
        masses={"com": 0.06 * q["leg_length"]}, toes=("toe_anterior", "toe_posterior"))


#: Bounding (Table I): passive fixed points with gamma_a = 0.20 and pitch theta =
#: -0.023 rad at anterior touchdown, gamma_p solved for, found with this library from a
#: fixed point located on the independent scipy implementation (tests/reference); and
#: one low-pitch gait (gamma_a = 0.165, theta = -0.0063 rad) reached from the 1.2 m/s
#: seed by pseudo-arclength continuation in gamma_a, where the symmetric policy
#: (32)-(33) stabilises, and its neighbour at 1.24 m/s, gamma_a = 0.172, where the
#: combined controller of section IV-B rejects the 0.08 m/s disturbance (notebook 01).
#: Rows: (xd, gamma_a, gamma_p, z).
_BOUNDING_SEEDS = (
    (0.9, 0.20, 0.17430135864948643, (0.3229089450552478, -0.023, 0.9, -0.09507088207167336, -2.373281863073845)),
    (1.0, 0.20, 0.20631700925641652, (0.32290894497887995, -0.023, 1.0, -0.07532334062631292, -2.9954858354743408)),
    (1.1, 0.20, 0.23488617850156576, (0.3229089449780193, -0.023, 1.1, -0.06007401485924972, -3.7558668338077683)),
    (1.2, 0.20, 0.26002687687946846, (0.3229089450775241, -0.023, 1.2, -0.04815599393093451, -4.685398080863915)),
    (1.3, 0.20, 0.2796448023480489, (0.32290894496767103, -0.023, 1.3, -0.0384772598132482, -5.8639830646345)),
    (1.35, 0.20, 0.2842506004731097, (0.32290894504565487, -0.023, 1.35, -0.03391507223124146, -6.65279434023752)),
    (1.2, 0.165, 0.26, (0.3203568696697252, -0.006317943673201115, 1.2, -0.008450241351349754, -7.334586685190416)),
    (1.24, 0.172, 0.26, (0.32082668100506423, -0.009394086578502239, 1.24, -0.012165292353225434, -7.57532049600108)),
)

register(_core.Bounding, ModelTraits(
    default_section="anterior_touchdown", sections=("anterior_touchdown", "apex"), forward_speed="xd",
    gait_parameters=("touchdown_anterior", "touchdown_posterior"), policy=_bounding_policy,
    seeds=tuple(Seed(v, (ga, gp), z, (20.865, 1.39, 0.276, 0.323, 7040.0, 9.81))
                for v, ga, gp, z in _BOUNDING_SEEDS),
    # 1: energy (the family itself); 0: the anterior touchdown section is a level set of
    # the touchdown guard (the apex section has no such direction)
    trivial_eigenvalues={"anterior_touchdown": (1.0, 0.0), "apex": (1.0,)},
    # touchdown pitch and pitch rate: the free section coordinates once y follows from
    # the touchdown guard's level set, xd is requested and yd from the energy
    free_coordinates={"theta": (-0.3, 0.3), "thetad": (-12.0, 12.0)},
    describe=_bounding_describe,
    # seed 003, eq. 16: G = diag(1, -1, 1, -1, 1) maps the posterior-liftoff state
    # (y, theta, xd, yd, thetad) of a symmetric gait to its anterior-touchdown state
    symmetry=(np.array([1.0, -1.0, 1.0, -1.0, 1.0]), "liftoff_posterior", "anterior_touchdown", slice(1, None)),
    in_domain=_bounding_in_domain, to_section=_bounding_to_section, complete=_bounding_complete,
    # seed 003 (section II): "bounding without double stance phase", sa > f > sp > f
    nominal_phases=(("stance_anterior", "flight", "stance_posterior", "flight"),), drawing=_bounding_drawing))
