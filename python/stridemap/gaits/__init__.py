"""Periodic gaits: fixed points of a return map and the :class:`Gait` they make
(:mod:`stridemap.gaits.gait`), their classes by footfall pattern (:mod:`stridemap.gaits.gait_class`), the search for
the gaits of a request (:mod:`stridemap.gaits.search`, with the homotopy of :mod:`stridemap.gaits.homotopy`), and their
families by pseudo-arclength continuation (:mod:`stridemap.gaits.continuation`, :mod:`stridemap.gaits.arclength`)."""
from .gait import FixedPoint, Gait, MultipleGaitsWarning, fixed_point
from .gait_class import gait_class
from .search import GaitSearch, NoGaitError, find_gait, find_gaits
from .continuation import Family, continue_family, nontrivial_eigenvalues, stability_changes
from . import continuation

__all__ = ["FixedPoint", "Gait", "MultipleGaitsWarning", "fixed_point", "gait_class", "GaitSearch", "NoGaitError",
           "find_gait", "find_gaits", "Family", "continue_family", "nontrivial_eigenvalues", "stability_changes",
           "continuation"]
