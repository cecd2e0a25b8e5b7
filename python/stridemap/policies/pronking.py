"""The pronking controller of seed 000: pitch control by the difference of the touchdown
angles, (15)-(21), with our speed and height law for their sum and the stance torque.
See ``cpp/include/stridemap/control/pronk_pitch_control.hpp`` for the equations."""
import math

from .. import _core
from .._util import validate as check
from .._util.validate import finite as _finite

__all__ = ["PronkPitchControl"]


class PronkPitchControl:
    """Pitch control of the pronk (seed 000).

    - ``gamma_dif`` from (18) with a0, a1 computed exactly from (14) and
      ``thetad_lo_des`` from (20)-(21), limited to ``|gamma_dif| <= max_gamma_dif``
      (10 deg); ``pitch_control=False`` holds ``gamma_dif = 0``;
    - leg-positioning pitch feedback (ours): ``gamma_dif = seed_law_gain * (18) +
      pitch_gain * theta_td + pitch_rate_gain * thetad_td`` with the touchdown pitch
      state predicted at liftoff, limited to ``max_gamma_dif``; the defaults (1, 0, 0)
      are the seed's controller. These three are policy parameters, so the exact map
      gives their parameter Jacobian;
    - ``gamma_sum / 2 = asin(xd T_st / 2L) + speed_gain (xd - forward_speed)``;
    - the stance torque returns ``energy_gain`` of the energy error (target: the apex
      height ``apex_height`` at ``forward_speed``) plus the estimated damping loss.

    ``controller_model`` (a dict of parameter overrides, or a
    :class:`~stridemap.models.Pronking`) is the model the controller believes in; by
    default the plant's own (Fig 7 of the seed uses 10 % overestimates).
    """

    def __init__(self, forward_speed=0.8, apex_height=0.29, *, speed_gain=0.15,
                 energy_gain=0.5, max_gamma_dif=math.radians(10.0), pitch_control=True,
                 controller_model=None, seed_law_gain=1.0, pitch_gain=0.0, pitch_rate_gain=0.0):
        self.forward_speed = _finite("forward_speed", forward_speed)
        self.apex_height = check.positive("apex_height", apex_height)
        self.speed_gain = _finite("speed_gain", speed_gain)
        self.energy_gain = _finite("energy_gain", energy_gain)
        self.max_gamma_dif = check.number("max_gamma_dif", max_gamma_dif, minimum=0.0, maximum=math.pi / 2,
                                          exclusive=True)
        self.pitch_control = check.flag("pitch_control", pitch_control)
        self.seed_law_gain = _finite("seed_law_gain", seed_law_gain)
        self.pitch_gain = _finite("pitch_gain", pitch_gain)
        self.pitch_rate_gain = _finite("pitch_rate_gain", pitch_rate_gain)
        if controller_model is not None and not isinstance(controller_model, (_core.Pronking, dict)):
            raise TypeError("controller_model: expected a dict of parameter overrides or a Pronking model, "
                            f"got {type(controller_model).__name__}")
        self.controller_model = controller_model

    def _controller_parameters(self, model):
        values = dict(zip(model.parameter_names, model.parameter_values))
        cm = self.controller_model
        if isinstance(cm, _core.Pronking):
            values = dict(zip(cm.parameter_names, cm.parameter_values))
        elif cm is not None:
            unknown = set(cm) - set(values)
            if unknown:
                raise TypeError(f"controller_model: unknown parameters {sorted(unknown)}")
            values.update({k: _finite(k, v) for k, v in cm.items()})
        q = _core.PronkingParameters()
        for k, v in values.items():
            setattr(q, k, v)
        return q

    def build(self, model):
        if not isinstance(model, _core.Pronking):
            raise TypeError(f"PronkPitchControl: needs a Pronking model, got {type(model).__name__}")
        g = _core.PronkControlGains()
        g.forward_speed = self.forward_speed
        g.apex_height = self.apex_height
        g.speed_gain = self.speed_gain
        g.energy_gain = self.energy_gain
        g.max_gamma_dif = self.max_gamma_dif
        g.seed_law_gain = self.seed_law_gain
        g.pitch_gain = self.pitch_gain
        g.pitch_rate_gain = self.pitch_rate_gain
        return _core.PronkPitchControl(model, self._controller_parameters(model), g, self.pitch_control)

    def __repr__(self):
        return (f"PronkPitchControl(forward_speed={self.forward_speed}, apex_height={self.apex_height}, "
                f"speed_gain={self.speed_gain}, energy_gain={self.energy_gain}, "
                f"pitch_control={self.pitch_control}, seed_law_gain={self.seed_law_gain}, "
                f"pitch_gain={self.pitch_gain}, pitch_rate_gain={self.pitch_rate_gain})")
