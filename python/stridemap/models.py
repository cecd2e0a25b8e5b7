"""Models. Each is an immutable C++ object; parameters are fixed at construction.

- :class:`SLIP` -- spring-loaded inverted pendulum (one-leg template).
  State ``(x, y, xd, yd)``; touchdown angle from the vertical, toe ahead positive.
  Defaults: 80 kg, 20 kN/m, 1 m, 9.81 m/s^2. Section ``"apex"``: ``z = (y, xd)``.
- :class:`Bounding` -- sagittal quadruped bounding with massless springy legs
  (seed 003, Scout II, Table I). State ``(x, y, theta, xd, yd, thetad)``, theta > 0
  nose up; leg angles from the vertical, toe ahead positive (touchdown angles
  positive, liftoff negative). Sections ``"anterior_touchdown"``
  (``z = (y, theta, xd, yd, thetad)``, seed eqs 12-15) and ``"apex"``
  (``z = (y, theta, xd, thetad)``).
- :class:`Minitaur` -- seed 002's Minitaur with virtual spring legs on five-bar linkages
  (:mod:`stridemap.minitaur`). Section ``"posterior_liftoff"``, ``z = (q1p, q2p, q3, dq1p, dq2p, dq3)``.
- :class:`Pronking` -- pronking with leg mass and damping (seed 000); see
  :mod:`stridemap.pronking`. Section ``"apex"``.

Physical parameters are positive real numbers (SI units); anything else raises
``TypeError`` or ``ValueError`` naming the parameter.
"""
from . import _core
from ._core import HybridSystem
from ._validate import positive
from .minitaur import Minitaur, FiveBarLeg, Terrain
from .pronking import Pronking

__all__ = ["SLIP", "Bounding", "HybridSystem", "Minitaur", "FiveBarLeg", "Terrain", "Pronking"]


class SLIP(_core.SLIP):
    __doc__ = _core.SLIP.__doc__

    def __init__(self, mass=80.0, stiffness=20000.0, leg_length=1.0, gravity=9.81):
        super().__init__(positive("mass", mass), positive("stiffness", stiffness),
                         positive("leg_length", leg_length), positive("gravity", gravity))

    def __repr__(self):
        return f"SLIP({', '.join(f'{k}={v:g}' for k, v in parameters(self).items())})"


class Bounding(_core.Bounding):
    __doc__ = _core.Bounding.__doc__

    def __init__(self, mass=20.865, inertia=1.39, hip_to_com=0.276, leg_length=0.323,
                 stiffness=7040.0, gravity=9.81):
        super().__init__(positive("mass", mass), positive("inertia", inertia),
                         positive("hip_to_com", hip_to_com), positive("leg_length", leg_length),
                         positive("stiffness", stiffness), positive("gravity", gravity))

    def __repr__(self):
        return f"Bounding({', '.join(f'{k}={v:g}' for k, v in parameters(self).items())})"


def parameters(model):
    """The model's physical parameters as a dict (SI units)."""
    if not isinstance(model, HybridSystem):
        raise TypeError(f"model: expected a stridemap model, got {type(model).__name__}")
    return dict(zip(model.parameter_names, model.parameter_values))
