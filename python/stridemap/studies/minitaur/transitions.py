"""Safe gait transitions of the Minitaur (seed 002, section 4.2, Figs 4.10-4.11): switch the
DLQR controller's target gait and check the motor and friction limits stride by stride."""
from dataclasses import dataclass, field

import numpy as np

from ... import _core
from ..._util import validate as check
from ..._util.progress import check_progress, progress as progress_bar
from .control import as_controller
from .diagnostics import MOTOR_LIMITS, MotorLimits, stride_diagnostics

__all__ = ["TransitionResult", "transition_simulation", "simulated_transition_matrix"]


@dataclass
class TransitionResult:
    """Strides of a switch from gait ``a`` to gait ``b`` (Figs 4.10-4.11)."""

    z: np.ndarray                    #: section states z_0 .. z_n
    forward_speed: np.ndarray        #: mean forward speed of each stride, m/s
    peak_torque: np.ndarray          #: per stride, N m
    peak_speed: np.ndarray           #: per stride, rad/s
    peak_friction_ratio: np.ndarray  #: per stride
    within_limits: np.ndarray        #: per stride
    failure: str = None              #: the StrideError message if a stride failed
    distance: float = float("nan")   #: |z_n - z*_b| at the end
    converged: bool = False          #: reached z*_b within tol, every stride completed
    diagnostics: list = field(default_factory=list)   #: StrideDiagnostics per stride

    @property
    def succeeded(self):
        """Converged to the target gait with every stride inside the limits."""
        return self.converged and bool(np.all(self.within_limits))


def transition_simulation(a, b, *, via=(), strides_before=2, strides_via=15, strides_after=20,
                          limits=None, tol=1e-3, dense_dt=5e-4):
    """Runs ``strides_before`` strides of controller ``a`` (a
    :class:`~stridemap.studies.minitaur.VppDlqr`) from its fixed point, then switches the target
    to each controller of ``via`` for ``strides_via`` strides and finally to ``b``
    (alpha = r_b - K_b (z - z*_b)) for ``strides_after`` strides, evaluating every
    stride's motor torques, speeds and friction ratio with
    :func:`stridemap.studies.minitaur.stride_diagnostics` against ``limits`` (default
    :data:`~stridemap.studies.minitaur.MOTOR_LIMITS`). A failing stride (fall, double stance,
    phase order) ends the run with ``failure`` set."""
    as_controller(a)
    as_controller(b)
    if isinstance(via, (str, bytes)) or not hasattr(via, "__iter__"):
        raise TypeError(f"via: expected a sequence of controllers, got {via!r}")
    via = [as_controller(c) for c in via]
    strides_before = check.count("strides_before", strides_before, minimum=0)
    strides_via = check.count("strides_via", strides_via, minimum=0)
    strides_after = check.count("strides_after", strides_after)
    limits = MOTOR_LIMITS if limits is None else limits
    if not isinstance(limits, MotorLimits):
        raise TypeError(f"limits: expected a minitaur.MotorLimits, got {type(limits).__name__}")
    tol = check.positive("tol", tol)
    z = np.array(a.z_star, float)
    zs, vx, tq, sp, fr, ok, diags = [z.copy()], [], [], [], [], [], []
    failure = None
    plan = [a] * strides_before
    for c in via:
        plan += [c] * strides_via
    plan += [b] * strides_after
    for c in plan:
        try:
            d = stride_diagnostics(c.P, z, 1, alphas=c.alpha, dense_dt=dense_dt)
        except _core.StrideError as e:
            failure = f"{type(e).__name__}: {e}"
            break
        diags.append(d)
        z = np.array(d.z[-1])
        zs.append(z.copy())
        vx.append(float((d.x[-1, 0] - d.x[0, 0]) / (d.t[-1] - d.t[0])))
        tq.append(d.peak_torque)
        sp.append(d.peak_speed)
        fr.append(d.peak_friction_ratio)
        ok.append(d.within(limits))
    dist = float(np.linalg.norm(z - b.z_star))
    return TransitionResult(z=np.array(zs), forward_speed=np.array(vx), peak_torque=np.array(tq),
                            peak_speed=np.array(sp), peak_friction_ratio=np.array(fr),
                            within_limits=np.array(ok, bool), failure=failure, distance=dist,
                            converged=failure is None and dist < tol, diagnostics=diags)


def simulated_transition_matrix(controllers, *, rows=None, strides_after=60, progress=None, **kwargs):
    """The transition matrix by direct simulation: ``T[i, j]`` is 1 when the switch from
    gait i to gait j (:func:`transition_simulation`, one stride at i first) converges
    with every stride inside the limits, 0 otherwise (-1 on the diagonal and for rows
    not in ``rows``); also returns the :class:`TransitionResult` per pair.

    Parameters
    ----------
    progress : bool or None, optional
        A bar of the pairs simulated; None shows it in a terminal or a notebook only
        (docs/progress.md).
    """
    progress = check_progress(progress)
    n = len(controllers)
    rows = range(n) if rows is None else [check.count("rows", i, minimum=0, maximum=n - 1) for i in rows]
    T = -np.ones((n, n), int)
    results = {}
    pairs = [(i, j) for i in rows for j in range(n) if i != j]
    with progress_bar(progress, total=len(pairs), desc="transitions", unit="pair") as bar:
        for i, j in pairs:
            r = transition_simulation(controllers[i], controllers[j], strides_before=1,
                                      strides_after=strides_after, **kwargs)
            results[(i, j)] = r
            T[i, j] = int(r.succeeded)
            bar.update(1)
    return T, results
