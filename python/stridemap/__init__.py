"""stridemap: hybrid dynamics of quadruped gaits.

Poincare return maps with exact Jacobians, periodic gaits, stability and stride
controllers, over a C++ core (SUNDIALS CVODES/ARKODE, Eigen, NLopt).

Quick start::

    import stridemap as sm
    m = sm.models.Bounding()
    g = sm.find_gait(m, forward_speed=1.2, touchdown=(0.20, 0.26))
    print(g.z, g.eigenvalues)

The package is in rooms, each importing only the rooms above it in this table
(docs/architecture.md):

==========================  =================================================================
room                        what it holds (the main names re-exported here)
==========================  =================================================================
``_core``                   the C++ extension; the exceptions (:class:`StrideError`, ...)
``_util``                   validation, progress bar, chunked engine and store (private)
``maps``                    :class:`ReturnMap`, :class:`Stride`, :class:`Trajectory`,
                            :data:`STATUS`, :mod:`traits`, :func:`stability`, :func:`dlqr`,
                            ``maps.ClosedLoop``
``policies``                :class:`~policies.FixedTouchdown`, ``BoundingController``,
                            ``SymmetricTouchdown``, ``PronkPitchControl``, ``VirtualPivot``
``models``                  ``SLIP``, ``Bounding``, ``Pronking``, ``Minitaur``, ``parameters``
``gaits``                   :func:`fixed_point`, :class:`Gait`, :func:`gait_class`,
                            :func:`find_gait`, :func:`find_gaits`, :class:`GaitSearch`,
                            :mod:`continuation` (:func:`continue_family`, :class:`Family`)
``analysis``                :mod:`basin` (Taylor, SOS and sampled basins),
                            :mod:`constrained` (constrained dynamics)
``control``                 :class:`StrideLqr`, :mod:`tuning` (:func:`tune`,
                            :class:`TuneResult`, robust objectives)
``sweep``                   ``sweep.run``, ``sweep.gaits``, ``sweep.open_store``
``plotting``                trajectories, eigenvalues, families; ``animate``, ``strobe``
                            (a model's stick figure, from its traits)
``studies``                 one package per paper: ``bounding`` (seed 003), ``pronking``
                            (seed 000), ``minitaur`` (seed 002), ``walking`` (seed 001)
==========================  =================================================================

The studies' modules used to sit at the top (``sm.minitaur``, ``sm.pronking``,
``sm.factored``, ``sm.root_locus``, ...); those names still work, with a
``DeprecationWarning`` naming their place under :mod:`stridemap.studies`.
"""
from pathlib import Path as _Path

# -- the C++ core and its exceptions ----------------------------------------------------------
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

# -- maps: return maps, traits, stability ----------------------------------------------------
from . import maps
from .maps import traits
from .maps import ReturnMap, Stride, Trajectory, STATUS, stability, dlqr

# -- policies and models ---------------------------------------------------------------------
from . import policies
from . import models

# -- gaits: fixed points, gait search, continuation -----------------------------------------
from . import gaits
from .gaits import continuation
from .gaits import Gait, MultipleGaitsWarning, fixed_point, gait_class
from .gaits import GaitSearch, NoGaitError, find_gait, find_gaits
from .gaits import Family, continue_family

# -- analysis: basins of attraction, constrained dynamics -----------------------------------
from . import analysis
from .analysis import basin, constrained

# -- control: stride LQR, tuning -------------------------------------------------------------
from . import control
from .control import tuning
from .control import StrideLqr, tune, TuneResult

# -- sweeps and plots ------------------------------------------------------------------------
from . import sweep
from . import plotting

# -- the studies, one package per paper ------------------------------------------------------
from . import studies

from ._util.deprecation import moved as _moved

__version__ = "0.1.0"


def cmake_dir():
    """The directory of the installed CMake package config (``find_package(stridemap
    CONFIG)``, target ``stridemap::core``), for models built outside the project
    (docs/adding_a_model.md)."""
    return str(_Path(__file__).resolve().parent / "lib" / "cmake" / "stridemap")


#: Names of the flat package that now live in a room or a study.
__getattr__ = _moved("stridemap", {
    # studies
    "closed_loop": "stridemap.studies.bounding.closed_loop",
    "determinant": "stridemap.studies.bounding.determinant",
    "factored": "stridemap.studies.bounding.factored",
    "FactoredMap": "stridemap.studies.bounding:FactoredMap",
    "RootLocus": "stridemap.studies.bounding:RootLocus",
    "root_locus": "stridemap.studies.bounding:root_locus",
    "minitaur": "stridemap.studies.minitaur",
    "minitaur_tuning": "stridemap.studies.minitaur.tuning",
    "pronking": "stridemap.studies.pronking",
    "pronk_scenarios": "stridemap.studies.pronking.scenarios",
    "pronk_tuning": "stridemap.studies.pronking.tuning",
    "walking": "stridemap.studies.walking",
    # modules of the generic rooms
    "pronk_control": "stridemap.policies.pronking",
    "return_map": "stridemap.maps.return_map",
    "gait": "stridemap.gaits.gait",
    "gait_search": "stridemap.gaits.search",
    "homotopy": "stridemap.gaits.homotopy",
    "stride_lqr": "stridemap.control.stride_lqr",
})

__all__ = [
    "StrideError", "FallError", "NoTouchdownError", "NoLiftoffError", "IntegratorError", "InvalidStateError",
    "SectionNotReachedError", "ConstraintViolationError", "ConvergenceError",
    "maps", "traits", "ReturnMap", "Stride", "Trajectory", "STATUS", "stability", "dlqr",
    "policies", "models",
    "gaits", "continuation", "Gait", "MultipleGaitsWarning", "fixed_point", "gait_class", "GaitSearch",
    "NoGaitError", "find_gait", "find_gaits", "Family", "continue_family",
    "analysis", "basin", "constrained",
    "control", "tuning", "StrideLqr", "tune", "TuneResult",
    "sweep", "plotting", "studies", "cmake_dir",
]
