"""Generic drawing of a model's stick figure (:class:`~stridemap.maps.drawing.Drawing`)
with matplotlib artists: the poses of a trajectory's samples and the artists of one pose.

Nothing here names a model: the points, segments, body, masses, toes and ground come
from the model's traits (:func:`stridemap.maps.traits.drawing_of`).
"""
import numpy as np

from ..maps.return_map import Trajectory
from ..maps.traits import drawing_of

__all__ = ["StickFigure", "frame_samples", "poses", "centre_name", "extent", "draw_ground", "check_trajectory"]

#: Colours of the parts of a stick figure.
COLOURS = dict(segment="k", body="tab:blue", mass="tab:orange", toe="tab:red", ground="tab:green")


def check_trajectory(traj):
    """``traj`` as a Trajectory with samples (``TypeError`` / ``ValueError`` naming it)."""
    if not isinstance(traj, Trajectory):
        raise TypeError(f"traj: expected a stridemap Trajectory (ReturnMap.simulate), got {type(traj).__name__}")
    if len(traj.t) == 0:
        raise ValueError("traj: the trajectory has no samples (len(traj.t) == 0): nothing to draw")
    return traj


def centre_name(drawing):
    """The point a view follows and a strobe figure traces: ``com`` or ``mass`` where the
    drawing has one, else its first point."""
    return next((n for n in ("com", "mass") if n in drawing.points), next(iter(drawing.points)))


def frame_samples(traj, times):
    """The sample drawn at each frame time: the first sample at or after it (a sample of
    the trajectory, never a state interpolated across an event)."""
    t = np.asarray(traj.t, dtype=float)
    return np.minimum(np.searchsorted(t, np.asarray(times, dtype=float), side="left"), len(t) - 1)


def poses(traj, model, samples, names=None):
    """``(drawing, [pose of each sample])``: each pose a dict point name -> (x, y) in the
    trajectory's frame (only the points ``names``, default all). The point functions see
    a sample as the simulator held it, in its stride's own frame (``x`` less the
    stride's offset, with the parameter vector of :meth:`~stridemap.Trajectory.parameters`);
    the points are shifted back by the offset."""
    drawing = drawing_of(model)
    if traj.state_names and list(traj.state_names) != list(model.state_names):
        raise ValueError(f"model: the trajectory's states {list(traj.state_names)} are not those of "
                         f"{model.name} {list(model.state_names)}")
    P, offsets = traj.parameters(), traj.x_offsets()
    phases = list(traj.phase_names)
    names = list(drawing.points) if names is None else list(names)
    out = []
    for i in samples:
        x = np.array(traj.x[i], dtype=float)
        x[0] -= offsets[i]
        shift = np.array([offsets[i], 0.0])
        try:
            out.append({n: drawing.point(n, x, P[i], phases[traj.phase[i]]) + shift for n in names})
        except (ValueError, ArithmeticError) as err:
            raise ValueError(f"model: the drawing of {model.name} failed at sample {i} (t = {traj.t[i]:.6g} s, "
                             f"phase {phases[traj.phase[i]]}): {err}") from err
    return drawing, out


def extent(drawing, pose_list, margin=0.1):
    """Axis limits ``(x0, x1, y0, y1)`` holding every point of every pose and the ground
    under them, with ``margin`` of the larger span on each side."""
    xy = np.array([v for pose in pose_list for v in pose.values()])
    x0, x1 = xy[:, 0].min(), xy[:, 0].max()
    g = drawing.ground.profile(x0, x1)[1]
    y0, y1 = min(xy[:, 1].min(), g.min()), max(xy[:, 1].max(), g.max())
    pad = margin * max(x1 - x0, y1 - y0, 1e-3)
    return x0 - pad, x1 + pad, y0 - pad, y1 + pad


class StickFigure:
    """The artists of one stick figure on ``ax``: a line per segment, a polygon for the
    body, a circle per mass, a marker per toe (a ``Line2D`` with ``gid = "toe:<point
    name>"``, whose ``get_xydata()`` is the toe's position); ``update`` moves them to
    a pose."""

    def __init__(self, ax, drawing, alpha=1.0, zorder=2):
        from matplotlib.patches import Circle, Polygon

        self.drawing = drawing
        self.segments = [ax.plot([], [], "-", color=COLOURS["segment"], lw=2.0, alpha=alpha, zorder=zorder,
                                 solid_capstyle="round", gid="segment:" + "-".join(s))[0] for s in drawing.segments]
        self.body = None
        if drawing.body:
            self.body = Polygon(np.zeros((len(drawing.body), 2)), closed=True, facecolor=COLOURS["body"],
                                edgecolor="k", lw=1.0, alpha=0.85 * alpha, zorder=zorder + 1, gid="body")
            ax.add_patch(self.body)
        self.masses = {}
        for name, r in drawing.masses.items():
            c = Circle((0.0, 0.0), r, facecolor=COLOURS["mass"], edgecolor="k", lw=0.8, alpha=alpha,
                       zorder=zorder + 2, gid="mass:" + name)
            ax.add_patch(c)
            self.masses[name] = c
        self.toes = {name: ax.plot([], [], "o", color=COLOURS["toe"], ms=4, alpha=alpha, zorder=zorder + 3,
                                   gid="toe:" + name)[0] for name in drawing.toes}

    def update(self, pose):
        for line, names in zip(self.segments, self.drawing.segments):
            xy = np.array([pose[n] for n in names])
            line.set_data(xy[:, 0], xy[:, 1])
        if self.body is not None:
            self.body.set_xy(np.array([pose[n] for n in self.drawing.body]))
        for name, c in self.masses.items():
            c.set_center(tuple(pose[name]))
        for name, line in self.toes.items():
            line.set_data([pose[name][0]], [pose[name][1]])
        return self.artists()

    def artists(self):
        return [*self.segments, *([self.body] if self.body is not None else []), *self.masses.values(),
                *self.toes.values()]


def draw_ground(ax, drawing, x0, x1):
    """The ground between ``x0`` and ``x1`` (m), a line with ``gid = "ground"``."""
    xs, ys = drawing.ground.profile(x0, x1)
    return ax.plot(xs, ys, "-", color=COLOURS["ground"], lw=1.5, zorder=1, gid="ground")[0]
