"""State traces, eigenvalues and families (matplotlib).

- :func:`plot_trajectory` -- the states of a :class:`~stridemap.Trajectory` over time,
  one panel per state, with a vertical line at every touchdown and liftoff (like
  Fig. 3 of seed 003, Liu & Poulakakis).
- :func:`plot_eigenvalues` -- eigenvalues in the complex plane with the unit circle
  (like the root locus of Fig. 6 of seed 003).
- :func:`plot_family` -- a :class:`~stridemap.Family`: spectral radius
  against the continuation parameter, with its folds and stability changes.

The root locus of seed 003 is :func:`stridemap.studies.bounding.plot_root_locus`.
Each returns the matplotlib :class:`~matplotlib.figure.Figure` they drew on.
"""
import numpy as np

from .._util import validate as check
from ..gaits.continuation import Family
from ..maps.return_map import Trajectory

__all__ = ["plot_trajectory", "plot_eigenvalues", "plot_family", "state_label", "one_axes",
           "EVENT_STYLES", "FAMILY_QUANTITIES"]

#: Axis labels of the continuation parameters of :func:`stridemap.continuation.continue_family`.
_PARAMETER_LABELS = {
    "speed": r"forward speed $\dot{x}$ (m/s)",
    "energy": "total energy $E$ (J)",
    "touchdown_anterior": r"anterior touchdown angle $\gamma_a^{td}$ (rad)",
    "touchdown_posterior": r"posterior touchdown angle $\gamma_p^{td}$ (rad)",
    "stiffness": "leg stiffness $k$ (N/m)",
    "mass": "mass $m$ (kg)",
    "inertia": "pitch inertia $J$ (kg m$^2$)",
    "hip_to_com": "hip-to-CoM distance $L$ (m)",
    "leg_length": "leg length $l_0$ (m)",
    "gravity": "gravity $g$ (m/s$^2$)",
}

#: The per-point quantities of a Family that :func:`plot_family` can draw.
FAMILY_QUANTITIES = ("spectral_radius", "values", "speed", "energy", "period", "abs_det",
                     "symmetry_residual", "residual", "arclength", "slope")

#: Axis labels (mathtext symbol, SI unit) of the state names of the built-in models.
_STATE_LABELS = {
    "x": ("$x$", "m"),
    "y": ("$y$", "m"),
    "theta": (r"$\theta$", "rad"),
    "xd": (r"$\dot{x}$", "m/s"),
    "yd": (r"$\dot{y}$", "m/s"),
    "thetad": (r"$\dot{\theta}$", "rad/s"),
}

#: How each guard of the built-in models is drawn: (label, colour, line style).
#: Touchdowns are solid and liftoffs dashed; anterior red, posterior blue.
EVENT_STYLES = {
    "touchdown_anterior": ("anterior touchdown", "tab:red", "-"),
    "liftoff_anterior": ("anterior liftoff", "tab:red", "--"),
    "touchdown_posterior": ("posterior touchdown", "tab:blue", "-"),
    "liftoff_posterior": ("posterior liftoff", "tab:blue", "--"),
    "touchdown": ("touchdown", "tab:green", "-"),
    "liftoff": ("liftoff", "tab:green", "--"),
    "apex": ("apex", "0.55", ":"),
}

#: Short tags written above the top panel at each event.
_EVENT_TAGS = {
    "touchdown_anterior": r"TD$_a$", "liftoff_anterior": r"LO$_a$",
    "touchdown_posterior": r"TD$_p$", "liftoff_posterior": r"LO$_p$",
    "touchdown": "TD", "liftoff": "LO", "apex": "apex",
}


def state_label(name):
    """Axis label with SI unit for a state name, e.g. ``"thetad"`` -> ``r"$\\dot{\\theta}$ (rad/s)"``.

    Unknown names are returned unchanged.
    """
    sym, unit = _STATE_LABELS.get(name, (name, None))
    return sym if unit is None else f"{sym} ({unit})"


def _axes_list(ax):
    """None, or ``ax`` (one matplotlib Axes or a sequence / array of them) as a list."""
    from matplotlib.axes import Axes
    if ax is None:
        return None
    if isinstance(ax, Axes):
        return [ax]
    if isinstance(ax, (str, bytes, dict)) or not hasattr(ax, "__iter__"):
        raise TypeError(f"ax: expected a matplotlib Axes, a sequence of Axes or None, got {check.show(ax)} "
                        f"({type(ax).__name__})")
    axes = list(np.ravel(np.asarray(ax, dtype=object)))
    bad = [a for a in axes if not isinstance(a, Axes)]
    if bad:
        raise TypeError(f"ax: expected a matplotlib Axes, a sequence of Axes or None, got an entry "
                        f"{check.show(bad[0])} ({type(bad[0]).__name__})")
    if not axes:
        raise ValueError("ax: an empty sequence of Axes, got []")
    return axes


def one_axes(ax):
    """None, or one matplotlib Axes."""
    from matplotlib.axes import Axes
    if ax is not None and not isinstance(ax, Axes):
        raise TypeError(f"ax: expected a matplotlib Axes or None, got {check.show(ax)} ({type(ax).__name__})")
    return ax


def plot_trajectory(traj, ax=None, states=None, *, events=True, event_tags=True, apex=False,
                    legend=True, title=None, **line_kwargs):
    """Plots the states of a trajectory over time, with vertical lines at its events.

    Parameters
    ----------
    traj : stridemap.Trajectory
        From :meth:`stridemap.ReturnMap.simulate`.
    ax : matplotlib Axes, sequence of Axes, or None
        One Axes per state (a new figure with one panel per state when None). A single
        Axes with several states draws them all on it, with a legend.
    states : sequence of str, optional
        State names (or column indices) to plot; default all states but the cyclic
        horizontal position ``x``.
    events : bool
        Draw a vertical line at every touchdown and liftoff (solid: touchdown, dashed:
        liftoff; red: anterior leg, blue: posterior leg, green: the SLIP's leg).
    event_tags : bool
        Write a short tag (TD_a, LO_a, TD_p, LO_p) above the top panel at each line.
    apex : bool
        Also draw the (no-op) flight-apex events.
    legend : bool
        Add a legend of the event lines.
    title : str, optional
        Figure title.
    line_kwargs
        Passed to ``Axes.plot`` for the state curves.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from matplotlib.transforms import blended_transform_factory

    if not isinstance(traj, Trajectory):
        raise TypeError(f"traj: expected a stridemap Trajectory (ReturnMap.simulate), got {type(traj).__name__}")
    events, event_tags, apex, legend = (check.flag(n, v) for n, v in (
        ("events", events), ("event_tags", event_tags), ("apex", apex), ("legend", legend)))
    _title(title)
    names = list(traj.state_names)
    if states is None:
        states = [n for n in names if n != "x"] or names
    cols = []
    if isinstance(states, str):
        states = [states]
    for s in states:
        if isinstance(s, (bool, np.bool_)):
            raise TypeError(f"states: expected state names or column indices, got {s!r}")
        if isinstance(s, (int, np.integer)):
            if not 0 <= s < len(names):
                raise ValueError(f"states: index {s} out of range for {len(names)} states")
            cols.append(int(s))
        elif s in names:
            cols.append(names.index(s))
        else:
            raise ValueError(f"states: unknown state {s!r} (known: {names})")
    if not cols:
        raise ValueError(f"states: nothing to plot, got {states!r}")

    axes = _axes_list(ax)
    own = axes is None
    if own:
        fig, axes = plt.subplots(len(cols), 1, sharex=True, squeeze=False,
                                 figsize=(8.0, 1.35 * len(cols) + 1.1), layout="constrained")
        axes = list(axes[:, 0])
    fig = axes[0].figure
    single = len(axes) == 1 and len(cols) > 1
    if not single and len(axes) != len(cols):
        raise ValueError(f"ax: got {len(axes)} axes for {len(cols)} states")

    t = np.asarray(traj.t)
    x = np.asarray(traj.x)
    kw = dict(color="k", lw=1.3)
    kw.update(line_kwargs)
    for k, c in enumerate(cols):
        a = axes[0] if single else axes[k]
        if single:
            a.plot(t, x[:, c], label=state_label(names[c]), **{**kw, "color": f"C{k}"})
        else:
            a.plot(t, x[:, c], **kw)
            a.set_ylabel(state_label(names[c]))
        a.grid(True, lw=0.4, alpha=0.5)
        a.margins(x=0)
    if single:
        axes[0].set_ylabel("state (SI units)")
    axes[-1].set_xlabel("time $t$ (s)")

    used, handles = [], []
    if events:
        drawn, seen = [], set()
        for e in traj.events:
            key = (e["guard"], round(float(e["time"]), 9))  # a section event ends one stride and starts the next
            if e["guard"] in EVENT_STYLES and (apex or e["guard"] != "apex") and key not in seen:
                seen.add(key)
                drawn.append(e)
        for a in (axes[:1] if single else axes):
            for e in drawn:
                _, color, ls = EVENT_STYLES[e["guard"]]
                a.axvline(e["time"], color=color, ls=ls, lw=0.9, alpha=0.8, zorder=0)
        present = {e["guard"] for e in drawn}
        used = [g for g in EVENT_STYLES if g in present]  # legend in a fixed order
        if event_tags and drawn:
            top = axes[0]
            tr = blended_transform_factory(top.transData, top.transAxes)
            t0, t1 = t[0], t[-1]
            for e in drawn:
                if t0 - 1e-12 <= e["time"] <= t1 + 1e-12:
                    top.text(e["time"], 1.02, _EVENT_TAGS.get(e["guard"], e["guard"]), transform=tr,
                             rotation=90, ha="center", va="bottom", fontsize=7,
                             color=EVENT_STYLES[e["guard"]][1])
        if legend and used:
            handles = [Line2D([], [], color=EVENT_STYLES[g][1], ls=EVENT_STYLES[g][2], lw=1.2,
                              label=EVENT_STYLES[g][0]) for g in used]
    if single:  # one legend for the states and the events
        state_handles = axes[0].get_legend_handles_labels()[0]
        axes[0].legend(handles=state_handles + handles, loc="best", fontsize="x-small", ncol=2)
    elif handles:
        if own:  # constrained layout: the legend goes below the panels
            fig.legend(handles=handles, loc="outside lower center", ncol=min(len(handles), 4),
                       fontsize="small", frameon=False)
        else:
            axes[-1].legend(handles=handles, loc="best", fontsize="x-small", ncol=2)
    if title:
        fig.suptitle(title)
    return fig


def _title(title):
    if title is not None and not isinstance(title, str):
        raise TypeError(f"title: expected a string or None, got {title!r}")


def _eigenvalues(name, eigs):
    """Eigenvalues as a complex array (real and complex numbers; not strings or bools)."""
    try:
        a = np.asarray(eigs)
    except (TypeError, ValueError):
        raise TypeError(f"{name}: expected an array of eigenvalues, got {eigs!r}") from None
    if a.dtype.kind not in "fciu":
        raise TypeError(f"{name}: expected an array of (complex) numbers, got {a.dtype} values")
    if a.ndim > 2:
        raise ValueError(f"{name}: expected a 1-D or 2-D array, got shape {a.shape}")
    return a.astype(complex)


def plot_eigenvalues(eigs, ax=None, *, label=None, values=None, values_label=None, cmap="viridis",
                     marker="x", circle=True, title=None, **scatter_kwargs):
    """Plots eigenvalues in the complex plane with the unit circle |lambda| = 1.

    Parameters
    ----------
    eigs : array_like or dict
        Complex eigenvalues: a 1-D array (one spectrum); a dict ``{label: eigenvalues}``
        (several spectra, one colour each, with a legend); or a 2-D array of shape
        (n, dim) of n spectra, coloured by ``values`` (length n, e.g. a gain, as in a
        root locus) with a colour bar.
    ax : matplotlib Axes, optional
        Axes to draw on (a new square figure when None).
    label : str, optional
        Legend label of a single spectrum.
    values, values_label, cmap
        Colour values of the rows of a 2-D ``eigs``, the colour bar label, the colour map.
    marker : str
        Marker of the eigenvalues.
    circle : bool
        Draw the unit circle (once per Axes).
    title : str, optional
        Axes title.
    scatter_kwargs
        Passed to ``Axes.scatter``.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    if isinstance(eigs, dict):
        eigs = {lab: _eigenvalues(f"eigs[{lab!r}]", ev) for lab, ev in eigs.items()}
    else:
        eigs = _eigenvalues("eigs", eigs)
    if values is not None:
        values = check.array("values", values, ndim=1)
    circle = check.flag("circle", circle)
    _title(title)
    if one_axes(ax) is None:
        fig, ax = plt.subplots(figsize=(5.0, 4.6), layout="constrained")
    fig = ax.figure

    if circle and not any(line.get_gid() == "unit_circle" for line in ax.lines):
        th = np.linspace(0.0, 2.0 * np.pi, 361)
        ax.plot(np.cos(th), np.sin(th), color="0.45", ls="--", lw=1.0, gid="unit_circle",
                label=r"unit circle $|\lambda| = 1$")
        ax.axhline(0.0, color="0.8", lw=0.6, zorder=0)
        ax.axvline(0.0, color="0.8", lw=0.6, zorder=0)

    pts = []
    size = scatter_kwargs.pop("s", None)
    if isinstance(eigs, dict):
        for lab, ev in eigs.items():
            ev = np.asarray(ev, dtype=complex).ravel()
            pts.append(ev)
            ax.scatter(ev.real, ev.imag, marker=marker, s=size or 50, label=str(lab), zorder=3,
                       **scatter_kwargs)
    else:
        ev = np.asarray(eigs, dtype=complex)
        if ev.ndim == 2 and values is not None:
            vals = np.asarray(values, dtype=float)
            if vals.shape != (ev.shape[0],):
                raise ValueError(f"values: expected shape ({ev.shape[0]},), got {vals.shape}")
            sc = ax.scatter(ev.real.ravel(), ev.imag.ravel(), c=np.repeat(vals, ev.shape[1]), cmap=cmap,
                            marker=marker, s=size or 25, zorder=3, **scatter_kwargs)
            fig.colorbar(sc, ax=ax, label=values_label or "", shrink=0.82)
        else:
            ax.scatter(ev.real.ravel(), ev.imag.ravel(), marker=marker, s=size or 60, label=label,
                       zorder=3, **{"color": "tab:red", **scatter_kwargs})
        pts.append(ev.ravel())

    # Square limits holding the unit circle and every eigenvalue drawn on these axes so far.
    allp = np.concatenate(pts)
    allp = allp[np.isfinite(allp)]
    r = max(1.0, getattr(ax, "_stridemap_eig_radius", 1.0))
    if allp.size:
        r = max(r, float(np.max(np.abs(allp.real))), float(np.max(np.abs(allp.imag))))
    ax._stridemap_eig_radius = r
    ax.set_xlim(-1.12 * r, 1.12 * r)
    ax.set_ylim(-1.12 * r, 1.12 * r)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel(r"Re $\lambda$ (dimensionless)")
    ax.set_ylabel(r"Im $\lambda$ (dimensionless)")
    ax.grid(True, lw=0.4, alpha=0.5)
    handles, labels = ax.get_legend_handles_labels()
    if len(labels) > 1 or label is not None or isinstance(eigs, dict):
        ax.legend(loc="best", fontsize="small")
    if title:
        ax.set_title(title)
    return fig


def plot_family(family, ax=None, *, quantity="spectral_radius", title=None):
    """A traced :class:`~stridemap.continuation.Family`: ``quantity`` (an array
    attribute, default the non-trivial spectral radius) against the continuation
    parameter; folds are marked by triangles and stability changes by circles."""
    import matplotlib.pyplot as plt

    if not isinstance(family, Family):
        raise TypeError(f"family: expected a Family (sm.continue_family), got {type(family).__name__}")
    check.choice("quantity", quantity, FAMILY_QUANTITIES)
    _title(title)
    if one_axes(ax) is None:
        fig, ax = plt.subplots(figsize=(6.0, 3.8), layout="constrained")
    fig = ax.figure
    y = np.asarray(getattr(family, quantity))
    ax.plot(family.values, y, ".-", ms=3, lw=1.0, label=quantity.replace("_", " "))
    for f in family.folds:
        i = f["index"]
        ax.scatter([f["parameter"]], [y[i]], marker="^", s=60, color="k", zorder=4,
                   label="fold" if f is family.folds[0] else None)
    for k, c in enumerate(family.stability_changes):
        i = c["index"]
        ax.scatter([c["parameter"]], [0.5 * (y[i] + y[i + 1])], marker="o", s=60, facecolors="none",
                   edgecolors="tab:red", zorder=4, label="stability change" if k == 0 else None)
    if quantity == "spectral_radius":
        ax.axhline(1.0, color="0.5", ls="--", lw=0.8)
        ax.set_ylabel(r"spectral radius $\max|\lambda|$ (non-trivial, dimensionless)")
    else:
        ax.set_ylabel(quantity.replace("_", " "))
    ax.set_xlabel(_PARAMETER_LABELS.get(family.parameter, family.parameter))
    ax.grid(True, lw=0.4, alpha=0.5)
    ax.legend(loc="best", fontsize="small")
    if title:
        ax.set_title(title)
    return fig

