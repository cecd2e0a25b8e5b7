"""Per-point functions of the sweep tests, in a module of their own so that Dask and the
driver subprocess of tests/python/test_sweep.py pickle them by reference.

Each evaluation appends its process id and point to the file named by ``STRIDEMAP_SWEEP_COUNTER``
(if set; one short O_APPEND write, atomic between processes) and sleeps
``STRIDEMAP_SWEEP_SLEEP`` seconds (default 0), so that a test can count evaluations and
interrupt a sweep in the middle.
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


def closed_form(x, y):
    """x + y, (x, y, x y) and sqrt(x) (ValueError for x < 0: a failing point)."""
    record(x, y)
    return {"total": x + y, "triple": np.array([x, y, x * y]), "root": math.sqrt(x)}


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
