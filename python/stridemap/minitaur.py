"""The Minitaur bounding model of seed 002 (a thesis): massless virtual spring legs
on five-bar linkages, the virtual pivot point (VPP) stride policy, discrete LQR on
the return map, and the per-stride diagnostics (motor torques and speeds, friction).

Conventions (SI units; the C++ header ``models/minitaur.hpp`` is the reference):

- state ``x = (x, y, theta, xd, yd, thetad)`` of the torso (pitch counter-clockwise);
- leg angles: the toe-to-hip vector from the ground's +x axis, pi/2 vertical;
- section ``"posterior_liftoff"``: ``z = (q1p, q2p, q3, dq1p, dq2p, dq3)`` (Table 2.1);
- default preset: half of Table 2.2's torso (2.3 kg, 0.027232 kg m^2), the torso whose
  fixed points the thesis' tables are; :meth:`Minitaur.full_torso` gives Table 2.2's.

Quick start::

    import stridemap as sm
    m = sm.models.Minitaur()
    pol = sm.policies.VirtualPivot(k_p=2300, k_a=2300, d_p=0, d_a=0, l_p=0.2, theta_td_p=1.8294)
    P = sm.ReturnMap(m, pol)
    x1, A = P.jacobian([3.1784, 0.1305, 0.0288, -16.6392, 12.4912, -6.7321])
"""
import math
from dataclasses import dataclass, field

import numpy as np

from . import _core
from . import _validate as check
from ._validate import finite as _finite
from .stride_lqr import StrideLqr
from .traits import ModelTraits, Seed, register

__all__ = [
    "Minitaur", "VirtualPivot", "FiveBarLeg", "Terrain", "MotorLimits", "MOTOR_LIMITS",
    "DLQR_Q_4_4", "DLQR_R_4_4", "StrideDiagnostics", "stride_diagnostics", "VppDlqr",
    "ALPHA_SETS", "PHASE_ORDER", "stepped_map", "recovers", "max_step_down", "thesis_tables",
]

def thesis_tables():
    """The tables of seed 002 (the thesis), transcribed into ``data/minitaur_fixed_points.json``
    (its ``source`` field cites them): Tables 4.1-4.4, the fixed points (4.1) and the
    eigenvalues (4.2), (4.5), (4.6), (4.9)."""
    import json
    import pathlib
    return json.loads((pathlib.Path(__file__).parent / "data" / "minitaur_fixed_points.json").read_text())


FiveBarLeg = _core.FiveBarLeg
Terrain = _core.Terrain


class Minitaur(_core.Minitaur):
    """Sagittal Minitaur with massless virtual spring legs (seed 002).

    Defaults: the half-torso preset (2.3 kg, 0.027232 kg m^2; hip spacing 0.4344 m;
    g = 9.8), the five-bar leg l_u = 0.1, l_l = 0.2, l_f = 0.025 m, flat terrain.
    ``start_x`` (m) is where the posterior toe stands at the start of a stride; it only
    matters on a terrain that is not flat.
    """

    def __init__(self, mass=2.3, inertia=0.027232, hip_spacing=0.4344, gravity=9.8, start_x=0.0,
                 *, leg=None, terrain=None):
        args = {name: check.positive(name, v) for name, v in (
            ("mass", mass), ("inertia", inertia), ("hip_spacing", hip_spacing), ("gravity", gravity))}
        args["start_x"] = _finite("start_x", start_x)
        if leg is not None and not isinstance(leg, _core.FiveBarLeg):
            raise TypeError(f"leg: expected sm.models.FiveBarLeg, got {check.show(leg)} ({type(leg).__name__})")
        if terrain is not None and not isinstance(terrain, _core.Terrain):
            raise TypeError(f"terrain: expected sm.models.Terrain, got {check.show(terrain)} ({type(terrain).__name__})")
        super().__init__(**args, leg=leg if leg is not None else _core.FiveBarLeg(),
                         terrain=terrain if terrain is not None else _core.Terrain())

    @classmethod
    def full_torso(cls, **kwargs):
        """The full torso of Table 2.2 (4.6 kg, 0.054464 kg m^2)."""
        return cls(mass=4.6, inertia=0.054464, **kwargs)

    @classmethod
    def step_down(cls, depth, at, **kwargs):
        """The half-torso preset on a step down of ``depth`` (m) at x = ``at`` (m)."""
        return cls(terrain=_core.Terrain.step(_finite("at", at), _finite("depth", depth)), **kwargs)


#: The input parameter sets of (4.8) as names of VirtualPivot parameters (alpha_1 needs
#: ``symmetric=False, thrust=True``, alpha_2 ``symmetric=False``, alpha_3 and alpha_4 work
#: with either policy; alpha_4 keeps l and theta_td at their nominal values).
ALPHA_SETS = {
    "alpha_1": ("k_p", "k_a", "d_p", "d_a", "l_p", "theta_td_p", "l_a", "theta_td_a", "p_p", "p_a"),
    "alpha_2": ("k_p", "k_a", "d_p", "d_a", "l_p", "theta_td_p", "l_a", "theta_td_a"),
    "alpha_3": ("k_p", "k_a", "d_p", "d_a", "l_p", "theta_td_p"),
    "alpha_4": ("k_p", "k_a", "d_p", "d_a"),
}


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

#: DLQR weights (4.4): Q on z, and R as 1/max|beta_i|^2 on alpha_1 = (k_p, k_a, d_p, d_a,
#: l_p, theta_td_p, l_a, theta_td_a, p_p, p_a), the first ten of the twelve entries the
#: thesis' (4.4) lists (the last two, 1/2^2, have no input and are dropped).
DLQR_Q_4_4 = np.diag([4.0, 4.0, 4.0, 0.01, 0.01, 0.01])
_R_SCALE = {"k_p": 4000.0, "k_a": 4000.0, "d_p": 0.2, "d_a": 0.2, "l_p": 0.22, "theta_td_p": 2.0,
            "l_a": 0.22, "theta_td_a": 2.0, "p_p": 2.0, "p_a": 2.0}


def DLQR_R_4_4(names):
    """R of (4.4) for the inputs ``names`` (a subset of alpha_2)."""
    return np.diag([1.0 / _R_SCALE[n] ** 2 for n in names])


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


class VppDlqr(StrideLqr):
    """Discrete LQR on the return map (3.23)-(3.26): ``A = dP/dx``, ``B = dP/dalpha``
    (the columns of the inputs ``inputs``, a subset of the policy's parameters) at the
    fixed point ``z_star``, gain ``K`` from ``sm.dlqr`` with weights ``Q``, ``R``
    (default (4.4)), and the stride law ``alpha[k] = r - K (x[k] - p)``: the generic
    :class:`stridemap.stride_lqr.StrideLqr` with the thesis' weights, on a Minitaur under
    :class:`VirtualPivot`, and with the Minitaur's stride bookkeeping in :meth:`run`.
    """

    def __init__(self, P, z_star, inputs=None, Q=None, R=None):
        if not isinstance(getattr(P, "model", None), _core.Minitaur) or not isinstance(P.policy, VirtualPivot):
            raise TypeError(f"P: expected a ReturnMap of a Minitaur under VirtualPivot, got {P!r}")
        if isinstance(inputs, str):
            raise TypeError(f"inputs: expected a list of policy parameter names, got {inputs!r}")
        names = [check.choice("inputs", n, P.policy.names) for n in inputs] if inputs is not None \
            else list(P.policy.names)
        if not names or len(set(names)) != len(names):
            raise ValueError(f"inputs: expected distinct policy parameter names, got {names}")
        super().__init__(P, z_star, inputs=names, Q=DLQR_Q_4_4 if Q is None else Q,
                         R=DLQR_R_4_4(names) if R is None else R)

    def run(self, z0, strides, P=None):
        """Closed-loop section states z_0 .. z_strides on the map ``P`` (default: the
        linearisation's map; pass a map of the same model on another terrain), with the
        posterior toe of each stride carried over as the next ``start_x``."""
        if P is not None and P.alpha_names != self.P.alpha_names:
            raise ValueError(f"P: expected a map with the parameters {self.P.alpha_names}, got {P.alpha_names}")
        d = stride_diagnostics(P or self.P, z0, strides, alphas=self.alpha, dense_dt=0.0)
        return np.array(d.z)


def _on_terrain(P, terrain):
    """The map P of a Minitaur (same parameters, leg, policy, section and integration
    options) on another terrain."""
    from .return_map import ReturnMap
    m = P.model
    q = dict(zip(m.parameter_names, m.parameter_values))
    model = Minitaur(q["mass"], q["inertia"], q["hip_spacing"], q["gravity"], q["start_x"],
                     leg=m.leg, terrain=terrain)
    o = P._map.options
    return ReturnMap(model, P.policy, P.section_name, integrator=P.integrator, rtol=o.rtol, atol=o.atol,
                     max_phase_time=o.max_phase_time, max_steps=o.max_steps, max_step=o.max_step,
                     max_events=o.max_events)


def _controller(controller):
    if not isinstance(controller, VppDlqr):
        raise TypeError(f"controller: expected a minitaur.VppDlqr, got {type(controller).__name__}")
    return controller


def stepped_map(controller, depth, at):
    """The return map of ``controller`` (a :class:`VppDlqr`) on its own model with the
    ground stepping down by ``depth`` (m, >= 0) at x = ``at`` (m); flat ground for 0."""
    _controller(controller)
    depth = check.nonnegative("depth", depth)
    at = check.finite("at", at)
    terrain = _core.Terrain.step(at, depth) if depth > 0 else _core.Terrain()
    return _on_terrain(controller.P, terrain)


def recovers(controller, depth, *, at=0.2, strides=100, tol=1e-3):
    """Whether the closed loop ``controller`` (a :class:`VppDlqr`) returns to within
    ``tol`` of its fixed point after ``strides`` strides when the ground steps down by
    ``depth`` (m, >= 0) at x = ``at`` (m) during the first stride (section 4.1.3). The
    stride runs on the controller's own model (its parameters, leg and integration
    options) with the step added. A stride that fails (fall, double stance, phase
    order) counts as not recovering."""
    Ps = stepped_map(controller, depth, at)
    strides = check.count("strides", strides)
    tol = check.positive("tol", tol)
    try:
        z = controller.run(controller.z_star, strides, P=Ps)
    except _core.StrideError:
        return False
    return bool(np.linalg.norm(z[-1] - controller.z_star) < tol)


def max_step_down(controller, *, upper=0.06, resolution=1e-3, **kwargs):
    """The largest step down (m) that ``controller`` recovers from (Table 4.1), by
    bisection on the depth in [0, ``upper``] to ``resolution``; assumes recovery is
    monotone in the depth (the bisection keeps the largest recovering depth seen).
    ``kwargs`` (``at``, ``strides``, ``tol``) go to :func:`recovers`."""
    _controller(controller)
    unknown = set(kwargs) - {"at", "strides", "tol"}
    if unknown:
        raise TypeError(f"max_step_down: unknown arguments {sorted(unknown)} (known: at, strides, tol)")
    upper = check.positive("upper", upper)
    resolution = check.positive("resolution", resolution)
    lo, hi = 0.0, upper
    if not recovers(controller, 0.0, **kwargs):
        return 0.0
    if recovers(controller, hi, **kwargs):
        return hi
    while hi - lo > resolution:
        mid = 0.5 * (lo + hi)
        if recovers(controller, mid, **kwargs):
            lo = mid
        else:
            hi = mid
    return lo


# -- traits (stridemap.traits) ---------------------------------------------------------

#: The passive policy of the generic gait workflows: VirtualPivot with d_p = d_a = 0 and
#: both touchdown angles given (symmetric=False), the stiffnesses and leg lengths of the
#: passive fixed point (4.1) (k = 2300 N/m, l = 0.2 m).
PASSIVE_LEGS = dict(k_p=2300.0, k_a=2300.0, l_p=0.2, l_a=0.2)


def _passive_policy(td):
    return VirtualPivot(PASSIVE_LEGS["k_p"], PASSIVE_LEGS["k_a"], 0.0, 0.0, PASSIVE_LEGS["l_p"], td[0],
                        l_a=PASSIVE_LEGS["l_a"], theta_td_a=td[1], symmetric=False)


def _passive_seed():
    # The thesis' passive fixed point (4.1), refined by this library (rtol = atol = 1e-12,
    # max |P(z) - z| = 2e-11); its forward speed is the torso's xd at posterior liftoff.
    z = (3.178390560232373, 0.130490753547642, 0.0287685975631137, -16.64028494892457,
         12.490606937158786, -6.73233970862439)
    return Seed(speed=1.0642756210050337, gait_parameters=(1.8294, 1.5632), z=z,
                parameters=(2.3, 0.027232, 0.4344, 9.8, 0.0))


register(_core.Minitaur, ModelTraits(
    default_section="posterior_liftoff", forward_speed="xd", gait_parameters=("theta_td_p", "theta_td_a"),
    # leg angles from the +x axis: pi/2 is vertical
    gait_parameter_range=(0.0, math.pi), policy=_passive_policy, seeds=(_passive_seed(),),
    # 1: energy; 0, 0: the two invariant directions of the passive map (docs/minitaur.md)
    trivial_eigenvalues=(1.0, 0.0, 0.0),
    free_coordinates={"q3": (-0.3, 0.3), "dq3": (-12.0, 12.0)},
    # the bound of the passive fixed point (4.1): each stance (compression, then thrust)
    # followed by a flight
    nominal_phases=(("flight_1", "stance_anterior", "stance_anterior_thrust", "flight_2", "stance_posterior",
                     "stance_posterior_thrust"),)))
