"""stridemap: hybrid dynamics of quadruped gaits.

Poincare return maps with exact Jacobians, periodic gaits, stability and stride
controllers, over a C++ core (SUNDIALS CVODES/ARKODE, Eigen, NLopt).

Quick start::

    import stridemap as sm
    m = sm.models.Bounding()
    g = sm.find_gait(m, forward_speed=1.2, touchdown=(0.20, 0.26))
    print(g.z, g.eigenvalues)
"""
from . import _core
from ._core import (
    StrideError,
    FallError,
    NoTouchdownError,
    NoLiftoffError,
    IntegratorError,
    InvalidStateError,
    SectionNotReachedError,
    ConstraintViolationError,
    ConvergenceError,
)
from . import models, plotting, policies
from . import constrained, walking
from . import basin
from .return_map import ReturnMap, Stride, Trajectory, STATUS
from .gait import Gait, MultipleGaitsWarning, fixed_point
from . import traits
from .gait_class import gait_class
from .gait_search import GaitSearch, NoGaitError, find_gait, find_gaits
from .stability import stability, dlqr
from . import closed_loop, continuation, determinant, factored
from .continuation import Family, continue_family
from .closed_loop import RootLocus, root_locus
from .factored import FactoredMap
from . import tuning
from . import sweep
from .tuning import tune, TuneResult
from .stride_lqr import StrideLqr

__version__ = "0.1.0"


def cmake_dir():
    """The directory of the installed CMake package config (``find_package(stridemap
    CONFIG)``, target ``stridemap::core``), for models built outside the project
    (docs/adding_a_model.md)."""
    from pathlib import Path
    return str(Path(__file__).resolve().parent / "lib" / "cmake" / "stridemap")

__all__ = [
    "models", "plotting", "policies", "constrained", "walking", "ReturnMap", "Stride", "Trajectory",
    "STATUS", "Gait", "MultipleGaitsWarning", "gait_class", "find_gait", "find_gaits", "GaitSearch", "NoGaitError", "traits", "fixed_point", "stability", "dlqr", "closed_loop", "continuation",
    "determinant", "factored", "Family", "continue_family", "RootLocus", "root_locus", "FactoredMap",
    "StrideError", "FallError", "NoTouchdownError",
    "NoLiftoffError", "IntegratorError", "InvalidStateError", "SectionNotReachedError",
    "ConstraintViolationError", "ConvergenceError", "basin", "cmake_dir", "tuning", "tune", "TuneResult", "StrideLqr",
]
