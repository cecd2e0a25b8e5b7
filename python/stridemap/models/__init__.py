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
  (:mod:`.minitaur`; its study :mod:`stridemap.studies.minitaur`). Section ``"posterior_liftoff"``, ``z = (q1p, q2p, q3, dq1p, dq2p, dq3)``.
- :class:`Pronking` -- pronking with leg mass and damping (seed 000); see
  :mod:`.pronking`. Section ``"apex"``.

Physical parameters are positive real numbers (SI units); anything else raises
``TypeError`` or ``ValueError`` naming the parameter. Each model class states its traits
once (:mod:`stridemap.maps.traits`, ``model.traits``): in the model's own file
(one file per model).
"""
from .._core import HybridSystem
from .parameters import parameters
from .slip import SLIP
from .bounding import Bounding
from .pronking import Pronking
from .minitaur import Minitaur, FiveBarLeg, Terrain

__all__ = ["SLIP", "Bounding", "HybridSystem", "Minitaur", "FiveBarLeg", "Terrain", "Pronking", "parameters"]
