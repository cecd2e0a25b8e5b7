"""One package per paper (a seed of the project), each built on the generic rooms
(maps, policies, models, gaits, analysis, control, sweep) and none importing another:

- :mod:`.bounding` -- seed 003 (Liu & Poulakakis): Scout II's factored return map, the
  flight-map determinant, the root locus of the symmetric touchdown law and its robust
  stride LQR.
- :mod:`.pronking` -- seed 000 (Cherouvim & Papadopoulos): the pronk's speed scenarios
  and the tuning of its pitch control.
- :mod:`.minitaur` -- seed 002 (a thesis): the Minitaur's DLQR controllers, diagnostics,
  the thesis' tables, basins, transitions and the step-down tuning.
- :mod:`.walking` -- seed 001: the dynamic-walk criteria (energy, gait choice, roll,
  speed).
"""
from . import bounding, minitaur, pronking, walking

__all__ = ["bounding", "minitaur", "pronking", "walking"]
