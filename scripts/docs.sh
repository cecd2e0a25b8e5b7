#!/usr/bin/env bash
# Builds the documentation site into docs/_build/html: Doxygen's XML of the C++ extension
# point, then Sphinx with every warning an error (-W --keep-going) and every unresolved
# reference a warning (-n). The notebooks are executed during the build in quick mode
# (STRIDEMAP_QUICK=1); a cell that raises fails it. Expects scripts/setup.sh to have run
# (the docs extra and the Debian doxygen). Extra arguments go to sphinx-build.
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-.venv/bin/python}

SECONDS=0
rm -rf docs/_build/doxygen
mkdir -p docs/_build
doxygen docs/Doxyfile
export STRIDEMAP_QUICK=1
# The notebooks' kernels draw with Jupyter's inline backend, so that their figures are
# outputs on the pages: a backend forced for the tests (MPLBACKEND=Agg) would hide them.
unset MPLBACKEND
# -T: a failing notebook cell is printed with its traceback.
"$PYTHON" -m sphinx -T -b html -E -W --keep-going -n -q docs docs/_build/html "$@"
echo "docs built in ${SECONDS} s: docs/_build/html/index.html"
