"""The sampled basin: the true closed-loop map iterated in the core's parallel batch from
many initial states (in chunks on the sweep engine), the converged set and the largest
sublevel set of a quadratic V inside it: the ground truth an SOS estimate is held to."""
import math
from dataclasses import dataclass

import numpy as np

from ..._util import engine as _sweep_engine
from ..._util import validate as check
from ..._util.quadratic import quadratic_form
from ..._util.progress import check_progress, progress as progress_bar
from ...maps.closed_loop import as_closed_loop

__all__ = ["sample_ellipsoid", "SamplingEstimate", "iterate", "sampling_estimate"]


# --- sampling ----------------------------------------------------------------------------

def sample_ellipsoid(S, rho, n, rng=None, *, distribution="volume"):
    """``n`` points dx with ``dx' S dx <= rho``: uniform in the volume
    (``distribution="volume"``), or with V(dx) uniform in [0, rho] (``"level"``)."""
    S = check.array("S", S, ndim=2)
    d = S.shape[0]
    if S.shape != (d, d) or d == 0 or not np.allclose(S, S.T) or np.linalg.eigvalsh(S)[0] <= 0:
        raise ValueError(f"S: expected a symmetric positive definite matrix, got {S.tolist()}")
    rho = check.positive("rho", rho)
    n = check.count("n", n, minimum=0)
    check.choice("distribution", distribution, ("volume", "level"))
    if rng is not None and not isinstance(rng, np.random.Generator):
        rng = check.count("rng", rng, minimum=0, maximum=None)
    rng = np.random.default_rng(rng)
    u = rng.standard_normal((n, d))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    r = rng.random(n) ** (1.0 / d) if distribution == "volume" else np.sqrt(rng.random(n))
    L = np.linalg.cholesky(np.linalg.inv(S))
    return math.sqrt(rho) * (r[:, None] * u) @ L.T


@dataclass
class SamplingEstimate:
    """Initial deltas, whether the true closed loop converged from each, and the
    largest sublevel set ``{V <= rho}`` of the given V that contains no failure."""

    dx0: np.ndarray
    converged: np.ndarray
    status: np.ndarray        #: STATUS code of the failing stride (0: none failed)
    strides: np.ndarray       #: strides taken until converged / failed / the limit
    S: np.ndarray
    rho: float                #: largest level with no sampled failure below it
    rho_sampled: float        #: the largest level sampled (rho is a lower bound if equal)

    def V(self, dx):
        dx = np.asarray(dx, float)
        return quadratic_form(dx, self.S)


def iterate(closed_loop, Z0, *, S=None, tol=1e-4, max_strides=300, threads=None, progress=None):
    """Iterates the closed loop from every row of ``Z0`` in batch (the samples still
    running, all cores) until ``V(z - z*) <= tol * V(z0 - z*)`` with ``V = dx' S dx``
    (S default I): converged. A failed stride (its STATUS code kept), ``V > 1e4 V(z0)``
    (diverging) or ``max_strides`` strides: not converged.
    Returns (converged, status, strides taken, final states).

    Parameters
    ----------
    progress : bool or None, optional
        A bar of the batch strides made (one per stride of the samples still running, out
        of ``max_strides``); None shows it in a terminal or a notebook only
        (docs/progress.md).
    """
    F = as_closed_loop(closed_loop)
    Z = check.array("Z0", Z0, (None, F.dim))
    N = len(Z)
    S = np.eye(F.dim) if S is None else check.array("S", S, (F.dim, F.dim))
    tol = check.positive("tol", tol)
    max_strides = check.count("max_strides", max_strides, minimum=0)
    progress = check_progress(progress)
    V = lambda z: quadratic_form(z - F.z_star, S)
    v0 = V(Z)
    converged = v0 == 0.0
    status = np.zeros(N, int)
    strides = np.zeros(N, int)
    active = ~converged
    with progress_bar(progress, total=int(max_strides), desc="strides", unit="stride") as bar:
        for _ in range(int(max_strides)):
            idx = np.flatnonzero(active)
            if len(idx) == 0:
                break
            Z1, st = F.batch(Z[idx], threads=threads)
            strides[idx] += 1
            bar.update(1)
            bar.set_postfix_str(f"{len(idx)} running")
            bad = st != 0
            status[idx[bad]] = st[bad]
            active[idx[bad]] = False
            ok = idx[~bad]
            Z[ok] = Z1[~bad]
            v = V(Z[ok])
            done = v <= tol * v0[ok]
            converged[ok[done]] = True
            active[ok[done]] = False
            # a state that leaves far (1e4 times its initial V) is counted as diverging
            far = v > 1e4 * np.maximum(v0[ok], 1e-300)
            active[ok[far]] = False
    return converged, status, strides, Z


def sampling_estimate(closed_loop, S, rho_max, *, samples=200, distribution="level", tol=1e-4,
                      max_strides=300, seed=0, threads=None, progress=None, client=None, store=None,
                      chunks=None):
    """The true closed loop iterated (batch, all cores) from ``samples`` initial states
    ``z* + dx`` with ``V(dx) = dx' S dx <= rho_max`` (see :func:`sample_ellipsoid`);
    a sample converges when V has dropped by ``tol`` within ``max_strides`` strides with
    every stride completed. Returns the converged set and the largest sublevel set of V
    that it contains (the smallest V of a non-converged sample).

    With ``client`` (a ``dask.distributed.Client``), ``store`` (a zarr path, resumable)
    or ``chunks`` (samples per task) the samples run chunked through
    :mod:`stridemap.sweep`: chunk k draws its samples from the generator seeded
    ``(seed, k)``, so the estimate depends on ``chunks`` but not on the engine.

    Parameters
    ----------
    closed_loop : ClosedLoop or controller
        The stabilised closed loop.
    S : array_like, shape (n, n)
        The quadratic form of V (positive definite).
    rho_max : float
        Largest level of V sampled.
    samples : int
        Initial states.
    distribution : str
        How the states are drawn (:func:`sample_ellipsoid`).
    tol : float
        Drop of V that counts as converged.
    max_strides : int
        Strides per sample.
    seed : int
        Seed of the draws.
    threads, client, store, chunks
        The engine, as for :func:`stridemap.sweep.run`.
    progress : bool or None, optional
        A bar of the batch strides made (:func:`iterate`), or chunked, of the samples
        done (updated as each chunk completes, on Dask too); None shows it in a terminal
        or a notebook only (docs/progress.md).

    Returns
    -------
    SamplingEstimate
        The samples, which converged, and ``rho``: the largest level of V inside the
        converged set.

    Raises
    ------
    TypeError, ValueError
        A bad argument, naming it.
    """
    F = as_closed_loop(closed_loop)
    S = check.array("S", S, (F.dim, F.dim))
    rho_max = check.positive("rho_max", rho_max)
    samples = check.count("samples", samples)
    progress = check_progress(progress)
    if client is not None or store is not None or chunks is not None:
        check.choice("distribution", distribution, ("volume", "level"))
        return _chunked_sampling(F, S, rho_max, samples=samples, distribution=distribution,
                                 tol=check.positive("tol", tol),
                                 max_strides=check.count("max_strides", max_strides, minimum=0),
                                 seed=check.count("seed", seed, minimum=0, maximum=None), threads=threads,
                                 progress=progress, client=client, store=store, chunks=chunks)
    dx0 = sample_ellipsoid(S, rho_max, samples, seed, distribution=distribution)
    conv, status, strides, _ = iterate(F, F.z_star + dx0, S=S, tol=tol, max_strides=max_strides,
                                       threads=threads, progress=progress)
    v = quadratic_form(dx0, S)
    rho = float(np.min(v[~conv])) if np.any(~conv) else float(np.max(v))
    return SamplingEstimate(dx0=dx0, converged=conv, status=status, strides=strides, S=S, rho=rho,
                            rho_sampled=float(np.max(v)))


class _BasinKernel:
    """The closed loop iterated from the samples of one chunk (a kernel of the sweep
    engine, stridemap._util.engine); chunk k draws its own samples from the generator
    seeded (seed, k), so that a chunk is the same on any engine and in any order."""

    def __init__(self, F, S, rho_max, distribution, tol, max_strides, seed, chunks, threads):
        self.F, self.S, self.rho_max, self.distribution = F, S, rho_max, distribution
        self.tol, self.max_strides, self.seed, self.chunks, self.threads = tol, max_strides, seed, chunks, threads

    def __call__(self, points, n):
        k = int(points["sample"][0]) // self.chunks
        rng = np.random.default_rng([self.seed, k])
        dx0 = sample_ellipsoid(self.S, self.rho_max, n, rng, distribution=self.distribution)
        conv, status, strides, _ = iterate(self.F, self.F.z_star + dx0, S=self.S, tol=self.tol,
                                           max_strides=self.max_strides, threads=self.threads, progress=False)
        data = dict(dx0=dx0, converged=np.asarray(conv, bool), stride_status=np.asarray(status, np.int64),
                    strides=np.asarray(strides, np.int64))
        return data, np.zeros(n, np.int64), [""] * n


def _chunked_sampling(F, S, rho_max, *, samples, distribution, tol, max_strides, seed, threads, progress,
                      client, store, chunks):
    """The chunked form of :func:`sampling_estimate` (with ``client``, ``store`` or
    ``chunks``): ``chunks`` samples per task (default 10000, at most ``samples``),
    through the sweep engine over a grid of sample indices."""
    store, chunks, progress, _ = _sweep_engine.check_engine(store=store, client=client, chunks=chunks,
                                                            progress=progress, threads=None)
    chunks = min(samples, 10000) if chunks is None else chunks
    declared = dict(dx0=("float64", (F.dim,)), converged=("bool", ()), stride_status=("int64", ()),
                    strides=("int64", ()))
    # the samples' grid (8 bytes a sample) is allocated only once the result fits
    _sweep_engine.check_memory({"sample": range(samples)}, samples, -(-samples // chunks), 8 * F.dim + 25 + 8,
                               what="samples")
    grid = {"sample": np.arange(samples, dtype=float)}
    parts = {"closed loop": F, "S": S, "rho_max": rho_max, "distribution": distribution, "tol": tol,
             "max_strides": max_strides, "seed": seed}
    # in-process: one chunk at a time, each over all cores (the batch); on Dask one
    # thread per task (the workers' threads are the parallelism)
    kernel = _BasinKernel(F, S, rho_max, distribution, tol, max_strides, seed, chunks,
                          1 if client is not None else threads)
    data, _, _ = _sweep_engine.execute(
        kernel, grid, chunks=chunks, store=store, client=client, progress=progress, threads=1, kind="basin",
        parts=parts, desc="basin samples", what="sampling_estimate", declared=declared,
        layout=dict(attrs=dict(chunks=chunks, sweep=_sweep_engine.describe("basin", grid, chunks))))
    dx0, conv = data["dx0"], data["converged"]
    v = quadratic_form(dx0, S)
    rho = float(np.min(v[~conv])) if np.any(~conv) else float(np.max(v))
    return SamplingEstimate(dx0=dx0, converged=conv, status=data["stride_status"], strides=data["strides"],
                            S=S, rho=rho, rho_sampled=float(np.max(v)))
