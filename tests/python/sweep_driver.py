"""The driver process of the sweep tests that kill, race or edit (tests/python/test_sweep*.py):
one sm.sweep.run into the store given as the first argument.

- ``sweep_driver.py STORE``: sweep_points.closed_form over GRID in chunks of CHUNKS;
- ``sweep_driver.py STORE --scaled K``: ``lambda x: {"y": K * x}`` over x = 0, ..., 79 in
  chunks of 8 (two of these with other K race for one store);
- ``sweep_driver.py STORE --user DIR``: ``f`` of the module ``usermod`` in DIR over x = 0,
  ..., 11 in chunks of 3 (a test edits the module between runs).

Exit status: 0 the sweep completed, 3 refused because another writer holds the store
(StoreLockedError), 4 refused otherwise (ValueError); the refusal's message on stderr.
"""
import sys

import numpy as np

import stridemap as sm
import sweep_points

GRID = {"x": np.linspace(-1.0, 3.0, 12), "y": np.array([0.5, 1.5, 2.5])}
CHUNKS = 3
K = None


def scaled(x):
    sweep_points.record(x)
    return {"y": K * x}


def main(argv):
    global K
    store = argv[1]
    try:
        if len(argv) > 3 and argv[2] == "--scaled":
            K = float(argv[3])
            sm.sweep.run(lambda x: scaled(x), {"x": np.arange(80.0)}, store=store, chunks=8, threads=1,
                         progress=False)
        elif len(argv) > 3 and argv[2] == "--user":
            sys.path.insert(0, argv[3])
            import usermod
            sm.sweep.run(usermod.f, {"x": np.arange(12.0)}, store=store, chunks=3, threads=1, progress=False)
        else:
            sm.sweep.run(sweep_points.closed_form, GRID, store=store, chunks=CHUNKS, threads=1, progress=False)
    except sm.sweep.StoreLockedError as err:
        print(f"StoreLockedError: {err}", file=sys.stderr)
        return 3
    except ValueError as err:
        print(f"ValueError: {err}", file=sys.stderr)
        return 4
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
