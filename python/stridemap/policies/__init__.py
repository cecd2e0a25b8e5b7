"""Stride policies: what the controller does each stride, one file per family of C++
controllers (``cpp/include/stridemap/control/``).

A policy object is model-agnostic until a :class:`~stridemap.ReturnMap` binds it to a
model (``policy.build(model)`` returns the C++ policy).

- :class:`FixedTouchdown` -- constant touchdown angles (``angle=`` for the SLIP,
  ``anterior=``/``posterior=`` for the bounding model), rad (:mod:`.fixed`).
- :class:`SymmetricTouchdown`, :class:`BoundingController` -- seed 003's touchdown law
  (32)-(33), energy controller (35) and velocity feedback (36) (:mod:`.bounding`).
- :class:`PronkPitchControl` -- seed 000's pitch control of the pronk by the
  touchdown-angle difference (:mod:`.pronking`).
- :class:`VirtualPivot` -- seed 002's virtual pivot point policy for the Minitaur
  (:mod:`.minitaur`).
"""
from .fixed import FixedTouchdown
from .bounding import BoundingController, SymmetricTouchdown
from .pronking import PronkPitchControl
from .minitaur import VirtualPivot

__all__ = ["FixedTouchdown", "SymmetricTouchdown", "BoundingController", "VirtualPivot", "PronkPitchControl"]
