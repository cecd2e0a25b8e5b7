"""Periodic gaits: fixed points of a return map and the :class:`Gait` they make
(:mod:`.gait`), their classes by footfall pattern (:mod:`.gait_class`), the search for
the gaits of a request (:mod:`.search`, with the homotopy of :mod:`.homotopy`), and their
families by pseudo-arclength continuation (:mod:`.continuation`, :mod:`.arclength`)."""
from .gait import FixedPoint, Gait, MultipleGaitsWarning, fixed_point
from .gait_class import gait_class
from .search import GaitSearch, NoGaitError, find_gait, find_gaits
from .continuation import Family, continue_family, nontrivial_eigenvalues, stability_changes
from . import continuation

__all__ = ["FixedPoint", "Gait", "MultipleGaitsWarning", "fixed_point", "gait_class", "GaitSearch", "NoGaitError",
           "find_gait", "find_gaits", "Family", "continue_family", "nontrivial_eigenvalues", "stability_changes",
           "continuation"]
