"""The virtual pivot point (VPP) stride policy of seed 002 for the Minitaur."""
import numpy as np

from .. import _core
from .._util import validate as check
from .._util.validate import finite as _finite

__all__ = ["VirtualPivot"]


class VirtualPivot:
    """Virtual pivot point stride policy (seed 002, (3.11)-(3.13)).

    Each stance force points from the toe at the pivot on the body mid-line at
    ``d_p``/``d_a`` (m) from the hip towards the CoM, its component along the leg the
    spring force ``k (l - |H - T|)``; ``d = 0`` is the passive gait. With
    ``symmetric=True`` (the reduced set alpha_3 of (4.8)) the anterior leg follows (4.7):
    ``l_a = l_p`` and ``theta_td_a = pi - theta_lo_p`` of the same stride; otherwise
    ``l_a`` and ``theta_td_a`` are parameters too (alpha_2). With ``thrust=True`` the
    thrust ratios ``p_p``, ``p_a`` of alpha_1 multiply the spring force in the
    decompression half of each stance (1 is passive). Stiffnesses in N/m, lengths in m,
    angles in rad (toe-to-hip vector from +x).
    """

    def __init__(self, k_p=2300.0, k_a=2300.0, d_p=0.0, d_a=0.0, l_p=0.2, theta_td_p=1.8294,
                 l_a=None, theta_td_a=None, symmetric=True, *, thrust=False, p_p=1.0, p_a=1.0):
        self.symmetric = check.flag("symmetric", symmetric)
        self.thrust = check.flag("thrust", thrust)
        self.values = {n: _finite(n, v) for n, v in (("k_p", k_p), ("k_a", k_a), ("d_p", d_p),
                                                     ("d_a", d_a), ("l_p", l_p),
                                                     ("theta_td_p", theta_td_p))}
        if self.symmetric:
            if l_a is not None or theta_td_a is not None:
                raise ValueError(f"l_a, theta_td_a: given by the symmetry (4.7) when symmetric=True, got l_a={l_a!r}, "
                                 f"theta_td_a={theta_td_a!r}")
        else:
            if l_a is None or theta_td_a is None:
                raise ValueError(f"l_a, theta_td_a: required when symmetric=False, got l_a={l_a!r}, "
                                 f"theta_td_a={theta_td_a!r}")
            self.values["l_a"] = _finite("l_a", l_a)
            self.values["theta_td_a"] = _finite("theta_td_a", theta_td_a)
        if self.thrust:
            self.values["p_p"] = _finite("p_p", p_p)
            self.values["p_a"] = _finite("p_a", p_a)
        elif _finite("p_p", p_p) != 1.0 or _finite("p_a", p_a) != 1.0:
            raise ValueError(f"p_p, p_a: need thrust=True, got p_p={p_p!r}, p_a={p_a!r}")
        for n in ("k_p", "k_a", "l_p", "l_a", "p_p", "p_a"):
            if n in self.values and not self.values[n] > 0:
                raise ValueError(f"{n}: must be > 0, got {self.values[n]}")

    @property
    def names(self):
        return list(self.values)

    def build(self, model):
        if not isinstance(model, _core.Minitaur):
            raise TypeError(f"VirtualPivot: needs a Minitaur model, got {type(model).__name__}")
        return _core.VirtualPivot(model, np.array(list(self.values.values())), self.symmetric,
                                  self.thrust)

    def __repr__(self):
        args = ", ".join(f"{k}={v!r}" for k, v in self.values.items())
        return f"VirtualPivot({args}, symmetric={self.symmetric}, thrust={self.thrust})"
