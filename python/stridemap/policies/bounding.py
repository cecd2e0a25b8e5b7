"""The stride controllers of seed 003 for the bounding model (Scout II):

- :class:`SymmetricTouchdown` -- eqs (32)-(33): at anterior liftoff
  ``gamma_p_td = -gamma_a_lo``; at posterior liftoff
  ``gamma_a_td = gamma_a_bar + c (gamma_p_lo_bar - gamma_p_lo)``.
- :class:`BoundingController` -- (32)-(33) plus the stance energy controller (35),
  ``tau = -K (E - E_bar) / dphi_bar`` held through each stance, and the velocity
  feedback (36), ``gamma_p_td = -gamma_a_lo + K_vel (xd_bar - xd)`` (seed 003, IV-B).
"""
from .. import _core
from .._util.validate import finite as _finite
from ..maps.return_map import ReturnMap

__all__ = ["BoundingController", "SymmetricTouchdown"]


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
        self.c = _finite("c", c)
        self.K = _finite("K", K)
        self.K_vel = _finite("K_vel", K_vel)
        if self.K < 0:
            raise ValueError(f"K: must be >= 0, got {self.K}")
        # a Gait (stridemap.gaits, a floor above): a fixed point on a ReturnMap
        if not isinstance(getattr(gait, "return_map", None), ReturnMap) \
                or not isinstance(getattr(gait, "model", None), _core.Bounding) \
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
