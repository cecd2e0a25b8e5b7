"""Per-stride diagnostics of the Minitaur (seed 002): motor torques and speeds
(tau = J^T F, (2.2)), ground reaction forces and the friction ratio, energy, the forward
progress of every phase and the phase order; the motor limits they are held to."""
import math
from dataclasses import dataclass, field

import numpy as np

from ... import _core
from ..._util import validate as check

__all__ = ["MotorLimits", "MOTOR_LIMITS", "StrideDiagnostics", "stride_diagnostics", "PHASE_ORDER"]


@dataclass(frozen=True)
class MotorLimits:
    """Limits of one Minitaur actuator, with the friction coefficient.

    The preset is the published Minitaur motor model of Tan et al., "Sim-to-Real:
    Learning Agile Locomotion For Quadruped Robots", RSS 2018, as released in
    bulletphysics/bullet3, ``examples/pybullet/gym/pybullet_envs/minitaur/envs/motor.py``:

    - torque: its empirical current-torque curve saturates at 3.5 N m (at 60 A);
    - speed: the no-load speed at its 16 V supply, V / K_t = 16 / 0.0954 = 167.7 rad/s.

    The thesis gives only the passive gait's peaks (2.1896 N m, 24.5164 rad/s), not the
    limits. The friction coefficient mu = 0.9 comes from section 2.1.
    """

    torque: float = 3.5                 #: N m
    speed: float = 16.0 / 0.0954        #: rad/s
    friction: float = 0.9               #: largest static friction coefficient


MOTOR_LIMITS = MotorLimits()


@dataclass
class StrideDiagnostics:
    """Per-sample and peak quantities of the strides of a simulation."""

    t: np.ndarray                #: s
    x: np.ndarray                #: torso states (N, 6)
    phase: list                  #: phase name per sample
    leg: list                    #: stance leg per sample ("anterior", "posterior" or None)
    tau: np.ndarray              #: motor torques (N, 2), N m (0 in flight)
    motor_speed: np.ndarray      #: motor speeds (N, 2), rad/s (0 in flight)
    grf: np.ndarray              #: ground reaction force on the robot (N, 2), N
    friction_ratio: np.ndarray   #: |GRF_h / GRF_v| (0 in flight)
    energy: np.ndarray           #: total energy, J
    q: np.ndarray = None         #: motor angles (N, 2) of the stance leg, rad (NaN in flight)
    toe: np.ndarray = None       #: toe position (N, 2) of the stance leg, m (NaN in flight)
    z: list = field(default_factory=list)        #: section states z_0 .. z_n
    phases: list = field(default_factory=list)   #: phase sequence of every stride
    progress: list = field(default_factory=list) #: forward distance of the CoM in each phase, m

    @property
    def peak_torque(self):
        return float(np.max(np.abs(self.tau)))

    @property
    def peak_speed(self):
        return float(np.max(np.abs(self.motor_speed)))

    @property
    def peak_friction_ratio(self):
        return float(np.max(self.friction_ratio))

    def within(self, limits=MOTOR_LIMITS):
        """Whether torques, speeds and friction stay inside ``limits``."""
        return (self.peak_torque <= limits.torque and self.peak_speed <= limits.speed
                and self.peak_friction_ratio <= limits.friction)


_STANCE = {"stance_anterior": ("anterior", False), "stance_posterior": ("posterior", False),
           "stance_anterior_thrust": ("anterior", True), "stance_posterior_thrust": ("posterior", True)}
#: The phase sequence of a bounding stride (Fig. 2.2), each stance split at maximum
#: compression.
PHASE_ORDER = ["flight_1", "stance_anterior", "stance_anterior_thrust", "flight_2",
               "stance_posterior", "stance_posterior_thrust"]


def stride_diagnostics(P, z0, strides=1, alphas=None, dense_dt=5e-4):
    """Simulates ``strides`` strides of the :class:`~stridemap.ReturnMap` ``P`` of a
    Minitaur from ``z0`` and evaluates motor torques and speeds (tau = J^T F, (2.2)),
    the ground reaction force and friction ratio, the energy, the forward progress of
    every phase and the phase order. ``alphas`` is a callable ``k, z -> alpha`` (or
    None for the map's own alpha); on a terrain the stride's ``start_x`` is set to the
    posterior toe of the previous stride.
    """
    m = getattr(P, "model", None)
    if not isinstance(m, _core.Minitaur):
        raise TypeError(f"P: expected a ReturnMap of a Minitaur model, got {P!r}")
    z0 = check.vector("z0", z0, P.dim)
    strides = check.count("strides", strides)
    if alphas is not None and not callable(alphas):
        raise TypeError(f"alphas: expected a callable k, z -> alpha or None, got {alphas!r}")
    dense_dt = check.nonnegative("dense_dt", dense_dt)
    if 0.0 < dense_dt < 1e-6:
        raise ValueError(f"dense_dt: must be 0 (integrator steps only) or >= 1e-6 s, got {dense_dt:g}")
    names = P.alpha_names
    i_start = names.index("start_x")
    phase_names = list(m.phase_names)
    ii = {n: m.internal_index(n) for n in m.internal_names}
    T, X, PH, LEG, TAU, DQ, GRF, FR, E, Q, TOE = [], [], [], [], [], [], [], [], [], [], []
    zs, seq, prog = [z0.copy()], [], []
    z = z0.copy()
    start_x, t_off = float(P.alpha[i_start]), 0.0
    for k in range(strides):
        alpha = P.alpha if alphas is None else check.vector("alphas(k, z)", alphas(k, z), len(names))
        alpha[i_start] = start_x
        ev, (t, x, ph) = P._map.trajectory(z, alpha, dense_dt)
        x = np.array(x)
        t = np.asarray(t)
        # The stance parameters of this stride (written by the policy at its start) are
        # in every event's p; the toes are placed at the touchdowns.
        events = ev.simulation.events
        pe = np.array(events[0].p)
        toes = {}
        for e in events:
            g = m.guard_names[e.guard]
            if g in ("touchdown_anterior", "touchdown_posterior"):
                key = g.split("_")[1]  # "anterior" or "posterior"
                l = e.p[ii[f"rest_length_{key}"]]
                th = e.p[ii[f"touchdown_{key}"]]
                s = 1.0 if key == "anterior" else -1.0
                L = alpha[names.index("hip_spacing")]
                hx = e.x[0] + 0.5 * s * L * math.cos(e.x[2])
                tx = hx - l * math.cos(th)
                toes[key] = (tx, m.terrain.height(tx))
        seq.append([phase_names[i] for i in ev.simulation.phases])
        xs_ev = [x[0, 0]] + [float(e.x[0]) for e in events]
        prog.append(list(np.diff(xs_ev)))
        for j in range(len(t)):
            name = phase_names[ph[j]]
            leg, thrust = _STANCE.get(name, (None, False))
            q = pe.copy()
            for key, (tx, ty) in toes.items():
                q[ii[f"toe_{key}_x"]], q[ii[f"toe_{key}_y"]] = tx, ty
            T.append(t[j] + t_off)
            X.append(x[j])
            PH.append(name)
            LEG.append(leg)
            E.append(m.energy(ph[j], x[j], q))
            if leg is None:
                TAU.append((0.0, 0.0)); DQ.append((0.0, 0.0)); GRF.append((0.0, 0.0)); FR.append(0.0)
                Q.append((math.nan, math.nan)); TOE.append((math.nan, math.nan))
                continue
            d = m.leg_load(leg, x[j], q, thrust)
            TAU.append((d["tau1"], d["tau2"]))
            DQ.append((d["dq1"], d["dq2"]))
            Q.append((d["q1"], d["q2"]))
            TOE.append(toes[leg])
            GRF.append((d["grf_x"], d["grf_y"]))
            # At touchdown and liftoff the force vanishes and the ratio is 0/0: no
            # friction is needed there, so forces below 1 mN count as ratio 0.
            FR.append(abs(d["grf_x"] / d["grf_y"]) if math.hypot(d["grf_x"], d["grf_y"]) > 1e-3 else 0.0)
        t_off = T[-1]
        start_x = toes["posterior"][0]
        z = np.array(ev.z)
        zs.append(z.copy())
    return StrideDiagnostics(t=np.array(T), x=np.array(X), phase=PH, leg=LEG, tau=np.array(TAU),
                             motor_speed=np.array(DQ), grf=np.array(GRF),
                             friction_ratio=np.array(FR), energy=np.array(E), q=np.array(Q),
                             toe=np.array(TOE), z=zs, phases=seq,
                             progress=prog)
