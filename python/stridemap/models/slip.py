"""The SLIP: spring-loaded inverted pendulum (one-leg template), and its traits.

State ``(x, y, xd, yd)``; touchdown angle from the vertical, toe ahead positive. Defaults:
80 kg, 20 kN/m, 1 m, 9.81 m/s^2. Section ``"apex"``: ``z = (y, xd)``.
"""
import numpy as np

from .. import _core
from .._util.validate import positive
from ..maps.drawing import Drawing
from ..maps.traits import ModelTraits, Seed, register
from ..policies.fixed import FixedTouchdown
from .parameters import parameters

__all__ = ["SLIP"]


class SLIP(_core.SLIP):
    __doc__ = _core.SLIP.__doc__ + """

    Parameters
    ----------
    mass : float
        Point mass (kg), positive.
    stiffness : float
        Leg spring stiffness (N/m).
    leg_length : float
        Rest length of the leg (m).
    gravity : float
        Gravitational acceleration (m/s^2).

    Raises
    ------
    ValueError
        A parameter that is not positive and finite, naming it.
    """

    def __init__(self, mass=80.0, stiffness=20000.0, leg_length=1.0, gravity=9.81):
        super().__init__(positive("mass", mass), positive("stiffness", stiffness),
                         positive("leg_length", leg_length), positive("gravity", gravity))

    def __repr__(self):
        return f"SLIP({', '.join(f'{k}={v:g}' for k, v in parameters(self).items())})"


# -- traits (stridemap.maps.traits) ---------------------------------------------------

def _slip_policy(td):
    return FixedTouchdown(angle=td[0])


def _slip_describe(P, z, stride):
    model = P.model
    lo = [e for e in stride.events if e["guard"] == "liftoff"][0]
    x, p = lo["x"], lo["p"]
    return dict(liftoff=(float(np.arctan2(p[model.internal_index("toe_x")] - x[0], x[1])),))


def _slip_drawing(model):
    """The mass and its leg (slip.hpp): in stance the toe is on the ground at its memory
    slot ``toe_x``; in flight the massless leg is held at the touchdown angle,
    mass->toe = l0 (sin gamma, -cos gamma)."""
    l0, gamma, toe = (model.parameter_names.index("leg_length"), model.internal_index("touchdown_angle"),
                      model.internal_index("toe_x"))
    return Drawing(
        points={"mass": lambda x, p: x[:2],
                "toe": {"stance": lambda x, p: np.array([p[toe], 0.0]),
                        "*": lambda x, p: x[:2] + p[l0] * np.array([np.sin(p[gamma]), -np.cos(p[gamma])])}},
        segments=(("mass", "toe"),), masses={"mass": 0.08 * model.parameter_values[l0]}, toes=("toe",))


#: SLIP (defaults): apex height 1 m, gamma = 0.3, xd from the scipy implementation.
register(_core.SLIP, ModelTraits(
    default_section="apex", forward_speed="xd", gait_parameters=("touchdown_angle",), policy=_slip_policy,
    seeds=(Seed(2.9907541507601008, (0.30,), (1.0, 2.9907541507601008), (80.0, 20000.0, 1.0, 9.81)),),
    # one eigenvalue 1: the energy (the apex map has no section eigenvalue 0)
    trivial_eigenvalues=(1.0,), free_coordinates={"y": (0.5, 2.0)}, describe=_slip_describe,
    nominal_phases=(("flight", "stance"),), drawing=_slip_drawing))
