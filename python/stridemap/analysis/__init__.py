"""Analyses of closed-loop maps: basins of attraction (:mod:`.basin`), and the constrained
equations of motion with minimum-norm torques (:mod:`.constrained`)."""
from . import basin, constrained

__all__ = ["basin", "constrained"]
