"""Scenarios of seed 000 (Figs 4-7): the controlled pronk over a commanded speed
profile, stride by stride, with the per-stride records the figures plot.

The C++ stride policy is memoryless (a function of the state at each event), so its
steady-state speed has a small offset from the command (the neutral-point estimate is
approximate). The scenario driver removes it with an outer integral loop over strides:
the speed given to the policy at stride n is ``xd_cmd + speed_integral_gain * sum of
(xd_cmd - xd_apex)`` over the previous strides (our design; documented in
docs/pronking.md).
"""
from dataclasses import dataclass, field

import numpy as np

from ... import _core
from ..._util import validate as check
from ...policies.pronking import PronkPitchControl
from ...maps.return_map import ReturnMap

__all__ = ["ScenarioResult", "speed_profile", "run_scenario", "steady_gait"]


@dataclass
class ScenarioResult:
    """Per-stride records of a scenario (arrays of length ``strides``, apex values after
    each stride)."""

    commanded_speed: np.ndarray           #: xd_cmd of the stride, m/s
    z: np.ndarray                         #: apex states after each stride (strides, 6)
    gamma_b_td: np.ndarray                #: back touchdown angle used by the stride, rad
    gamma_f_td: np.ndarray                #: front touchdown angle used by the stride, rad
    torque: np.ndarray                    #: stance hip torque of the stride (each leg), N m
    phases: list = field(default_factory=list)   #: phase names of each stride
    fell: bool = False                    #: a stride failed (fall or other StrideError)
    failure: str = ""                     #: the error message if it did
    #: with ``dense_dt``: the largest |pitch| of each stride's dense trajectory, rad
    dense_pitch: np.ndarray = None

    @property
    def strides(self):
        return len(self.commanded_speed)

    @property
    def gamma_dif(self):
        """gamma_b_td - gamma_f_td per stride, rad."""
        return self.gamma_b_td - self.gamma_f_td

    def summary(self, settle=8):
        """The numbers the example writes: pitch and gamma_dif extremes (deg), the range
        of commanded and reached speeds, strides, fell; and the worst speed error over
        the strides that are ``settle`` strides after a change of the command."""
        xd = self.z[:, 2]
        steady = np.zeros(self.strides, dtype=bool)
        last_change = 0
        for i in range(self.strides):
            if i > 0 and self.commanded_speed[i] != self.commanded_speed[i - 1]:
                last_change = i
            steady[i] = i - last_change >= settle
        err = np.abs(xd - self.commanded_speed)[steady]
        out = dict(
            max_abs_apex_pitch_deg=float(np.degrees(np.max(np.abs(self.z[:, 1])))) if self.strides else float("nan"),
            max_abs_gamma_dif_deg=float(np.degrees(np.max(np.abs(self.gamma_dif)))) if self.strides else float("nan"),
            speed_range_m_s=[float(min(self.commanded_speed.min(), xd.min())),
                             float(max(self.commanded_speed.max(), xd.max()))] if self.strides else [],
            max_steady_speed_error_m_s=float(err.max()) if err.size else float("nan"),
            strides=int(self.strides), fell=bool(self.fell))
        if self.dense_pitch is not None:
            out["max_abs_dense_pitch_deg"] = (float(np.degrees(np.max(self.dense_pitch))) if len(self.dense_pitch)
                                              else float("nan"))
        return out


def speed_profile(low=0.35, high=1.3, hold=12, ramp_strides=40, steps=5):
    """A staircase from ``low`` to ``high`` m/s in ``steps`` steps over ``ramp_strides``
    strides, with ``hold`` strides at each end: the command of Fig 4 (0.35 to 1.3 m/s)."""
    low, high = check.finite("low", low), check.finite("high", high)
    hold = check.count("hold", hold, minimum=0)
    ramp_strides = check.count("ramp_strides", ramp_strides)
    steps = check.count("steps", steps)
    levels = np.linspace(low, high, steps + 1)
    per = max(1, ramp_strides // steps)
    out = [low] * hold
    for v in levels[1:]:
        out += [float(v)] * per
    out += [high] * hold
    return np.array(out)


def _pronking(model):
    if not isinstance(model, _core.Pronking):
        raise TypeError(f"model: expected a sm.models.Pronking, got {type(model).__name__}")


def _alpha_index(P, name):
    """Index of a policy parameter in P.alpha (the policy's come after the model's)."""
    names = P.alpha_names
    return len(names) - 1 - names[::-1].index(name)


def steady_gait(model, policy, z0, strides=60, tol=1e-9):
    """Iterates the controlled map from z0 until the apex state stops changing; returns
    (z, eigenvalues of the exact Jacobian there, ReturnMap)."""
    _pronking(model)
    if not isinstance(policy, PronkPitchControl):
        raise TypeError(f"policy: expected a PronkPitchControl, got {type(policy).__name__}")
    strides = check.count("strides", strides)
    tol = check.positive("tol", tol)
    P = ReturnMap(model, policy, rtol=1e-11, atol=1e-11)
    z = check.vector("z0", z0, P.dim)
    for _ in range(strides):
        z1 = P(z)
        if np.max(np.abs(z1 - z)) < tol:
            z = z1
            break
        z = z1
    z1, J = P.jacobian(z)
    return z, np.linalg.eigvals(J), P


def run_scenario(model, speeds, z0=None, *, apex_height=0.29, speed_integral_gain=0.5,
                 pitch_control=True, controller_model=None, speed_gain=0.15, energy_gain=0.5,
                 seed_law_gain=1.0, pitch_gain=0.0, pitch_rate_gain=0.0, map_options=None, dense_dt=None):
    """Runs ``len(speeds)`` strides of ``model`` under :class:`PronkPitchControl` with the
    commanded speed ``speeds[n]`` at stride n. Stops at the first failed stride
    (``fell=True``). ``seed_law_gain``, ``pitch_gain`` and ``pitch_rate_gain`` are the
    policy's leg-positioning pitch feedback (the defaults are the seed's controller).
    ``map_options``: keyword arguments of the :class:`ReturnMap` (integrator, rtol, atol,
    confirm_failures, ...; default: its defaults).

    ``dense_dt`` (s): also samples each stride's trajectory (every ``dense_dt``, at every
    integrator step and event; :meth:`ReturnMap.simulate` from the same apex state and
    parameters) and records its largest |pitch| in ``dense_pitch``: the pitch between two
    apexes, which the apex record misses. It costs a second run of each stride."""
    _pronking(model)
    speeds = check.vector("speeds", speeds)
    if len(speeds) == 0:
        raise ValueError("speeds: expected at least one commanded speed")
    speed_integral_gain = check.finite("speed_integral_gain", speed_integral_gain)
    policy = PronkPitchControl(speeds[0], apex_height, speed_gain=speed_gain,
                               energy_gain=energy_gain, pitch_control=pitch_control,
                               controller_model=controller_model, seed_law_gain=seed_law_gain,
                               pitch_gain=pitch_gain, pitch_rate_gain=pitch_rate_gain)
    if map_options is not None and not isinstance(map_options, dict):
        raise TypeError(f"map_options: expected a dict of ReturnMap options, got {type(map_options).__name__}")
    dense_dt = check.optional(check.positive, "dense_dt", dense_dt)
    P = ReturnMap(model, policy, **(map_options or {}))
    iv = _alpha_index(P, "forward_speed")
    ith = model.state_names.index("theta")
    alpha = P.alpha
    if z0 is None:
        q = dict(zip(model.parameter_names, model.parameter_values))
        g = float(np.arcsin(min(0.9, speeds[0] * np.pi * np.sqrt(q["body_mass"] / (2 * q["stiffness"]))
                                / (2 * q["leg_length"]))))
        z0 = [apex_height, 0.0, speeds[0], 0.0, g, g]
    z = check.vector("z0", z0, P.dim)
    rec = dict(cmd=[], z=[], gb=[], gf=[], tau=[], phases=[], dense=[])
    integral = 0.0
    fell, failure = False, ""
    for v in speeds:
        alpha[iv] = v + speed_integral_gain * integral
        try:
            s = P.evaluate(z, alpha)
            if dense_dt is not None:
                traj = P.simulate(z, 1, dense_dt=dense_dt, alpha=alpha)
        except _core.StrideError as e:
            fell, failure = True, f"{type(e).__name__}: {e}"
            break
        if dense_dt is not None:
            rec["dense"].append(float(np.max(np.abs(traj.x[:, ith]))))
        taus = [e["p"][model.internal_index("torque_back")] for e in s.events if e["guard"].startswith("liftoff")]
        rec["cmd"].append(v)
        rec["gb"].append(z[4])
        rec["gf"].append(z[5])
        rec["tau"].append(taus[-1] if taus else np.nan)
        rec["phases"].append(s.phases)
        z = s.z
        rec["z"].append(z)
        integral += v - z[2]
    return ScenarioResult(commanded_speed=np.array(rec["cmd"]), z=np.array(rec["z"]).reshape(-1, 6),
                          gamma_b_td=np.array(rec["gb"]), gamma_f_td=np.array(rec["gf"]),
                          torque=np.array(rec["tau"]), phases=rec["phases"], fell=fell, failure=failure,
                          dense_pitch=None if dense_dt is None else np.array(rec["dense"]))
