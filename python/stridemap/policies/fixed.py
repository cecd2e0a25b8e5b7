"""Constant touchdown angles: the passive policy of every model with touchdown-angle
parameters."""
from .. import _core
from .._util.validate import finite as _finite

__all__ = ["FixedTouchdown"]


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
