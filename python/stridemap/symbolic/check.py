"""The derivative factory in Python (docs/adding_a_model.md, section 3), for any model:
every Jacobian a model gives the core against central finite differences."""
import numpy as np

from ..maps.return_map import ReturnMap
from . import build as _build
from .errors import DerivativeError

__all__ = ["check_derivatives"]


def _fd(fun, v, h):
    """Central differences of ``fun`` (vector valued) at ``v``, step h max(1, |v_i|)."""
    v = np.asarray(v, dtype=float)
    f0 = np.atleast_1d(np.asarray(fun(v), dtype=float))
    J = np.empty((f0.size, v.size))
    for i in range(v.size):
        s = h * max(1.0, abs(v[i]))
        e = np.zeros_like(v)
        e[i] = s
        J[:, i] = (np.atleast_1d(fun(v + e)) - np.atleast_1d(fun(v - e))) / (2 * s)
    return J


class _Report(dict):
    """{piece: (largest difference, its bound)}, failing at the first piece over its bound."""

    def __init__(self, rtol, atol):
        super().__init__()
        self.rtol, self.atol = rtol, atol

    def compare(self, piece, analytic, fd, rtol=None, atol=None, where=""):
        A = np.atleast_2d(np.asarray(analytic, dtype=float))
        B = np.atleast_2d(np.asarray(fd, dtype=float))
        if A.shape != B.shape:
            raise DerivativeError(f"{piece}: shape {A.shape}, its finite difference {B.shape}{where}", piece=piece)
        rtol = self.rtol if rtol is None else rtol
        atol = self.atol if atol is None else atol
        diff = np.abs(A - B)
        bound = atol + rtol * max(1.0, float(np.max(np.abs(B), initial=0.0)))
        err = float(np.max(diff, initial=0.0))
        if not np.all(np.isfinite(A)) or err > bound:
            i = np.unravel_index(int(np.nanargmax(np.where(np.isfinite(diff), diff, np.inf))), diff.shape)
            raise DerivativeError(
                f"{piece}: entry {tuple(int(k) for k in i)} is {A[i]!r}, its central difference {B[i]!r} "
                f"(difference {err:.3g} > {bound:.3g}){where}", piece=piece, error=err, tolerance=bound)
        prev = self.get(piece, (0.0, bound))
        self[piece] = (max(prev[0], err), bound)


def _samples(model, states):
    """[(phase, x, p)] of ``{phase: [x or (x, p), ...]}`` or ``[(phase, x), ...]``."""
    items = states.items() if isinstance(states, dict) else [(s[0], [s[1]]) for s in states]
    out = []
    for phase, xs in items:
        for x in xs:
            if isinstance(x, tuple) and len(x) == 2 and np.ndim(x[0]) == 1:
                x, p = x
            else:
                p = model.initial_p()
            out.append((phase, np.asarray(x, float), np.asarray(p, float)))
    return out


#: Time (s) at which a closed-form phase's flow and its Jacobians are checked, and the
#: horizon (s) over which its guards' curvature bounds are sampled.
FLOW_T, BOUND_T = 0.1, 0.5


def _check_flow(rep, model, probe, phase, ph, x, p, flow, h, at):
    """A closed-form phase: its flow x(t) from x is the field's (d x(t)/dt = f(x(t)) by
    central differences in t, x(0) = x), its flow Jacobians d x(t)/d(x0, p) are the
    central differences of the flow, and for every guard it watches the bound M of
    |h''| along the flow over [0, BOUND_T] holds at 201 times (second central
    differences of h(x(t)), step 1e-4 s, within their truncation and rounding)."""
    xt, dx0, dp = flow
    rep.compare(f"phase '{phase}': closed-form flow at t = 0", probe._probe_flow(model, ph, 0.0, x, p)[0], x,
                rtol=1e-14, atol=1e-14, where=at)
    dt = 1e-6
    rate = (probe._probe_flow(model, ph, FLOW_T + dt, x, p)[0] - probe._probe_flow(model, ph, FLOW_T - dt, x, p)[0]) / (2 * dt)
    rep.compare(f"phase '{phase}': closed-form flow solves the field", rate, model.vector_field(ph, xt, p), where=at)
    rep.compare(f"phase '{phase}': flow Jacobian in x0", dx0,
                _fd(lambda v: probe._probe_flow(model, ph, FLOW_T, v, p)[0], x, h), where=at)
    rep.compare(f"phase '{phase}': flow Jacobian in p", dp,
                _fd(lambda v: probe._probe_flow(model, ph, FLOW_T, x, v)[0], p, h), where=at)
    d = 1e-4
    ts = np.linspace(d, BOUND_T - d, 201)
    for gi in probe._probe_phase_guards(model, ph):
        M = probe._probe_curvature_bound(model, ph, gi, x, p, BOUND_T)
        hv = np.array([[model.guard_value(gi, probe._probe_flow(model, ph, t + s, x, p)[0], p) for s in (-d, 0.0, d)]
                       for t in ts])
        h2 = np.abs(hv[:, 0] - 2 * hv[:, 1] + hv[:, 2]) / d ** 2
        slack = 1e-6 * max(1.0, M) + 1e-16 * np.max(np.abs(hv)) / d ** 2 * 8
        worst = int(np.argmax(h2))
        if not np.isfinite(M) or h2[worst] > M + slack:
            raise DerivativeError(f"guard '{model.guard_names[gi]}': |h''| = {h2[worst]:.6g} at t = {ts[worst]:.4g} s "
                                  f"along the flow of '{phase}' exceeds its curvature bound {M:.6g}{at}",
                                  piece=f"guard '{model.guard_names[gi]}': curvature bound in '{phase}'",
                                  error=float(h2[worst]), tolerance=float(M))
        # the report's (difference, bound): how far |h''| came above the bound, and the slack
        piece = f"guard '{model.guard_names[gi]}': |h''| over its curvature bound in '{phase}'"
        prev = rep.get(piece, (0.0, slack))
        rep[piece] = (max(prev[0], max(0.0, float(h2[worst]) - M)), max(prev[1], slack))


def check_derivatives(model, states, *, sections=None, policy=None, h=1e-6, rtol=1e-6, atol=1e-8,
                      map_h=1e-6, map_rtol=1e-5, map_atol=1e-7):
    """Checks the derivatives of ``model`` against central differences; returns
    ``{piece: (largest difference, bound)}`` or raises :class:`DerivativeError` naming the
    first piece whose difference exceeds ``atol + rtol max(1, |finite difference|)``.

    ``states``: ``{phase name: [x, ...]}`` (or ``[(phase, x), ...]``); an ``x`` may be a
    pair ``(x, p)`` with its full parameter vector (default ``model.initial_p()``). At
    each: the vector field's Jacobians ``df/dx``, ``df/dp`` (and its field kernel's value),
    the energy gradient where the energy is finite, and for every guard the phase
    watches its gradient, its rate ``dh/dt = dh/dx f`` and, for a transition, its reset
    Jacobian ``d(x+, p+)/d(x, p)``. ``sections``: ``{section name: [z, ...]}``: the lift's
    Jacobians at ``z``, the projection's at the lifted state, and the return map's ``DP``
    and ``dP/dalpha`` (``ReturnMap`` at rtol = atol = 1e-12, under ``policy``) with steps
    ``map_h`` and bounds ``map_rtol``, ``map_atol`` (the strides' integration error over
    the step, ~1e-12 / 1e-6, is the finite differences' floor).
    """
    probe = _build.host()
    rep = _Report(rtol, atol)
    guards = model.guard_names
    for phase, x, p in _samples(model, states):
        ph = model.phase_index(phase)
        at = f" (phase '{phase}', x = {x.tolist()})"
        f = np.asarray(model.vector_field(ph, x, p))
        fx, fp = probe._probe_jacobians(model, ph, x, p)
        rep.compare(f"phase '{phase}': df/dx", fx, _fd(lambda v: model.vector_field(ph, v, p), x, h), where=at)
        rep.compare(f"phase '{phase}': df/dp", fp, _fd(lambda v: model.vector_field(ph, x, v), p, h), where=at)
        k = probe._probe_kernel(model, ph, x, p)
        if k is not None:
            rep.compare(f"phase '{phase}': field kernel", k, f, rtol=0.0, atol=0.0, where=at)
        try:
            model.energy(ph, x, p)
        except ValueError:
            pass
        else:
            ex, ep = probe._probe_energy_gradient(model, ph, x, p)
            rep.compare(f"energy in '{phase}': dE/dx", ex, _fd(lambda v: model.energy(ph, v, p), x, h), where=at)
            rep.compare(f"energy in '{phase}': dE/dp", ep, _fd(lambda v: model.energy(ph, x, v), p, h), where=at)
        flow = probe._probe_flow(model, ph, FLOW_T, x, p)
        if flow is not None:
            _check_flow(rep, model, probe, phase, ph, x, p, flow, h, at)
        for gi in probe._probe_phase_guards(model, ph):
            g = guards[gi]
            hx, hp = probe._probe_gradient(model, gi, x, p)
            rep.compare(f"guard '{g}': dh/dx", hx, _fd(lambda v: model.guard_value(gi, v, p), x, h), where=at)
            rep.compare(f"guard '{g}': dh/dp", hp, _fd(lambda v: model.guard_value(gi, x, v), p, h), where=at)
            hv, hdot = probe._probe_rate(model, gi, x, p, f)
            rep.compare(f"guard '{g}': value and rate", [hv, hdot], [model.guard_value(gi, x, p), hx @ f], where=at)
            if probe._probe_target(model, gi, ph) >= 0:
                nx = x.size
                D = probe._probe_reset_jacobian(model, gi, x, p)

                def reset(v, gi=gi, nx=nx):
                    xp, pp = probe._probe_reset(model, gi, v[:nx], v[nx:])
                    return np.concatenate([xp, pp])
                rep.compare(f"guard '{g}': reset Jacobian", D, _fd(reset, np.concatenate([x, p]), h), where=at)
    for name, zs in (sections or {}).items():
        sec = model.section(name)
        p = np.asarray(model.initial_p(), float)
        P = ReturnMap(model, policy, section=name, rtol=1e-12, atol=1e-12)
        for z in zs:
            z = np.asarray(z, float)
            at = f" (section '{name}', z = {z.tolist()})"
            x0, p0 = probe._probe_lift(model, sec, z, p)
            xz, xp, pz, pp = probe._probe_lift_jacobian(model, sec, z, p)

            def lift_z(v):
                a, b = probe._probe_lift(model, sec, v, p)
                return np.concatenate([a, b])

            def lift_p(v):
                a, b = probe._probe_lift(model, sec, z, v)
                return np.concatenate([a, b])
            rep.compare(f"section '{name}': lift Jacobian in z", np.vstack([xz, pz]), _fd(lift_z, z, h), where=at)
            rep.compare(f"section '{name}': lift Jacobian in p", np.vstack([xp, pp]), _fd(lift_p, p, h), where=at)
            zx, zp = probe._probe_project_jacobian(model, sec, x0, p0)
            rep.compare(f"section '{name}': projection Jacobian in x", zx,
                        _fd(lambda v: probe._probe_project(sec, v, p0), x0, h), where=at)
            rep.compare(f"section '{name}': projection Jacobian in p", zp,
                        _fd(lambda v: probe._probe_project(sec, x0, v), p0, h), where=at)
            _, J, Ja = P.parameter_jacobian(z)
            a0 = P.alpha
            rep.compare(f"section '{name}': DP", J, _fd(lambda v: P(v), z, map_h), rtol=map_rtol, atol=map_atol,
                        where=at)
            rep.compare(f"section '{name}': dP/dalpha", Ja, _fd(lambda v: P(z, v), a0, map_h), rtol=map_rtol,
                        atol=map_atol, where=at)
    return dict(rep)
