"""Constant touchdown angles: the passive policy of every model with touchdown slots."""
from .. import _core
from .._util.validate import finite as _finite

__all__ = ["FixedTouchdown", "touchdown_slots"]

#: The prefix of a model's touchdown slots among its internal names.
PREFIX = "touchdown_"


def touchdown_slots(model):
    """The internal slots of ``model`` that a touchdown policy writes: its internal names
    that start with ``touchdown_`` (``touchdown_angle`` for the SLIP,
    ``touchdown_anterior`` and ``touchdown_posterior`` for the bounding model)."""
    return [n for n in model.internal_names if n.startswith(PREFIX)]


class FixedTouchdown:
    """Constant touchdown angles (rad, from the vertical, toe ahead positive), written to
    the model's touchdown slots (:func:`stridemap.policies.fixed.touchdown_slots`), whatever the model.

    ``FixedTouchdown(angle=0.3)`` for a model with one touchdown slot (the SLIP, the test
    hopper); one keyword per slot ``touchdown_<leg>`` otherwise:
    ``FixedTouchdown(anterior=0.20, posterior=0.26)`` for the bounding model.
    """

    def __init__(self, angle=None, **legs):
        if angle is not None and legs:
            raise TypeError(f"FixedTouchdown: give either angle= or one angle per leg ({', '.join(legs)}=), "
                            "not both")
        if angle is None and not legs:
            raise TypeError("FixedTouchdown: give angle= (a model with one touchdown slot, such as the SLIP) or one "
                            "angle per leg (anterior= and posterior= for the bounding model)")
        self.angle = None if angle is None else _finite("angle", angle)
        self.legs = {k: _finite(k, v) for k, v in legs.items()}
        self.anterior = self.legs.get("anterior")
        self.posterior = self.legs.get("posterior")

    def slots(self, model):
        """The model's touchdown slots and the angle of each."""
        names = touchdown_slots(model)
        what = getattr(model, "name", type(model).__name__)
        if not names:
            raise TypeError(f"FixedTouchdown: the {what} model has no touchdown slots (internal names "
                            f"{PREFIX}*; it has {list(model.internal_names)})")
        legs = [n[len(PREFIX):] for n in names]
        need = "angle=" if len(names) == 1 else " and ".join(f"{leg}=" for leg in legs)
        if self.angle is not None:
            if len(names) != 1:
                raise ValueError(f"FixedTouchdown: the {what} model has the touchdown slots {names}: it takes "
                                 f"{need}, not angle=")
            return names, [self.angle]
        if sorted(self.legs) != sorted(legs):
            raise ValueError(f"FixedTouchdown: the {what} model has the touchdown slots {names}: it takes {need}, "
                             f"got {', '.join(f'{k}=' for k in self.legs)}")
        return names, [self.legs[leg] for leg in legs]

    def build(self, model):
        names, values = self.slots(model)
        return _core.FixedControls(model, names, values)

    def __repr__(self):
        if self.angle is not None:
            return f"FixedTouchdown(angle={self.angle!r})"
        return f"FixedTouchdown({', '.join(f'{k}={v!r}' for k, v in self.legs.items())})"
