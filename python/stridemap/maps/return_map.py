"""Poincare return maps: ``P(z)``, its exact Jacobian and parameter Jacobian, batches
of strides in parallel, and dense trajectories for plotting."""
from dataclasses import dataclass, field

import numpy as np

from .. import _core
from .._util import validate as check
from .traits import traits_of

__all__ = ["ReturnMap", "Stride", "Trajectory", "STATUS"]

#: The values of ``ReturnMap(confirm_failures=...)``.
CONFIRM_FAILURES = ("tighter", "other_backend", "none")

#: Names of the per-sample status codes returned by :meth:`ReturnMap.batch`.
STATUS = dict(_core.STATUS_NAMES)

@dataclass
class Stride:
    """One evaluated stride."""

    z: np.ndarray                      #: image P(z)
    period: float                      #: stride duration, s
    phases: list                       #: phase names in the order visited
    events: list                       #: dicts: guard, time, from, to, x, p
    jacobian: np.ndarray = None        #: dP/dz, if computed
    parameter_jacobian: np.ndarray = None  #: dP/dalpha, if computed (columns: alpha_names)
    #: the first run of the stride failed and the confirming run (``confirm_failures``)
    #: completed it: this is the confirming run's stride
    failure_refuted: bool = False


@dataclass
class Trajectory:
    """Dense record of one or more strides."""

    t: np.ndarray              #: times, s
    x: np.ndarray              #: states (N, nx), x made continuous across strides
    phase: np.ndarray          #: phase index per sample
    phase_names: list          #: names of the phase indices
    state_names: list          #: names of the state columns
    #: dicts: guard, time, from, to, x (made continuous like the samples), p (as the simulator holds
    #: it, in the stride's own frame), x_offset (the stride's shift, m)
    events: list = field(default_factory=list)
    z: list = field(default_factory=list)        #: section states z_0, z_1, ..., z_strides

    def event_of_samples(self):
        """For every sample, the index of the event that ends the phase it is in (an
        integer array (N,)): the first event later than the sample, or at its time and
        fired from its phase, unless the sample is the one after that event's reset (the
        second sample at that time in that phase, or one in the phase the event entered).
        The simulator changes the parameter vector only at events (resets and the
        policy), so that event's ``p`` is the one in effect at the sample. Raises
        ``ValueError`` for a trajectory without samples or events."""
        n = len(self.t)
        if n == 0 or not self.events:
            raise ValueError(f"traj: a trajectory with {n} samples and {len(self.events)} events has no "
                             f"parameter history (ReturnMap.simulate records both)")
        names = list(self.phase_names)
        out = np.empty(n, dtype=int)
        k, last = 0, None
        for i in range(n):
            t, phase = self.t[i], names[self.phase[i]]
            while k < len(self.events) - 1:
                e = self.events[k]
                if e["time"] < t or (e["time"] == t and (e["from"] != phase or last == (k, t, phase))):
                    k += 1
                else:
                    break
            out[i] = k
            last = (k, t, phase)
        return out

    def parameters(self):
        """The model's parameter vector (physical parameters, then internal slots) in
        effect at every sample, an array (N, np), from the events' ``p``
        (:meth:`event_of_samples`). Its horizontal positions (toe slots) are in the frame
        of the sample's stride, as the simulator holds them: add :meth:`x_offsets` for
        the trajectory's frame. ``ValueError`` if the events carry no ``p``."""
        if any("p" not in e for e in self.events):
            raise ValueError("traj: its events carry no parameter vector 'p' (ReturnMap.simulate records it)")
        return np.array([self.events[k]["p"] for k in self.event_of_samples()])

    def x_offsets(self):
        """The horizontal shift (m) of every sample's stride that makes ``x`` continuous
        across strides (an array (N,), 0 in the first stride): the stride's own frame is
        the trajectory's minus this."""
        return np.array([self.events[k].get("x_offset", 0.0) for k in self.event_of_samples()])


def _rebuild(cls, model, policy, section, options):
    return cls(model, policy, section, **options)


def _as_vector(name, value, n):
    return check.vector(name, value, n, finite=False)


class ReturnMap:
    """The return map of ``model`` under ``policy`` on ``section``.

    ``P(z)`` runs one stride from the section state ``z`` back to the section;
    ``section`` defaults to the model's ``model.traits.default_section``.
    ``alpha`` (the map's parameters) are the model's physical parameters followed by
    the policy's; :attr:`alpha_names` lists them.

    Options: ``integrator`` ("dop853", the native explicit Runge-Kutta method of
    order 8 with event location on its dense output, the default; or the SUNDIALS
    backends "cvodes" and "arkode", the references, for stiff or large models),
    ``rtol``/``atol`` (1e-10),
    ``max_phase_time`` (s), ``max_steps`` per phase, ``max_step`` (s, 0: unbounded),
    ``max_events`` per stride, ``confirm_failures``: how a failed stride is confirmed
    before it is reported (a failure is reported only when a second run fails too; when
    the second run completes, its stride is the result): ``"tighter"`` (the default:
    the same backend at tolerances / 100, not below 1e-13), ``"other_backend"`` (CVODES
    for dop853, dop853 for the SUNDIALS backends, at the same tolerances) or ``"none"``.
    A confirmed failure's message says ``confirmed by ...``; a refuted one sets
    :attr:`Stride.failure_refuted` (and the ``refuted`` count of :meth:`batch`).

    Parameters
    ----------
    model : stridemap model
        A model of :mod:`stridemap.models` (or one built outside the project with its
        traits registered).
    policy : stridemap policy, optional
        A stride policy of :mod:`stridemap.policies`; ``None``: the controls stay at the
        model's internal slots (a passive map needs the model's touchdown angles: use
        :class:`~stridemap.policies.FixedTouchdown`).
    section : str, optional
        The Poincare section, one of ``model.section_names()``; default
        ``model.traits.default_section``.
    integrator : {"dop853", "cvodes", "arkode"}
        The ODE backend.
    rtol, atol : float
        Relative and absolute integration tolerances (dimensionless, and in the units
        of each state), positive.
    max_phase_time : float
        Longest phase (s) before the stride fails with ``NoTouchdownError`` or
        ``NoLiftoffError``.
    max_steps : int
        Integrator steps per phase, at least 1.
    max_step : float
        Largest integrator step (s); 0: unbounded.
    max_events : int
        Events per stride before ``SectionNotReachedError``.
    confirm_failures : {"tighter", "other_backend", "none"}
        How a failed stride is confirmed (above).

    Raises
    ------
    TypeError
        ``model`` is not a stridemap model, ``policy`` not a policy, ``section`` not a name.
    ValueError
        An option out of range or unknown, naming it.

    See Also
    --------
    stridemap.find_gait : a gait (a fixed point of the passive map) at a request.

    Examples
    --------
    >>> import stridemap as sm
    >>> m = sm.models.Bounding()
    >>> P = sm.ReturnMap(m, sm.policies.FixedTouchdown(anterior=0.20, posterior=0.26))
    >>> P.section_name, P.dim
    ('anterior_touchdown', 5)
    """

    def __init__(self, model, policy=None, section=None, *, integrator="dop853", rtol=1e-10,
                 atol=1e-10, max_phase_time=5.0, max_steps=50000, max_step=0.0, max_events=40,
                 confirm_failures="tighter"):
        if not isinstance(model, _core.HybridSystem):
            raise TypeError(f"model: expected a stridemap model, got {type(model).__name__}")
        if policy is not None and not callable(getattr(policy, "build", None)):
            raise TypeError(f"policy: expected a stridemap policy (sm.policies), got {type(policy).__name__}")
        if section is None:
            section = traits_of(model).default_section
        if not isinstance(section, str):
            raise TypeError(f"section: expected a section name, got {section!r}")
        opt = _core.SimulationOptions()
        check.choice("integrator", integrator, ("dop853", "cvodes", "arkode"))
        opt.integrator = getattr(_core.IntegratorKind, integrator)
        for name, v in (("rtol", rtol), ("atol", atol), ("max_phase_time", max_phase_time)):
            setattr(opt, name, check.positive(name, v))
        opt.max_step = check.nonnegative("max_step", max_step)
        opt.max_steps = check.count("max_steps", max_steps, maximum=check.LONG_MAX)
        opt.max_events = check.count("max_events", max_events)
        check.choice("confirm_failures", confirm_failures, CONFIRM_FAILURES)
        opt.confirm_failures = getattr(_core.FailureCheck, confirm_failures)
        opt.validate()
        self._options = dict(integrator=integrator, rtol=rtol, atol=atol, max_phase_time=max_phase_time,
                             max_steps=max_steps, max_step=max_step, max_events=max_events,
                             confirm_failures=confirm_failures)
        self.model = model
        self.policy = policy
        self.section_name = section
        self._section = model.section(section)
        self._policy = policy.build(model) if policy is not None else None
        self._map = _core.ReturnMap(model, self._policy, self._section, opt)
        self._phase_names = model.phase_names
        self._guard_names = model.guard_names
        self.integrator = integrator

    def __reduce__(self):
        """Pickles as its construction: model, policy, section and options (the models
        pickle their parameters; sm.sweep sends maps to Dask workers)."""
        return (_rebuild, (type(self), self.model, self.policy, self.section_name, self._options))

    # -- description -------------------------------------------------------------
    @property
    def dim(self):
        """Dimension of the section state z."""
        return self._map.dim

    @property
    def coordinates(self):
        """Names of the section coordinates."""
        return list(self._section.coordinates)

    @property
    def alpha_names(self):
        """Names of the map's parameters (model, then policy)."""
        return list(self._map.alpha_names)

    @property
    def alpha(self):
        """Values of the map's parameters."""
        return np.array(self._map.alpha)

    def __repr__(self):
        return (f"ReturnMap({self.model.name}, {self.policy!r}, section={self.section_name!r}, "
                f"integrator={self.integrator!r})")

    # -- evaluation ----------------------------------------------------------------
    def _alpha(self, alpha):
        return None if alpha is None else _as_vector("alpha", alpha, len(self.alpha_names))

    def _stride(self, ev):
        sim = ev.simulation
        events = [dict(guard=self._guard_names[e.guard], time=e.t,
                       **{"from": self._phase_names[e.from_phase]},
                       to=None if e.to_phase < 0 else self._phase_names[e.to_phase],
                       x=np.array(e.x), p=np.array(e.p)) for e in sim.events]
        jac = np.array(ev.jacobian) if ev.jacobian.size else None
        pjac = np.array(ev.parameter_jacobian) if ev.parameter_jacobian.size else None
        return Stride(z=np.array(ev.z), period=ev.period,
                      phases=[self._phase_names[i] for i in sim.phases], events=events,
                      jacobian=jac, parameter_jacobian=pjac, failure_refuted=bool(ev.failure_refuted))

    def evaluate(self, z, alpha=None, derivatives="none"):
        """One stride as a :class:`Stride`; ``derivatives`` in {"none", "state", "all"}.

        Parameters
        ----------
        z : array_like, shape (dim,)
            Section state, in the units of :attr:`coordinates` (m, rad, m/s, rad/s).
        alpha : array_like, shape (len(alpha_names),), optional
            The map's parameters (SI units of each); default :attr:`alpha`.
        derivatives : {"none", "state", "all"}
            Which Jacobians to compute: none, dP/dz, or dP/dz and dP/dalpha.

        Returns
        -------
        Stride
            The image ``z``, the time, the phases and events of the stride and the
            Jacobians asked for.

        Raises
        ------
        StrideError
            A subclass (``FallError``, ``NoTouchdownError``, ...) when the stride fails.
        ValueError
            ``z`` or ``alpha`` of the wrong size, or ``derivatives`` unknown.
        """
        check.choice("derivatives", derivatives, ("none", "state", "all"))
        ev = self._map.evaluate(_as_vector("z", z, self.dim), self._alpha(alpha), derivatives)
        return self._stride(ev)

    # __call__(z, alpha=None) -> P(z, alpha) and jacobian(z, alpha=None) -> (P(z), dP/dz)
    # are bound in C++ (after the class): a float64 array z of shape (dim,) without
    # alpha goes straight to the core; any other argument comes here to be checked.
    def _call_checked(self, z, alpha=None):
        return self._map.image(_as_vector("z", z, self.dim), self._alpha(alpha))

    def _jacobian_checked(self, z, alpha=None):
        return self._map.image_and_jacobian(_as_vector("z", z, self.dim), self._alpha(alpha))

    def parameter_jacobian(self, z, alpha=None):
        """(P(z), dP/dz, dP/dalpha); the columns of dP/dalpha follow :attr:`alpha_names`.

        Parameters
        ----------
        z : array_like, shape (dim,)
            Section state (SI units of :attr:`coordinates`).
        alpha : array_like, shape (len(alpha_names),), optional
            The map's parameters; default :attr:`alpha`.

        Returns
        -------
        z1 : ndarray, shape (dim,)
            The image P(z, alpha).
        A : ndarray, shape (dim, dim)
            The exact Jacobian dP/dz (variational equations and saltation matrices).
        B : ndarray, shape (dim, len(alpha_names))
            The exact parameter Jacobian dP/dalpha.

        Raises
        ------
        StrideError
            A subclass when the stride fails.

        Examples
        --------
        >>> import stridemap as sm
        >>> m = sm.models.Bounding()
        >>> P = sm.ReturnMap(m, sm.policies.FixedTouchdown(anterior=0.20, posterior=0.26))
        >>> z1, A, B = P.parameter_jacobian([0.3, -0.02, 1.2, 0.0, 0.5])
        >>> A.shape, B.shape == (5, len(P.alpha_names))
        ((5, 5), True)
        """
        ev = self._map.evaluate(_as_vector("z", z, self.dim), self._alpha(alpha), "all")
        return np.array(ev.z), np.array(ev.jacobian), np.array(ev.parameter_jacobian)

    def lift(self, z):
        """Sigma(z): the full state, parameter vector and phase at the start of a stride."""
        x0, p0, ph = self._map.lift(_as_vector("z", z, self.dim))
        return np.array(x0), np.array(p0), self._phase_names[ph]

    def energy(self, z):
        """Total mechanical energy (J) of the section state z."""
        x0, p0, ph = self._map.lift(_as_vector("z", z, self.dim))
        e = self.model.energy(ph, x0, p0)
        if not np.isfinite(e):
            raise ValueError(f"z: the energy of this state is not finite (overflow), z = {z}")
        return e

    def batch(self, Z, alphas=None, *, jacobian=False, threads=None, refuted=False):
        """Evaluates every row of ``Z`` (N, dim) in parallel, the GIL released.

        Returns ``(Z1, status)`` or, with ``jacobian=True``, ``(Z1, J, status)`` with J of
        shape (N, dim, dim). ``status[i]`` is 0 for a completed stride, else a code of
        :data:`STATUS` (the row of Z1 is then NaN). ``alphas`` (N, nalpha) gives each
        sample its own parameters; a row with invalid parameters gets the status
        ``invalid_parameter``. ``threads`` defaults to all cores; more threads than cores
        or rows are not started. A failed sample is confirmed as in :meth:`evaluate`
        (``confirm_failures``); with ``refuted=True`` a last array (N,) of bools marks the
        samples whose first run failed and whose confirming run completed.

        Parameters
        ----------
        Z : array_like, shape (N, dim)
            Section states, one per row (SI units of :attr:`coordinates`).
        alphas : array_like, shape (N, len(alpha_names)), optional
            The parameters of each sample; default :attr:`alpha` for every row.
        jacobian : bool
            Also return the exact Jacobians dP/dz.
        threads : int, optional
            Worker threads (0 or ``None``: all cores).
        refuted : bool
            Also return which samples' failures the confirming run refuted.

        Returns
        -------
        Z1 : ndarray, shape (N, dim)
            The images; NaN rows where the stride failed.
        J : ndarray, shape (N, dim, dim)
            The Jacobians (only with ``jacobian=True``).
        status : ndarray of int, shape (N,)
            0 for a completed stride, else the index of its failure in :data:`STATUS`.
        refuted : ndarray of bool, shape (N,)
            Only with ``refuted=True``.

        Raises
        ------
        ValueError
            ``Z`` or ``alphas`` of the wrong shape, or ``threads`` negative. A failed
            stride never raises: it has its status.

        Examples
        --------
        >>> import numpy as np, stridemap as sm
        >>> m = sm.models.Bounding()
        >>> P = sm.ReturnMap(m, sm.policies.FixedTouchdown(anterior=0.20, posterior=0.26))
        >>> Z1, status = P.batch(np.tile([0.3, -0.02, 1.2, 0.0, 0.5], (4, 1)))
        >>> Z1.shape, status.shape
        ((4, 5), (4,))
        """
        Z = check.array("Z", Z, (None, self.dim), finite=False)
        if alphas is not None:
            alphas = check.array("alphas", alphas, (len(Z), len(self.alpha_names)), finite=False)
        threads = 0 if threads is None else check.count("threads", threads, minimum=0)
        jacobian = check.flag("jacobian", jacobian)
        refuted = check.flag("refuted", refuted)
        out = self._map.batch(Z, alphas, jacobian, threads)
        result = [np.asarray(out["z"])]
        if jacobian:
            result.append(np.asarray(out["jacobians"]).reshape(Z.shape[0], self.dim, self.dim))
        result.append(np.asarray(out["status"], dtype=int))
        if refuted:
            result.append(np.asarray(out["refuted"], dtype=bool))
        return tuple(result)

    def simulate(self, z0, strides=1, *, dense_dt=1e-3, alpha=None, max_samples=10 ** 6):
        """Dense trajectory over ``strides`` consecutive strides from ``z0`` (for plots).

        The horizontal position (the state named ``x``, where the model has one) is made
        continuous across strides; other states are joined as each stride gives them. Raises a
        :class:`~stridemap.StrideError` subclass if a stride fails.

        Every sample is kept: one every ``dense_dt`` s (0: none), one at each integrator
        step and two at each event, 8 (n + 2) bytes each for n states. A bounding stride
        at 1.2 m/s keeps about 540 samples (37 KiB) at the default dense_dt, a pronking
        stride about 590 (49 KiB); the arrays are joined at the end, which takes as much
        again. More than ``max_samples`` samples in all raise ``ValueError``; ``dense_dt``
        is 0 or at least 1e-6 s. Ctrl-C stops the call.

        Parameters
        ----------
        z0 : array_like, shape (dim,)
            Section state to start from (SI units of :attr:`coordinates`).
        strides : int
            Consecutive strides, at least 1.
        dense_dt : float
            Sampling interval (s) of the dense output; 0 or at least 1e-6.
        alpha : array_like, optional
            The map's parameters; default :attr:`alpha`.
        max_samples : int
            Most samples kept in all.

        Returns
        -------
        Trajectory
            Times ``t`` (s), states ``x`` (rows, SI units of ``state_names``), phase
            labels, events and the section states ``z`` (``strides + 1`` of them).

        Raises
        ------
        StrideError
            A subclass when a stride fails.
        ValueError
            ``dense_dt`` in (0, 1e-6), or more than ``max_samples`` samples.
        """
        strides = check.count("strides", strides)
        dense_dt = check.nonnegative("dense_dt", dense_dt)
        if 0.0 < dense_dt < 1e-6:
            raise ValueError(f"dense_dt: must be 0 (integrator steps only) or >= 1e-6 s, got {dense_dt:g}")
        max_samples = check.count("max_samples", max_samples, maximum=check.LONG_MAX)
        z = check.vector("z0", z0, self.dim)
        alpha = self._alpha(alpha)
        samples = 0
        ts, xs, phs, events, zs = [], [], [], [], [z.copy()]
        t_off, x_off, x_end = 0.0, 0.0, None
        # The horizontal position (the state named "x", m) is joined across strides (each
        # stride's lift restarts it); a model without one (an angle first, like a walker's
        # stance angle) is joined as its strides give it.
        ix = list(self.model.state_names).index("x") if "x" in self.model.state_names else None
        for _ in range(int(strides)):
            if samples >= max_samples:
                raise ValueError(f"max_samples: {strides} strides from z0 need more than "
                                 f"max_samples = {max_samples} samples at dense_dt = {dense_dt:g} s")
            try:
                ev, (t, x, ph) = self._map.trajectory(z, alpha, dense_dt, max_samples - samples)
            except ValueError as err:
                if "max_samples" not in str(err):
                    raise
                # the core was given what is left of the budget: report the call's limit
                raise ValueError(f"max_samples: {strides} strides from z0 need more than max_samples = "
                                 f"{max_samples} samples at dense_dt = {dense_dt:g} s (stride {len(zs)} "
                                 f"ran out after {samples} samples); use a larger dense_dt or max_samples") from None
            samples += len(t)
            t = np.asarray(t) + t_off
            x = np.array(x)
            if x_end is not None and ix is not None:
                x_off = x_end - x[0, ix]
            if ix is not None:
                x[:, ix] += x_off
            ts.append(t)
            xs.append(x)
            phs.append(np.asarray(ph))
            for e in ev.simulation.events:
                xe = np.array(e.x)
                if ix is not None:
                    xe[ix] += x_off
                events.append(dict(guard=self._guard_names[e.guard], time=e.t + t_off,
                                   **{"from": self._phase_names[e.from_phase]},
                                   to=None if e.to_phase < 0 else self._phase_names[e.to_phase], x=xe,
                                   p=np.array(e.p), x_offset=x_off))
            t_off = t[-1]
            x_end = x[-1, ix] if ix is not None else None
            z = np.array(ev.z)
            zs.append(z.copy())
        return Trajectory(t=np.concatenate(ts), x=np.vstack(xs), phase=np.concatenate(phs),
                          phase_names=list(self._phase_names), state_names=list(self.model.state_names),
                          events=events, z=zs)


# The direct bindings of ReturnMap.__call__ and ReturnMap.jacobian (python/src/analysis/analysis.cpp).
_core._bind_return_map_calls(ReturnMap)
