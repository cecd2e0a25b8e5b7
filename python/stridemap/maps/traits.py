"""Model traits: what the generic gait workflows need to know about a model.

:func:`~stridemap.find_gait`, :func:`~stridemap.find_gaits`,
:func:`~stridemap.continue_family`, :class:`~stridemap.ReturnMap` (its default section)
and the plotting helpers know nothing about particular models; they read a
:class:`ModelTraits` registered once per model class with :func:`register`:

- ``default_section``: the section of the model's gaits;
- ``sections``: the sections :func:`~stridemap.find_gait` may return a gait on
  (the first is the default section; a gait is found there and re-expressed with
  ``to_section``);
- ``forward_speed``: the name of the section coordinate that is the forward speed
  (m/s) or, on a section that has none (the Minitaur's joint coordinates), of the
  state of the lifted section state ``Sigma(z)`` that is;
- ``gait_parameters``: the names of the touchdown angles (or other gait parameters)
  that a request fixes, each a parameter of the policy built by ``policy`` or a
  section coordinate (the pronk carries its commanded touchdown angles in the
  state), with their admissible open interval ``gait_parameter_range``;
- ``policy(values)``: the passive stride policy with those values (``None``: no
  policy);
- ``seeds``: built-in gaits (:class:`Seed`) from which requests are reached by
  continuation;
- ``trivial_eigenvalues``: the structural eigenvalues of a passive gait's ``DP``
  (1 for the conserved energy, 0 for a section that is a level set of a guard, 1
  for every conserved coordinate), removed before deciding stability; a tuple, or a
  dict by section (:meth:`ModelTraits.trivial`);
- ``free_coordinates``: the section coordinates a spread of starting guesses of
  :func:`~stridemap.find_gaits` varies, with their ranges;
- ``describe(P, z, stride)``: the model's extra :class:`~stridemap.Gait` fields
  (liftoff angles, stance sweeps, symmetry residual);
- ``symmetry``: the symmetry map where the model has one, as ``(G, guard)``:
  a passive gait is symmetric when ``G x_guard[1:] = z`` at the event ``guard``
  (seed 003, eq. 16, for the bounding model);
- ``in_domain(P, z, alpha)``: whether a section state is one the map can lift (used
  to reject Newton steps that leave the section);
- ``to_section(gait, section)``: a guess on another of ``sections`` from a gait on the
  default section;
- ``complete(P, z, touchdown)``: a starting guess made consistent with the section
  after :func:`~stridemap.find_gaits` has set its free coordinates (the bounding
  model's height on the touchdown level set), or ``None``;
- ``nominal_phases``: the phase cycles of the model's nominal gaits (the seed's gait),
  each a sequence of phase names in the order a stride visits them (any rotation):
  the gait classes (:mod:`stridemap.gaits.gait_class`) that the gait workflows accept by
  default; empty: every class.
- ``drawing``: the model's stick figure, a :class:`~stridemap.maps.drawing.Drawing`
  (points as functions of the state and the parameter vector, the segments, body,
  masses, toes and ground to draw), or a callable ``model -> Drawing`` for a figure that
  depends on the instance (its leg geometry, its terrain); read by
  :func:`drawing_of`, drawn by :func:`stridemap.plotting.animate` and
  :func:`stridemap.plotting.strobe`. ``None``: the model cannot be drawn.

A model without traits is a ``TypeError`` naming it. A new model registers its traits
next to its binding (``docs/adding_a_model.md``); no generic module is edited.
"""
from dataclasses import dataclass, field

import numpy as np

from .. import _core
from .drawing import Drawing

__all__ = ["ModelTraits", "Seed", "register", "traits_of", "has_traits", "drawing_of"]


@dataclass(frozen=True)
class Seed:
    """A built-in gait: fixed point ``z`` on the default section at forward speed
    ``speed`` with gait parameters ``gait_parameters``, for the model's physical
    parameters ``parameters`` (in ``model.parameter_names`` order)."""

    speed: float
    gait_parameters: tuple
    z: tuple
    parameters: tuple


def _always(P, z, alpha):
    return True


def _nothing(P, z, stride):
    return {}


@dataclass(frozen=True)
class ModelTraits:
    """The traits of a model class (see the module docstring)."""

    default_section: str
    forward_speed: str
    gait_parameters: tuple
    policy: object
    seeds: tuple = ()
    sections: tuple = ()
    trivial_eigenvalues: tuple = (1.0,)
    gait_parameter_range: tuple = (-np.pi / 2, np.pi / 2)
    speed_range: tuple = (0.0, np.inf)
    free_coordinates: dict = field(default_factory=dict)
    describe: object = _nothing
    symmetry: object = None
    in_domain: object = _always
    to_section: object = None
    complete: object = None
    nominal_phases: tuple = ()
    drawing: object = None

    def __post_init__(self):
        if not self.sections:
            object.__setattr__(self, "sections", (self.default_section,))
        if self.sections[0] != self.default_section:
            raise ValueError("sections: the first section must be the default section")
        if not callable(self.policy):
            raise TypeError("policy: expected a callable values -> policy (or None)")
        if isinstance(self.nominal_phases, str) or any(
                isinstance(c, str) or not all(isinstance(p, str) for p in c) or not c for c in self.nominal_phases):
            raise TypeError("nominal_phases: expected a tuple of phase cycles, each a non-empty sequence of "
                            f"phase names, got {self.nominal_phases!r}")
        if self.drawing is not None and not (isinstance(self.drawing, Drawing) or callable(self.drawing)):
            raise TypeError(f"drawing: expected a stridemap.maps.drawing.Drawing, a callable model -> Drawing "
                            f"or None, got {self.drawing!r}")

    def trivial(self, section):
        """The trivial eigenvalues of a passive gait on ``section``."""
        t = self.trivial_eigenvalues
        return tuple(t.get(section, ())) if isinstance(t, dict) else tuple(t)


_REGISTRY = {}


def register(cls, traits):
    """Registers ``traits`` (a :class:`ModelTraits`) for the model class ``cls`` and its
    subclasses (a later registration replaces an earlier one)."""
    if not (isinstance(cls, type) and issubclass(cls, _core.HybridSystem)):
        raise TypeError(f"cls: expected a stridemap model class (a HybridSystem), got {cls!r}")
    if not isinstance(traits, ModelTraits):
        raise TypeError(f"traits: expected a stridemap.maps.traits.ModelTraits, got {type(traits).__name__}")
    _REGISTRY[cls] = traits
    return traits


def has_traits(model):
    """Whether ``model`` (an instance) has registered traits."""
    return any(k in _REGISTRY for k in type(model).__mro__)


def traits_of(model):
    """The :class:`ModelTraits` of ``model`` (an instance); a ``TypeError`` naming the
    model if it has none."""
    if not isinstance(model, _core.HybridSystem):
        raise TypeError(f"model: expected a stridemap model, got {type(model).__name__}")
    for k in type(model).__mro__:
        if k in _REGISTRY:
            return _REGISTRY[k]
    raise TypeError(f"model: {model.name} ({type(model).__name__}) has no traits; register them with "
                    f"stridemap.maps.traits.register({type(model).__name__}, ModelTraits(...)) "
                    f"(docs/adding_a_model.md)")


def drawing_of(model):
    """The :class:`~stridemap.maps.drawing.Drawing` of ``model`` (an instance), from its
    traits; a ``TypeError`` naming the model if it has none."""
    d = traits_of(model).drawing
    if d is None:
        raise TypeError(f"model: {model.name} ({type(model).__name__}) has no drawing in its traits; give it one "
                        f"with ModelTraits(drawing=stridemap.maps.drawing.Drawing(...)) (docs/animation.md)")
    if not isinstance(d, Drawing):
        d = d(model)
        if not isinstance(d, Drawing):
            raise TypeError(f"model: the drawing of {model.name} returned {type(d).__name__}, not a Drawing")
    return d


def _model_traits(self):
    """The model's :class:`~stridemap.maps.traits.ModelTraits` (``TypeError`` if it has none)."""
    return traits_of(self)


_core.HybridSystem.traits = property(_model_traits)
