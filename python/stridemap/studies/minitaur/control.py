"""Discrete LQR on the Minitaur's return map (seed 002, (3.23)-(3.26), weights (4.4)), the
controllers of the thesis' gaits, and recovery from a step down (section 4.1.3,
Table 4.1)."""
import numpy as np

from ... import _core
from ..._util import validate as check
from ...control.stride_lqr import StrideLqr
from ...gaits.gait import fixed_point
from ...maps.return_map import ReturnMap
from ...models.minitaur import Minitaur
from ...policies.minitaur import VirtualPivot
from .diagnostics import stride_diagnostics
from .tables import thesis_tables

__all__ = ["ALPHA_SETS", "DLQR_Q_4_4", "DLQR_R_4_4", "VppDlqr", "stepped_map", "recovers", "max_step_down",
           "table_controller", "as_controller"]


#: The input parameter sets of (4.8) as names of VirtualPivot parameters (alpha_1 needs
#: ``symmetric=False, thrust=True``, alpha_2 ``symmetric=False``, alpha_3 and alpha_4 work
#: with either policy; alpha_4 keeps l and theta_td at their nominal values).
ALPHA_SETS = {
    "alpha_1": ("k_p", "k_a", "d_p", "d_a", "l_p", "theta_td_p", "l_a", "theta_td_a", "p_p", "p_a"),
    "alpha_2": ("k_p", "k_a", "d_p", "d_a", "l_p", "theta_td_p", "l_a", "theta_td_a"),
    "alpha_3": ("k_p", "k_a", "d_p", "d_a", "l_p", "theta_td_p"),
    "alpha_4": ("k_p", "k_a", "d_p", "d_a"),
}


#: DLQR weights (4.4): Q on z, and R as 1/max|beta_i|^2 on alpha_1 = (k_p, k_a, d_p, d_a,
#: l_p, theta_td_p, l_a, theta_td_a, p_p, p_a), the first ten of the twelve entries the
#: thesis' (4.4) lists (the last two, 1/2^2, have no input and are dropped).
DLQR_Q_4_4 = np.diag([4.0, 4.0, 4.0, 0.01, 0.01, 0.01])
_R_SCALE = {"k_p": 4000.0, "k_a": 4000.0, "d_p": 0.2, "d_a": 0.2, "l_p": 0.22, "theta_td_p": 2.0,
            "l_a": 0.22, "theta_td_a": 2.0, "p_p": 2.0, "p_a": 2.0}


def DLQR_R_4_4(names):
    """R of (4.4) for the inputs ``names`` (a subset of alpha_2)."""
    return np.diag([1.0 / _R_SCALE[n] ** 2 for n in names])


class VppDlqr(StrideLqr):
    """Discrete LQR on the return map (3.23)-(3.26): ``A = dP/dx``, ``B = dP/dalpha``
    (the columns of the inputs ``inputs``, a subset of the policy's parameters) at the
    fixed point ``z_star``, gain ``K`` from ``sm.dlqr`` with weights ``Q``, ``R``
    (default (4.4)), and the stride law ``alpha[k] = r - K (x[k] - p)``: the generic
    :class:`stridemap.control.stride_lqr.StrideLqr` with the thesis' weights, on a Minitaur under
    :class:`VirtualPivot`, and with the Minitaur's stride bookkeeping in :meth:`VppDlqr.run`.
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
    m = P.model
    q = dict(zip(m.parameter_names, m.parameter_values))
    model = Minitaur(q["mass"], q["inertia"], q["hip_spacing"], q["gravity"], q["start_x"],
                     leg=m.leg, terrain=terrain)
    o = P._map.options
    return ReturnMap(model, P.policy, P.section_name, integrator=P.integrator, rtol=o.rtol, atol=o.atol,
                     max_phase_time=o.max_phase_time, max_steps=o.max_steps, max_step=o.max_step,
                     max_events=o.max_events)


def as_controller(controller):
    """``controller`` if it is a :class:`VppDlqr`, else ``TypeError``."""
    if not isinstance(controller, VppDlqr):
        raise TypeError(f"controller: expected a minitaur.VppDlqr, got {type(controller).__name__}")
    return controller


def stepped_map(controller, depth, at):
    """The return map of ``controller`` (a :class:`VppDlqr`) on its own model with the
    ground stepping down by ``depth`` (m, >= 0) at x = ``at`` (m); flat ground for 0."""
    as_controller(controller)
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
    as_controller(controller)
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


def table_controller(speed, *, inputs=None, rtol=1e-12, tol=1e-10):
    """The DLQR controller (3.23)-(3.26), weights (4.4), on the input set alpha_3 at
    the Table 4.2/4.3 gait of forward speed ``speed`` (m/s), polished by Newton with
    k_a = k_p (the table's k_a differs by <= 5e-4 N/m; see docs/minitaur.md)."""
    rows = {r["vx"]: r for r in thesis_tables()["rows"]}
    row = rows[check.choice("speed", speed, sorted(rows))]
    rtol, tol = check.positive("rtol", rtol), check.positive("tol", tol)
    a = list(row["alpha"])
    a[1] = a[0]
    P = ReturnMap(Minitaur(), VirtualPivot(*a), rtol=rtol, atol=rtol)
    fp = fixed_point(P, row["state"], tol=tol)
    return VppDlqr(P, fp.z, inputs=ALPHA_SETS["alpha_3"] if inputs is None else inputs)
