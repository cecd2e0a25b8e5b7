"""The root locus plot of seed 003 (Fig. 6)."""
import numpy as np

from ..._util import validate as check
from ...plotting import one_axes, plot_eigenvalues
from .closed_loop import RootLocus

__all__ = ["plot_root_locus"]


def plot_root_locus(locus, ax=None, *, nontrivial=True, title=None):
    """Root locus (seed 003, Fig. 6): the eigenvalues of the closed-loop linearisation
    for every gain of a :class:`~stridemap.studies.bounding.RootLocus`, coloured by c, with
    the unit circle; c = -1, 0, 1 are ringed. ``nontrivial=False`` also draws the two
    structural unit eigenvalues."""
    if not isinstance(locus, RootLocus):
        raise TypeError(f"locus: expected a RootLocus (sm.studies.bounding.root_locus), got {type(locus).__name__}")
    ev = locus.nontrivial if check.flag("nontrivial", nontrivial) else locus.eigenvalues
    one_axes(ax)
    fig = plot_eigenvalues(ev, ax, values=locus.c, values_label="gain $c$ (dimensionless)",
                           cmap="coolwarm", marker=".", title=title)
    ax = fig.axes[0] if ax is None else ax
    for cv, mk in ((-1.0, "s"), (0.0, "o"), (1.0, "D")):
        i = int(np.argmin(np.abs(locus.c - cv)))
        if abs(locus.c[i] - cv) < 1e-9:
            w = ev[i]
            ax.scatter(w.real, w.imag, s=70, facecolors="none", edgecolors="k", marker=mk,
                       label=f"c = {cv:g}", zorder=4)
    ax.legend(loc="best", fontsize="small")
    return fig
