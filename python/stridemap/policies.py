"""Stride policies: what the controller does each stride.

A policy object is model-agnostic until a :class:`~stridemap.ReturnMap` binds it to a
model (``policy.build(model)`` returns the C++ policy).

- :class:`FixedTouchdown` -- constant touchdown angles (``angle=`` for the SLIP,
  ``anterior=``/``posterior=`` for the bounding model), rad.
- :class:`SymmetricTouchdown` -- seed 003 eqs (32)-(33): at anterior liftoff
  ``gamma_p_td = -gamma_a_lo``; at posterior liftoff
  ``gamma_a_td = gamma_a_bar + c (gamma_p_lo_bar - gamma_p_lo)``.
- :class:`BoundingController` -- (32)-(33) plus the stance energy controller (35),
  ``tau = -K (E - E_bar) / dphi_bar`` held through each stance, and the velocity
  feedback (36), ``gamma_p_td = -gamma_a_lo + K_vel (xd_bar - xd)`` (seed 003, IV-B).
- :class:`VirtualPivot` -- seed 002's virtual pivot point policy for the Minitaur
  (defined in :mod:`stridemap.minitaur`).
- :class:`PronkPitchControl` -- seed 000's pitch control of the pronk by the touchdown-angle
  difference (defined in :mod:`stridemap.pronk_control`).
"""

from . import _core
from ._validate import finite as _finite
from .pronk_control import PronkPitchControl

__all__ = ["FixedTouchdown", "SymmetricTouchdown", "BoundingController", "VirtualPivot",
           "PronkPitchControl"]


class FixedTouchdown:
    """Constant touchdown angles (rad, from the vertical, toe ahead positive).

    ``FixedTouchdown(angle=0.3)`` for the SLIP;
    ``FixedTouchdown(anterior=0.20, posterior=0.26)`` for the bounding model.
    """

    def __init__(self, angle=None, *, anterior=None, posterior=None):
        if angle is not None and (anterior is not None or posterior is not None):
            raise TypeError("FixedTouchdown: give either angle= or anterior=/posterior=, not both")
        if angle is None and (anterior is None or posterior is None):
            raise TypeError("FixedTouchdown: give angle= (SLIP) or both anterior= and posterior= (Bounding)")
        self.angle = None if angle is None else _finite("angle", angle)
        self.anterior = None if anterior is None else _finite("anterior", anterior)
        self.posterior = None if posterior is None else _finite("posterior", posterior)

    def slots(self, model):
        if isinstance(model, _core.SLIP):
            if self.angle is None:
                raise ValueError("FixedTouchdown: the SLIP takes angle=")
            return ["touchdown_angle"], [self.angle]
        if isinstance(model, _core.Bounding):
            if self.anterior is None:
                raise ValueError("FixedTouchdown: the bounding model takes anterior= and posterior=")
            return ["touchdown_anterior", "touchdown_posterior"], [self.anterior, self.posterior]
        raise TypeError(f"FixedTouchdown: unsupported model {type(model).__name__}")

    def build(self, model):
        names, values = self.slots(model)
        return _core.FixedControls(model, names, values)

    def __repr__(self):
        if self.angle is not None:
            return f"FixedTouchdown(angle={self.angle!r})"
        return f"FixedTouchdown(anterior={self.anterior!r}, posterior={self.posterior!r})"


def _reference(gait):
    """BoundingGaitReference from a :class:`~stridemap.Gait` of the bounding model."""
    r = _core.BoundingGaitReference()
    r.gamma_a_td, r.gamma_p_td = (float(a) for a in gait.touchdown)
    r.gamma_p_lo = float(gait.liftoff[1])
    r.energy = float(gait.energy)
    r.dphi_a, r.dphi_p = (float(a) for a in gait.stance_sweep)
    # (36) compares the speed measured when gamma_p is chosen (anterior liftoff; the
    # flight speed) with its value on the gait at the same event.
    lo_a = [e for e in gait.events if e["guard"] == "liftoff_anterior"][0]
    r.forward_speed = float(lo_a["x"][3])
    return r


class BoundingController:
    """Seed 003, section IV: (32)-(33) with gain ``c``, energy controller (35) with gain
    ``K`` in [0, 1] and velocity feedback (36) with gain ``K_vel``, about ``gait``."""

    def __init__(self, gait, c, K=0.0, K_vel=0.0):
        from .gait import Gait
        self.c = _finite("c", c)
        self.K = _finite("K", K)
        self.K_vel = _finite("K_vel", K_vel)
        if self.K < 0:
            raise ValueError(f"K: must be >= 0, got {self.K}")
        if not isinstance(gait, Gait) or not isinstance(gait.model, _core.Bounding) \
                or gait.return_map.section_name != "anterior_touchdown":
            raise TypeError(f"gait: expected a Gait of sm.models.Bounding on the anterior_touchdown section, "
                            f"got {gait!r}")
        self.gait = gait

    def build(self, model):
        if not isinstance(model, _core.Bounding):
            raise TypeError(f"{type(self).__name__}: needs a Bounding model")
        return _core.BoundingController(model, _reference(self.gait), self.c, self.K, self.K_vel)

    def __repr__(self):
        return f"{type(self).__name__}(c={self.c}, K={self.K}, K_vel={self.K_vel})"


class SymmetricTouchdown(BoundingController):
    """Seed 003 eqs (32)-(33) with gain ``c`` about a symmetric ``gait``."""

    def __init__(self, gait, c):
        super().__init__(gait, c, 0.0, 0.0)

    def __repr__(self):
        return f"SymmetricTouchdown(c={self.c})"


from .minitaur import VirtualPivot  # noqa: E402  (defined with the Minitaur model)
