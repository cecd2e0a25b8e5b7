"""Independent pure-Python (numpy/scipy) reference models for stridemap.

Two conservative hybrid models of legged locomotion, written without any
reference to the C++ implementation, for cross-checking it:

* SLIP -- a point mass on a massless spring leg, with its apex return map.
* Bounding -- the sagittal-plane quadrupedal bounding model of Liu and
  Poulakakis ("On the Stability of Symmetric Quadrupedal Bounding Gaits via
  Factored Poincare Maps"): a rigid torso with two massless springy legs,
  parameters of Scout II (Table I), and the anterior-touchdown return map of
  eqs. (12)-(15).

Conventions (SI units)
----------------------
* A leg angle ``gamma`` is measured from the vertical and is positive when
  the toe is ahead of the hip: ``hip -> toe = l * (sin gamma, -cos gamma)``.
  The angle of a stance leg with toe ``(x_t, 0)`` and hip ``H`` is
  ``gamma = atan2(x_t - H_x, H_y)``.
* Every guard ``h`` fires when it crosses zero from + to - (solve_ivp event
  direction -1).  A touchdown places the toe on the ground at
  ``x_t = H_x + l0 sin(gamma_td)``; a liftoff happens when the leg regains its
  rest length while extending.
* Integration is phase by phase with ``solve_ivp(method='DOP853')``; the
  state is restarted unchanged at every event (the legs are massless, so
  transitions only change the set of contacts).  A guard whose zero crossing
  lies within ``SIMULTANEOUS_DT`` of a phase start is not re-detected, and
  guards crossing within ``SIMULTANEOUS_DT`` of each other are applied
  together.

Failures are reported by exceptions: :class:`Fell` (mass, CoM or a hip hits
the ground) and :class:`NoEvent` (a phase lasts longer than
``PHASE_MAX_TIME``, or the section is not reached within ``MAX_PHASES``
phases).
"""

import itertools
from dataclasses import dataclass, fields

import numpy as np
from scipy.integrate import solve_ivp

PHASE_MAX_TIME = 5.0
"""Longest admissible duration of a single phase [s]."""

SIMULTANEOUS_DT = 1e-12
"""Events closer than this in time [s] are treated as simultaneous."""

MAX_PHASES = 100
"""Largest number of phases a single return-map evaluation may traverse."""

_ZERO_FLOOR = 1e-14
_RATE_STEP = 1e-6


class HybridFailure(RuntimeError):
    """Base class of the failures of a hybrid integration."""


class Fell(HybridFailure):
    """The point mass, the CoM or a hip crossed the ground (height 0)."""


class NoEvent(HybridFailure):
    """No event within ``PHASE_MAX_TIME`` (or the section was never reached)."""


def _coerce_params(params, cls):
    """Return ``params`` as a ``cls`` instance (None -> defaults, dict -> fields)."""
    if params is None:
        return cls()
    if isinstance(params, cls):
        return params
    if isinstance(params, dict):
        return cls(**params)
    return cls(**{f.name: getattr(params, f.name) for f in fields(cls)})


# ---------------------------------------------------------------------------
# Generic phase integration
# ---------------------------------------------------------------------------

def _guard_rate(h, x, xdot):
    """Time derivative of the guard ``h`` along the flow, ``dh/dt = grad h . f``.

    Guards depend on positions only; a central difference along the vector
    field is accurate to O(_RATE_STEP^2), far more than needed for the
    simultaneity and start-of-phase tests that use it.
    """
    return (h(x + _RATE_STEP * xdot) - h(x - _RATE_STEP * xdot)) / (2.0 * _RATE_STEP)


def _crossing_now(h, x, xdot):
    """True if ``h`` crosses zero + to - within SIMULTANEOUS_DT of the state ``x``."""
    rate = _guard_rate(h, x, xdot)
    return rate < 0.0 and abs(h(x)) <= SIMULTANEOUS_DT * abs(rate) + _ZERO_FLOOR


def _make_event(h, t0, x0, xdot0):
    """Build a terminal solve_ivp event (direction -1) for the guard ``h``.

    If ``h`` sits at zero at the phase start (crossing time within
    SIMULTANEOUS_DT), the event function is ``h(x) / (t - t0)``, continued by
    ``dh/dt(t0)`` at ``t = t0``.  It has the same zeros as ``h`` for
    ``t > t0`` but no spurious crossing at the phase start, so the guard that
    just fired (or one that is grazing) is not re-detected.
    """
    h0 = h(x0)
    rate0 = _guard_rate(h, x0, xdot0)
    if abs(h0) <= SIMULTANEOUS_DT * abs(rate0) + _ZERO_FLOOR:
        def event(t, x):
            return rate0 if t == t0 else h(x) / (t - t0)
    else:
        def event(t, x):
            return h(x)
    event.terminal = True
    event.direction = -1
    return event


def _integrate_phase(rhs, t0, x0, guards, rtol, atol, t_end=None, dense=False):
    """Integrate ``xdot = rhs(t, x)`` from ``(t0, x0)`` until a guard fires.

    Parameters
    ----------
    rhs : callable(t, x) -> ndarray
    guards : dict name -> callable(x) -> float, each firing + to -.
    t_end : float or None
        Stop without event at ``t_end`` (used by the simulators).  If None,
        the phase may last at most PHASE_MAX_TIME, otherwise NoEvent.
    dense : bool
        Request solve_ivp dense output (``sol.sol``).

    Returns
    -------
    sol : OdeResult of the phase
    fired : list of guard names firing at the final time (empty if the
        integration stopped at ``t_end``).
    """
    names = list(guards)
    events = [_make_event(guards[n], t0, x0, rhs(t0, x0)) for n in names]
    t_stop = t0 + PHASE_MAX_TIME if t_end is None else min(t_end, t0 + PHASE_MAX_TIME)
    sol = solve_ivp(rhs, (t0, t_stop), x0, method="DOP853", rtol=rtol, atol=atol,
                    events=events, dense_output=dense)
    if sol.status == -1:
        raise HybridFailure(sol.message)
    if sol.status == 0:
        if t_end is not None and t_stop == t_end:
            return sol, []
        raise NoEvent(f"no event within {PHASE_MAX_TIME} s of t = {t0}")
    t_e, x_e = sol.t[-1], sol.y[:, -1]
    xdot_e = rhs(t_e, x_e)
    fired = [n for n, te in zip(names, sol.t_events)
             if te.size or _crossing_now(guards[n], x_e, xdot_e)]
    return sol, fired


# ---------------------------------------------------------------------------
# SLIP
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class SlipParams:
    """SLIP parameters: mass m [kg], leg stiffness k [N/m], rest length l0 [m], g."""

    m: float = 80.0
    k: float = 20000.0
    l0: float = 1.0
    g: float = 9.81


def slip_flight_rhs(t, x, params=None):
    """Ballistic flight: ``xdd = 0``, ``ydd = -g``; state ``(x, y, xd, yd)``."""
    p = _coerce_params(params, SlipParams)
    return np.array([x[2], x[3], 0.0, -p.g])


def slip_stance_rhs(t, x, toe_x, params=None):
    """Stance on the toe ``(toe_x, 0)``.

    With ``d = (x - toe_x, y)`` and ``l = |d|``::

        m xdd = k (l0 - l) d_x / l
        m ydd = k (l0 - l) d_y / l - m g
    """
    p = _coerce_params(params, SlipParams)
    dx, dy = x[0] - toe_x, x[1]
    l = np.hypot(dx, dy)
    f = p.k * (p.l0 - l) / l
    return np.array([x[2], x[3], f * dx / p.m, f * dy / p.m - p.g])


def slip_energy(x, params=None, stance=False, toe_x=0.0):
    """Total SLIP energy ``0.5 m (xd^2 + yd^2) + m g y [+ 0.5 k (l0 - l)^2]``.

    The spring term is added when ``stance`` is True, with
    ``l = |(x - toe_x, y)|``.
    """
    p = _coerce_params(params, SlipParams)
    e = 0.5 * p.m * (x[2] ** 2 + x[3] ** 2) + p.m * p.g * x[1]
    if stance:
        e += 0.5 * p.k * (p.l0 - np.hypot(x[0] - toe_x, x[1])) ** 2
    return e


def slip_apex_map(z, gamma, params=None, rtol=1e-12, atol=1e-12, return_info=False):
    """SLIP apex-to-apex return map ``z = (y, xd) -> z1``.

    Starts at ``x = (0, y, xd, 0)`` in flight and integrates
    flight -> stance -> flight until the apex (``yd`` crossing zero + to -)
    of a flight phase that follows a stance.  Guards:

    * touchdown (flight): ``y - l0 cos(gamma)``, toe at ``x + l0 sin(gamma)``;
    * liftoff (stance): ``l0 - l``;
    * apex (flight after a stance): ``yd``;
    * failure (any phase): ``y`` -> :class:`Fell`.

    With ``return_info`` a dict is also returned with the stride time
    ``'period'``, ``'t_td'``, ``'t_lo'``, the liftoff leg angle
    ``'gamma_lo' = atan2(x_t - x, y)``, the touchdown and liftoff states
    ``'x_td'``, ``'x_lo'``, the toe position ``'toe_x'`` and the final full
    state ``'x_apex'`` (its x is the distance travelled).  If the trajectory
    contains several stances these entries refer to the last one.
    """
    p = _coerce_params(params, SlipParams)
    y0, xd0 = np.asarray(z, dtype=float)
    x = np.array([0.0, y0, xd0, 0.0])
    t = 0.0
    info = {}
    stance, had_stance, toe = False, False, 0.0
    fall = {"fall": lambda s: s[1]}
    for _ in range(MAX_PHASES):
        if stance:
            def rhs(t_, s, toe=toe):
                return slip_stance_rhs(t_, s, toe, p)
            guards = {"lo": lambda s, toe=toe: p.l0 - np.hypot(s[0] - toe, s[1]), **fall}
        else:
            def rhs(t_, s):
                return slip_flight_rhs(t_, s, p)
            guards = {"td": lambda s: s[1] - p.l0 * np.cos(gamma), **fall}
            if had_stance:
                guards["apex"] = lambda s: s[3]
        sol, fired = _integrate_phase(rhs, t, x, guards, rtol, atol)
        t, x = sol.t[-1], sol.y[:, -1].copy()
        if "fall" in fired:
            raise Fell(f"SLIP mass hit the ground at t = {t}")
        if "apex" in fired:
            info.update(period=t, x_apex=x)
            z1 = np.array([x[1], x[2]])
            return (z1, info) if return_info else z1
        if "td" in fired:
            toe = x[0] + p.l0 * np.sin(gamma)
            stance = True
            info.update(t_td=t, x_td=x, toe_x=toe)
        elif "lo" in fired:
            stance, had_stance = False, True
            info.update(t_lo=t, x_lo=x, gamma_lo=np.arctan2(toe - x[0], x[1]))
    raise NoEvent(f"no apex within {MAX_PHASES} phases")


# ---------------------------------------------------------------------------
# Bounding (Scout II, seed paper Table I)
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class BoundingParams:
    """Bounding-model parameters (Scout II, Table I of the seed paper).

    m [kg], J [kg m^2], hip-to-CoM distance L [m], leg rest length l0 [m],
    leg stiffness k [N/m], gravity g, and constant hip torques tau_a, tau_p
    [N m] (torque of the torso on the leg, counter-clockwise positive,
    active only while the leg is in stance).
    """

    m: float = 20.865
    J: float = 1.39
    L: float = 0.276
    l0: float = 0.323
    k: float = 7040.0
    g: float = 9.81
    tau_a: float = 0.0
    tau_p: float = 0.0


LEGS = ("a", "p")
"""Leg indices: anterior (front) and posterior (back)."""


def phase_label(toes):
    """Contact configuration ``'F'``, ``'A'``, ``'P'`` or ``'AP'`` of ``toes``.

    ``toes = (toe_a, toe_p)``: x coordinate of each toe on the ground, or
    None for a leg in the air.
    """
    label = "".join(name for name, toe in zip("AP", toes) if toe is not None)
    return label or "F"


def hip_positions(x, params=None):
    """Hip positions ``H_a = C + L (cos th, sin th)``, ``H_p = C - L (cos th, sin th)``."""
    p = _coerce_params(params, BoundingParams)
    c = np.array([x[0], x[1]])
    r = p.L * np.array([np.cos(x[2]), np.sin(x[2])])
    return c + r, c - r


def leg_angle(hip, toe_x):
    """Angle from the vertical of the leg from ``hip`` to the toe ``(toe_x, 0)``."""
    return np.arctan2(toe_x - hip[0], hip[1])


def bounding_rhs(t, x, toes, params=None):
    """Bounding vector field for state ``x = (x, y, th, xd, yd, thd)``.

    For each stance leg with hip ``H``, toe ``T = (toe, 0)``, ``d = H - T``,
    ``l = |d|``, ``u = d / l``, ``n = (-u_y, u_x)`` and hip torque ``tau``,
    the force on the torso (applied at ``H``) is
    ``F = k (l0 - l) u + (tau / l) n`` and the torso receives the reaction
    torque ``-tau``.  With ``C = (x, y)`` and ``a x b = a_x b_y - a_y b_x``::

        m xdd   = sum F_x
        m ydd   = sum F_y - m g
        J thdd  = sum [ (H - C) x F - tau ]
    """
    p = _coerce_params(params, BoundingParams)
    hips = hip_positions(x, p)
    taus = (p.tau_a, p.tau_p)
    force = np.zeros(2)
    moment = 0.0
    for hip, toe, tau in zip(hips, toes, taus):
        if toe is None:
            continue
        d = hip - np.array([toe, 0.0])
        l = np.hypot(d[0], d[1])
        u = d / l
        f = p.k * (p.l0 - l) * u + (tau / l) * np.array([-u[1], u[0]])
        r = hip - x[:2]
        force += f
        moment += r[0] * f[1] - r[1] * f[0] - tau
    return np.array([x[3], x[4], x[5],
                     force[0] / p.m, force[1] / p.m - p.g, moment / p.J])


def bounding_energy(x, params=None, toes=(None, None)):
    """Total energy ``0.5 m (xd^2 + yd^2) + 0.5 J thd^2 + m g y + sum 0.5 k (l0 - l_i)^2``.

    The spring sum runs over the stance legs, i.e. the entries of
    ``toes = (toe_a, toe_p)`` that are not None.
    """
    p = _coerce_params(params, BoundingParams)
    e = 0.5 * p.m * (x[3] ** 2 + x[4] ** 2) + 0.5 * p.J * x[5] ** 2 + p.m * p.g * x[1]
    for hip, toe in zip(hip_positions(x, p), toes):
        if toe is not None:
            e += 0.5 * p.k * (p.l0 - np.hypot(hip[0] - toe, hip[1])) ** 2
    return e


def bounding_lift_anterior(z, params=None):
    """Lift Sigma_sa (seed eq. 13): ``z = (y, th, xd, yd, thd)`` -> full state.

    The anterior toe is at the origin and the leg at rest length:
    ``x = -L cos th - sqrt(l0^2 - (y + L sin th)^2)``.
    """
    p = _coerce_params(params, BoundingParams)
    y, th = z[0], z[1]
    hy = y + p.L * np.sin(th)
    if not 0.0 < hy <= p.l0:
        raise ValueError(f"anterior hip height {hy} is not in (0, l0]")
    x = -p.L * np.cos(th) - np.sqrt(p.l0 ** 2 - hy ** 2)
    return np.concatenate(([x], np.asarray(z, dtype=float)))


def _bounding_guards(toes, gamma_td, p):
    """Guards of the contact configuration ``toes``.

    * touchdown of an airborne leg i: ``H_i,y - l0 cos(gamma_i)``
    * liftoff of a stance leg i: ``l0 - |H_i - T_i|``
    * failure: ``H_a,y``, ``H_p,y`` and ``y``.
    """
    def hip(s, i):
        return hip_positions(s, p)[i]

    guards = {}
    for i, leg in enumerate(LEGS):
        if toes[i] is None:
            guards["td_" + leg] = lambda s, i=i: hip(s, i)[1] - p.l0 * np.cos(gamma_td[i])
        else:
            guards["lo_" + leg] = lambda s, i=i: p.l0 - np.hypot(hip(s, i)[0] - toes[i],
                                                                 hip(s, i)[1])
    guards["fall_a"] = lambda s: hip(s, 0)[1]
    guards["fall_p"] = lambda s: hip(s, 1)[1]
    guards["fall_com"] = lambda s: s[1]
    return guards


def _bounding_run(x0, toes, gamma_a, gamma_p, p, rtol, atol, stop_at_section,
                  t_final=None, dense=False):
    """Phase-by-phase bounding integration (shared by the map and the simulator).

    Integrates from ``(0, x0)`` with contacts ``toes`` until an anterior
    touchdown from flight (if ``stop_at_section``) or until ``t_final``.

    Returns a dict with ``'t'``, ``'x'`` (final time and state), ``'toes'``,
    ``'phases'`` (labels of the traversed phases), ``'events'`` (list of
    ``(t, name)``), ``'event_states'`` (full state at each event),
    ``'gamma_a_lo'``, ``'gamma_p_lo'`` (angle of each leg at
    its last liftoff, nan if none) and ``'segments'`` (list of
    ``(label, toes, sol)`` per phase, ``sol`` with dense output if ``dense``).
    """
    gamma_td = (gamma_a, gamma_p)
    t, x, toes = 0.0, np.asarray(x0, dtype=float), tuple(toes)
    out = {"phases": [], "events": [], "event_states": [], "segments": [],
           "gamma_a_lo": np.nan, "gamma_p_lo": np.nan}
    for n_phase in itertools.count():
        if stop_at_section and n_phase >= MAX_PHASES:
            raise NoEvent(f"section not reached within {MAX_PHASES} phases")
        label = phase_label(toes)
        out["phases"].append(label)

        def rhs(t_, s, toes=toes):
            return bounding_rhs(t_, s, toes, p)

        sol, fired = _integrate_phase(rhs, t, x, _bounding_guards(toes, gamma_td, p),
                                      rtol, atol, t_end=t_final, dense=dense)
        out["segments"].append((label, toes, sol))
        t, x = sol.t[-1], sol.y[:, -1].copy()
        out["events"].extend((t, name) for name in fired)
        out["event_states"].extend(x for _ in fired)
        if any(name.startswith("fall") for name in fired):
            raise Fell(f"bounding model hit the ground at t = {t} ({fired})")
        hips = hip_positions(x, p)
        new_toes = list(toes)
        for i, leg in enumerate(LEGS):
            if "td_" + leg in fired:
                new_toes[i] = hips[i][0] + p.l0 * np.sin(gamma_td[i])
            elif "lo_" + leg in fired:
                out[f"gamma_{leg}_lo"] = leg_angle(hips[i], toes[i])
                new_toes[i] = None
        toes = tuple(new_toes)
        reached_end = not fired or (t_final is not None and t >= t_final)
        if reached_end or (stop_at_section and label == "F" and phase_label(toes) == "A"):
            out.update(t=t, x=x, toes=toes)
            return out


def bounding_return_map(z, gamma_a, gamma_p, params=None, rtol=1e-12, atol=1e-12,
                        return_info=False):
    """Anterior-touchdown return map P (seed eqs. 12-15).

    ``z = (y, th, xd, yd, thd)`` is lifted by :func:`bounding_lift_anterior`
    (anterior toe at x = 0), integrated from anterior stance until the next
    anterior touchdown from flight (posterior leg in the air) with fixed
    touchdown angles ``gamma_a``, ``gamma_p``, and projected back,
    ``z1 = Pi(x)``.

    With ``return_info`` the dict ``info`` is also returned: ``'period'``
    (stride time), ``'phases'`` (e.g. ``['A', 'F', 'P', 'F']``),
    ``'events'`` (list of ``(t, name)``, names ``td_a``, ``lo_a``, ``td_p``,
    ``lo_p``), ``'event_states'`` (full state at each event),
    ``'gamma_a_lo'``, ``'gamma_p_lo'`` (liftoff angles, nan if the leg did
    not lift off), ``'x0'`` and ``'x1'`` (full initial and final
    states; ``x1[0]`` is the CoM position relative to the first anterior
    toe) and ``'toe_a'`` (x of the new anterior toe).
    """
    p = _coerce_params(params, BoundingParams)
    x0 = bounding_lift_anterior(z, p)
    run = _bounding_run(x0, (0.0, None), gamma_a, gamma_p, p, rtol, atol,
                        stop_at_section=True)
    z1 = run["x"][1:].copy()
    if not return_info:
        return z1
    info = {"period": run["t"], "phases": run["phases"], "events": run["events"],
            "event_states": run["event_states"],
            "gamma_a_lo": run["gamma_a_lo"], "gamma_p_lo": run["gamma_p_lo"],
            "x0": x0, "x1": run["x"], "toe_a": run["toes"][0]}
    return z1, info


def bounding_simulate(x0, gamma_a, gamma_p, t_final, toes=(None, None), params=None,
                      rtol=1e-12, atol=1e-12, n_per_phase=50):
    """Simulate the bounding model on ``[0, t_final]`` through all transitions.

    ``x0`` is the full state, ``toes = (toe_a, toe_p)`` the initial contacts.
    Each phase is sampled from the dense output at ``n_per_phase`` equally
    spaced times, both ends included.

    Returns ``(t, x, labels, events)``: times (n,), states (n, 6), phase label
    of each sample (a transition time appears once for each adjacent phase)
    and the list of ``(t, name)`` events.  Raises :class:`Fell` on a fall.
    """
    p = _coerce_params(params, BoundingParams)
    run = _bounding_run(x0, toes, gamma_a, gamma_p, p, rtol, atol,
                        stop_at_section=False, t_final=t_final, dense=True)
    ts, xs, labels = [], [], []
    for label, _, sol in run["segments"]:
        t_phase = np.linspace(sol.t[0], sol.t[-1], n_per_phase)
        ts.append(t_phase)
        xs.append(sol.sol(t_phase).T)
        labels.extend([label] * n_per_phase)
    return np.concatenate(ts), np.vstack(xs), labels, run["events"]
