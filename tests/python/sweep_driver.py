"""The driver of the kill-the-driver test (tests/python/test_sweep.py): one sm.sweep.run
into the store given as the first argument; the grid and chunks are fixed here."""
import sys

import numpy as np

import stridemap as sm
import sweep_points

GRID = {"x": np.linspace(-1.0, 3.0, 12), "y": np.array([0.5, 1.5, 2.5])}
CHUNKS = 3

if __name__ == "__main__":
    sm.sweep.run(sweep_points.closed_form, GRID, store=sys.argv[1], chunks=CHUNKS, threads=1, progress=False)
