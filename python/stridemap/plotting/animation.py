"""The model moving through a trajectory: :func:`animate` (a Matplotlib ``FuncAnimation``),
:func:`save_animation` (GIF with Pillow, MP4 with ffmpeg) and :func:`strobe` (poses at
equal time steps superimposed along the path, a Figure).

The stick figure comes from the model's traits (``ModelTraits(drawing=...)``,
:mod:`stridemap.maps.drawing`); nothing here names a model. See docs/animation.md.

Frames: frame ``k`` is at the time ``t_k = t_0 + k * speed / fps`` (``speed``: the
trajectory's seconds per second of animation), ``k = 0 .. K`` with ``K = floor((t_end -
t_0) * fps / speed)`` (a relative 1e-9 is forgiven, so a trajectory of exactly ``K``
frame steps has ``K + 1`` frames); or the frame times given as ``times``. Each frame
draws the first sample of the trajectory at or after its time (a sample, never a state
interpolated across an event), so frame 0 is the trajectory's first sample.
"""
import shutil
from pathlib import Path

import numpy as np

from .._util import validate as check
from .drawing import StickFigure, centre_name, check_trajectory, draw_ground, extent, frame_samples, poses

__all__ = ["animate", "save_animation", "strobe", "frame_times", "MAX_FRAMES"]

#: The most frames :func:`animate` makes (a GIF of more is minutes of drawing).
MAX_FRAMES = 2000


def frame_times(traj, fps=25.0, speed=1.0):
    """The frame times (s) of :func:`animate` for ``traj`` at ``fps`` frames per second
    of animation and ``speed`` seconds of trajectory per second of animation (the rule of
    the module docstring)."""
    traj = check_trajectory(traj)
    fps = check.positive("fps", fps)
    speed = check.positive("speed", speed)
    t0, t1 = float(traj.t[0]), float(traj.t[-1])
    step = speed / fps
    n = int(np.floor((t1 - t0) / step * (1.0 + 1e-9))) + 1
    return t0 + step * np.arange(n)


def _label(traj, i):
    return f"{traj.phase_names[traj.phase[i]]}   t = {traj.t[i]:.3f} s"


def _axes(ax, figsize, layout="constrained"):
    import matplotlib.pyplot as plt
    from matplotlib.axes import Axes

    if ax is None:
        fig, ax = plt.subplots(figsize=figsize, layout=layout)
        return fig, ax, True
    if not isinstance(ax, Axes):
        raise TypeError(f"ax: expected a matplotlib Axes or None, got {check.show(ax)} ({type(ax).__name__})")
    return ax.figure, ax, False


def _style(ax, limits, title):
    ax.set_xlim(*limits[:2])
    ax.set_ylim(*limits[2:])
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(True, lw=0.4, alpha=0.4)
    if title is not None:
        if not isinstance(title, str):
            raise TypeError(f"title: expected a string or None, got {title!r}")
        ax.set_title(title)


def animate(traj, model, *, fps=25.0, speed=1.0, times=None, window=None, ax=None, title=None,
            figsize=(7.0, 3.0), close=True):
    """The model drawn as a stick figure moving through a trajectory.

    Parameters
    ----------
    traj : stridemap.Trajectory
        From :meth:`stridemap.ReturnMap.simulate` (its events carry the parameter vector
        the drawing reads).
    model : stridemap model
        The trajectory's model; its traits give the drawing (``TypeError`` if they have
        none).
    fps : float
        Frames per second of animation (> 0); the frames' interval is ``1000 / fps`` ms.
    speed : float
        Seconds of trajectory per second of animation (> 0): 0.25 plays at a quarter of
        real time. Frame ``k`` is at ``t_0 + k * speed / fps`` (module docstring).
    times : array_like, optional
        The frame times (s) instead, increasing, within the trajectory's time span.
    window : float, optional
        Width (m) of a view that follows the model; default a fixed view holding every
        frame.
    ax : matplotlib Axes, optional
        Where to draw (a new figure when None).
    title : str, optional
        Axes title.
    figsize : (float, float)
        Size (in) of a new figure.
    close : bool
        Close a new figure (the animation keeps it), so a notebook shows the animation
        and not its first frame as well.

    Returns
    -------
    matplotlib.animation.FuncAnimation
        Displayed inline in Jupyter (its ``_repr_html_`` is ``to_jshtml``); save it with
        :func:`save_animation`. Its artists hold frame 0 when it is returned; the toes are
        ``Line2D`` artists with ``gid = "toe:<point name>"``. Its attributes
        ``frame_times``, ``frame_samples`` (the sample drawn at each frame), ``ax`` and
        ``draw_frame(k)`` (moves the artists to frame ``k``).

    Raises
    ------
    TypeError
        ``traj`` is not a Trajectory, ``model`` has no drawing, ``ax`` is not an Axes.
    ValueError
        A trajectory without samples or events, ``fps`` or ``speed`` not positive, frame
        times outside the trajectory or not increasing, more than :data:`MAX_FRAMES`
        frames, a drawing that fails at a sample.
    """
    from matplotlib.animation import FuncAnimation

    traj = check_trajectory(traj)
    fps = check.positive("fps", fps)
    speed = check.positive("speed", speed)
    close = check.flag("close", close)
    if times is None:
        times = frame_times(traj, fps, speed)
    else:
        times = check.array("times", times, ndim=1)
        if times.size == 0 or np.any(np.diff(times) <= 0):
            raise ValueError(f"times: expected increasing frame times, got {check.show(times)}")
        if times[0] < traj.t[0] or times[-1] > traj.t[-1]:
            raise ValueError(f"times: the frame times [{times[0]:g}, {times[-1]:g}] s leave the trajectory's "
                             f"[{traj.t[0]:g}, {traj.t[-1]:g}] s")
    if len(times) > MAX_FRAMES:
        raise ValueError(f"fps: {len(times)} frames (fps = {fps:g}, speed = {speed:g} over "
                         f"{traj.t[-1] - traj.t[0]:.3g} s) exceed MAX_FRAMES = {MAX_FRAMES}; lower fps or raise speed")
    if window is not None:
        window = check.positive("window", window)
    samples = frame_samples(traj, times)
    drawing, pose_list = poses(traj, model, samples)
    # no layout engine: the layout is set once below, not again at every frame
    fig, ax, own = _axes(ax, figsize, layout=None)
    x0, x1, y0, y1 = extent(drawing, pose_list)
    centre = centre_name(drawing)
    draw_ground(ax, drawing, x0 - (window or 0.0), x1 + (window or 0.0))
    _style(ax, (x0, x1, y0, y1), title)
    stick = StickFigure(ax, drawing)
    label = ax.text(0.01, 0.98, "", transform=ax.transAxes, ha="left", va="top", fontsize=9, gid="label",
                    bbox=dict(facecolor="white", alpha=0.7, lw=0))

    def frame(k):
        pose = pose_list[k]
        if window is not None:
            c = pose[centre][0]
            ax.set_xlim(c - window / 2, c + window / 2)
        label.set_text(_label(traj, samples[k]))
        return [*stick.update(pose), label]

    frame(0)
    if own:
        fig.tight_layout()
    anim = FuncAnimation(fig, frame, frames=len(pose_list), interval=1000.0 / fps, blit=False, repeat=True)
    anim.frame_times = np.asarray(times)
    anim.frame_samples = samples
    anim.ax = ax
    anim.draw_frame = frame
    anim.fps = fps
    anim._repr_html_ = anim.to_jshtml
    if own and close:
        import matplotlib.pyplot as plt
        plt.close(fig)
    return anim


def save_animation(anim, path, *, fps=None, dpi=80):
    """Writes ``anim`` (from :func:`animate`) to ``path``: a ``.gif`` with Pillow, an
    ``.mp4`` with ffmpeg (``RuntimeError`` when ``ffmpeg`` is not on the PATH). ``fps``
    defaults to the animation's. Returns the path."""
    from matplotlib.animation import Animation, FFMpegWriter, PillowWriter

    if not isinstance(anim, Animation):
        raise TypeError(f"anim: expected a matplotlib animation (sm.plotting.animate), got {type(anim).__name__}")
    path = Path(path)
    fps = check.positive("fps", fps if fps is not None else getattr(anim, "fps", 25.0))
    dpi = check.positive("dpi", dpi)
    suffix = path.suffix.lower()
    if suffix == ".gif":
        writer = PillowWriter(fps=fps)
    elif suffix == ".mp4":
        if shutil.which("ffmpeg") is None:
            raise RuntimeError(f"path: writing {path.name} (MP4) needs ffmpeg, which is not on the PATH; "
                               f"install ffmpeg or save a .gif (Pillow)")
        writer = FFMpegWriter(fps=fps)
    else:
        raise ValueError(f"path: expected a .gif or .mp4 file name, got {str(path)!r}")
    anim.save(str(path), writer=writer, dpi=dpi)
    return path


def strobe(traj, model, *, count=8, dt=None, ax=None, title=None, figsize=(8.0, 3.0), trace=True):
    """Poses of the model at equal time steps superimposed along its path (like the
    snapshot figures of the seeds), older poses fainter.

    ``count`` poses at ``t_0 + k (t_end - t_0) / (count - 1)``, ``k = 0 .. count - 1``, or,
    with ``dt`` (s), poses at ``t_0 + k dt`` for ``k = 0 .. floor((t_end - t_0) / dt)``; each
    draws the first sample at or after its time. ``trace`` draws the path of the model's
    centre point (its ``com`` or ``mass``), a dotted line with ``gid = "path"``. Returns
    the matplotlib Figure; its toes are ``Line2D`` artists with ``gid = "toe:<point
    name>"``, one per pose and toe.
    """
    traj = check_trajectory(traj)
    t0, t1 = float(traj.t[0]), float(traj.t[-1])
    if dt is not None:
        dt = check.positive("dt", dt)
        times = t0 + dt * np.arange(int(np.floor((t1 - t0) / dt * (1.0 + 1e-9))) + 1)
    else:
        count = check.count("count", count)
        times = np.linspace(t0, t1, count) if count > 1 else np.array([t0])
    if len(times) > MAX_FRAMES:
        raise ValueError(f"dt: {len(times)} poses exceed MAX_FRAMES = {MAX_FRAMES}")
    trace = check.flag("trace", trace)
    samples = frame_samples(traj, times)
    drawing, pose_list = poses(traj, model, samples)
    fig, ax, _ = _axes(ax, figsize)
    x0, x1, y0, y1 = extent(drawing, pose_list)
    draw_ground(ax, drawing, x0, x1)
    for k, pose in enumerate(pose_list):
        StickFigure(ax, drawing, alpha=0.25 + 0.75 * (k + 1) / len(pose_list)).update(pose)
    if trace:
        centre = centre_name(drawing)
        xy = np.array([pose[centre] for pose in poses(traj, model, range(len(traj.t)), [centre])[1]])
        ax.plot(xy[:, 0], xy[:, 1], ":", color="0.4", lw=1.0, zorder=0, gid="path")
    _style(ax, (x0, x1, y0, y1), title)
    return fig
