"""A pytest plugin for the runs of tests/packaging/test_wheel.py inside the wheel's venv
(``-p venv_origin``; ``check_origin`` for a plain script): before any test, it checks that the stridemap under test is the installed
wheel (not the source tree) and that the SUNDIALS and NLopt this process loaded are the
wheel's own copies, and stops the run otherwise."""
import sys
from pathlib import Path

import pytest


def loaded_libraries():
    """The shared objects mapped into this process (from /proc/self/maps)."""
    paths = set()
    for line in Path("/proc/self/maps").read_text().splitlines():
        fields = line.split(maxsplit=5)
        if len(fields) == 6 and fields[5].startswith("/"):
            paths.add(fields[5])
    return paths


def check_origin():
    """Raises pytest.UsageError unless stridemap and the SUNDIALS and NLopt it loaded are the
    venv's (the wheel's own copies)."""
    import stridemap

    prefix = Path(sys.prefix).resolve()
    where = Path(stridemap.__file__).resolve()
    if prefix not in where.parents:
        raise pytest.UsageError(f"stridemap was imported from {where}, not from the venv {prefix}")
    bundled = where.parents[1] / "stridemap.libs"
    numerics = [p for p in loaded_libraries() if Path(p).name.startswith(("libsundials", "libnlopt"))]
    outside = [p for p in numerics if Path(p).resolve().parent != bundled]
    if not numerics or outside:
        raise pytest.UsageError(f"SUNDIALS/NLopt loaded from outside {bundled}: {sorted(numerics)}")


def pytest_configure(config):
    check_origin()
