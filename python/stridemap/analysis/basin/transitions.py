"""Which fixed point lies in which other's estimated basin (a transition matrix), and its
picture."""
import numpy as np

from ..._util import validate as check
from ..._util.quadratic import quadratic_form

__all__ = ["transition_matrix", "plot_transition_matrix"]


def transition_matrix(z_stars, estimates):
    """``T[i, j]``: whether fixed point ``z_stars[i]`` lies in the estimated basin of
    gait j, ``estimates[j] = (z_star_j, S_j, rho_j)`` (or an object with ``z_star``,
    ``S``, ``rho``); the diagonal is True. Table 4.4's rows are "from", columns "to"."""
    Z = check.array("z_stars", z_stars, ndim=2)
    n = Z.shape[1]
    T = np.zeros((len(Z), len(estimates)), bool)
    for j, e in enumerate(estimates):
        try:
            zj, Sj, rj = (e.z_star, e.S, e.rho) if hasattr(e, "S") else e
        except (TypeError, ValueError):
            raise TypeError(f"estimates[{j}]: expected (z_star, S, rho) or an estimate, got {e!r}") from None
        zj = check.vector(f"estimates[{j}].z_star", zj, n)
        Sj = check.array(f"estimates[{j}].S", Sj, (n, n))
        rj = check.number(f"estimates[{j}].rho", rj, finite=False)   # -inf: an empty estimate
        d = Z - zj
        T[:, j] = quadratic_form(d, Sj) <= rj
    return T


def plot_transition_matrix(T, speeds, reference=None, ax=None, title=None):
    """Table 4.4 as an image: O (in the basin) / X; with ``reference`` (the thesis'
    matrix, None on the diagonal) the cells that differ are outlined in red."""
    import matplotlib.pyplot as plt
    if ax is None:
        _, ax = plt.subplots(figsize=(5.2, 4.6))
    T = np.asarray(T, bool)
    img = T.astype(float)
    np.fill_diagonal(img, 0.5)
    ax.imshow(img, cmap="Greens", vmin=-0.5, vmax=1.5)
    n = len(speeds)
    for i in range(n):
        for j in range(n):
            txt = "-" if i == j else ("O" if T[i, j] else "X")
            ax.text(j, i, txt, ha="center", va="center", fontsize=10)
            if reference is not None and i != j and reference[i][j] is not None \
                    and bool(reference[i][j]) != bool(T[i, j]):
                ax.add_patch(plt.Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, ec="red", lw=2))
    ax.set_xticks(range(n), [f"{s:g}" for s in speeds])
    ax.set_yticks(range(n), [f"{s:g}" for s in speeds])
    ax.set_xlabel("to: target speed (m/s)")
    ax.set_ylabel("from: initial speed (m/s)")
    if title:
        ax.set_title(title)
    return ax
