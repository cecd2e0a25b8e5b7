"""Seed 003 (Liu & Poulakakis, bounding of Scout II): the factored return map and Lemma 1
(:mod:`.factored`), the flight-map determinant (34) (:mod:`.determinant`), the closed
loops of the touchdown law (32)-(33): root locus, energy-preserving perturbations and the
robust stride LQR (:mod:`.closed_loop`), and the root locus plot (:mod:`~stridemap.studies.bounding.plotting`).
The model is :class:`stridemap.models.Bounding`, its controllers are in
:mod:`stridemap.policies.bounding`."""
from . import closed_loop, determinant, factored, plotting
from .determinant import TouchdownLaw, constant_law, flight_map_determinant, flight_time, symmetric_law
from .factored import G, G_HAT, FactoredMap, lemma1_residual
from .closed_loop import RootLocus, StrideLqrDesign, closed_loop_jacobian, closed_loop_map, perturb_at_energy, root_locus
from .plotting import plot_root_locus

__all__ = ["closed_loop", "determinant", "factored", "plotting", "TouchdownLaw", "constant_law",
           "flight_map_determinant", "flight_time", "symmetric_law", "G", "G_HAT", "FactoredMap", "lemma1_residual",
           "RootLocus", "StrideLqrDesign", "closed_loop_jacobian", "closed_loop_map", "perturb_at_energy",
           "root_locus", "plot_root_locus"]
