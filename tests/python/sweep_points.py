"""Per-point functions of the sweep tests, in a module of their own so that Dask and the
driver subprocesses of tests/python/test_sweep*.py pickle them by reference.

Each evaluation appends its process id and point to the file named by ``STRIDEMAP_SWEEP_COUNTER``
(if set; one short O_APPEND write, atomic between processes), sleeps
``STRIDEMAP_SWEEP_SLEEP`` seconds (default 0) and, while ``STRIDEMAP_SWEEP_GATE`` names a
file that does not exist, waits for it: so that a test can count evaluations, interrupt a
sweep in the middle, or hold a writer at its first point while another process tries the
same store.
"""
import math
import os
import time

import numpy as np


def record(*values):
    path = os.environ.get("STRIDEMAP_SWEEP_COUNTER")
    if path:
        fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        try:
            os.write(fd, (f"{os.getpid()} " + " ".join(repr(float(v)) for v in values) + "\n").encode())
        finally:
            os.close(fd)
    delay = float(os.environ.get("STRIDEMAP_SWEEP_SLEEP", "0"))
    if delay > 0:
        time.sleep(delay)
    gate = os.environ.get("STRIDEMAP_SWEEP_GATE")
    if gate:
        while not os.path.exists(gate):
            time.sleep(0.01)


def closed_form(x, y):
    """x + y, (x, y, x y) and sqrt(x) (ValueError for x < 0: a failing point)."""
    record(x, y)
    return {"total": x + y, "triple": np.array([x, y, x * y]), "root": math.sqrt(x)}


def exit_at(x, y):
    """closed_form, except that the point x = ``STRIDEMAP_SWEEP_EXIT_AT`` ends its process
    (os._exit, as a crashing extension would): every time, or with
    ``STRIDEMAP_SWEEP_EXIT_MARKER`` only the first time (the marker file records it)."""
    record(x, y)
    at = os.environ.get("STRIDEMAP_SWEEP_EXIT_AT")
    if at is not None and x == float(at) and y == 0.5:
        marker = os.environ.get("STRIDEMAP_SWEEP_EXIT_MARKER")
        if marker is None:
            os._exit(7)
        try:
            os.close(os.open(marker, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644))
        except FileExistsError:
            pass
        else:
            os._exit(7)
    return {"total": x + y, "triple": np.array([x, y, x * y]), "root": math.sqrt(abs(x))}


def evaluations(path, pids=False):
    """The points evaluated so far, as a list of tuples (with ``pids``: (pid, point)
    pairs, the process that evaluated each)."""
    if not os.path.exists(path):
        return []
    with open(path) as f:
        rows = [line.split() for line in f if line.strip()]
    if pids:
        return [(int(r[0]), tuple(float(v) for v in r[1:])) for r in rows]
    return [tuple(float(v) for v in r[1:]) for r in rows]
