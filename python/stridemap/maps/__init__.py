"""Return maps: a model, a stride policy and a Poincare section make a map ``P(z, alpha)``
with exact Jacobians (:mod:`.return_map`); what the generic workflows know of each model
(:mod:`.traits`); eigenvalues, the trivial ones removed, and discrete LQR
(:mod:`.stability`); the closed loop of a linear stride law (:mod:`.closed_loop`); the
models' stick figures (:mod:`stridemap.maps.drawing`)."""
from . import drawing, traits
from .drawing import Drawing, Ground
from .traits import ModelTraits, Seed, drawing_of, has_traits, register, traits_of
from .return_map import CONFIRM_FAILURES, STATUS, ReturnMap, Stride, Trajectory
from .stability import Stability, dlqr, stability
from .closed_loop import ClosedLoop, as_closed_loop

__all__ = ["drawing", "Drawing", "Ground", "drawing_of", "traits", "ModelTraits", "Seed", "has_traits", "register",
           "traits_of", "CONFIRM_FAILURES", "STATUS", "ReturnMap", "Stride", "Trajectory", "Stability", "dlqr", "stability", "ClosedLoop", "as_closed_loop"]
