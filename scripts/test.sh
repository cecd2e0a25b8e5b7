#!/usr/bin/env bash
# Runs every test: the gtest suite through ctest (optimised, then again under
# AddressSanitizer and UBSan), the Python tests (pytest, hypothesis), the independent
# scipy reference and the examples, after the import-linter contracts of the Python
# package's rooms (lint-imports); the documentation build (scripts/docs.sh), which
# executes the notebooks in quick mode, and the tests of the built site (tests/docs);
# then the binary wheel in a fresh venv. Expects scripts/setup.sh to have run (it builds
# and installs the wheel that every Python test here runs against).
set -euo pipefail
cd "$(dirname "$0")/.."

# Each stage's time is printed at the end, also when a stage fails.
SECONDS=0
stages=""
stage() { stages="$stages $1 $((SECONDS - ${stage_start:-0})) s;"; stage_start=$SECONDS; }
trap 'echo "stage times:${stages} (then $((SECONDS - ${stage_start:-0})) s in the stage that was running)"' EXIT
stage_start=0
cmake -S . -B build-ci -DSTRIDEMAP_BUILD_PYTHON=OFF -DSTRIDEMAP_BUILD_TESTS=ON \
  -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build-ci -j"$(nproc)"
ctest --test-dir build-ci --output-on-failure -j"$(nproc)"
stage "gtest (build and run)"

# The same gtest suite under AddressSanitizer and UBSan (a second build directory;
# any report fails the run: -fno-sanitize-recover, halt_on_error). -O1 without debug
# information (function names still show in the reports) compiles three times faster
# than -O2 -g, and keeps Eigen's assertions (no NDEBUG).
cmake -S . -B build-asan -DSTRIDEMAP_SANITIZE=ON -DSTRIDEMAP_BUILD_PYTHON=OFF -DSTRIDEMAP_BUILD_TESTS=ON \
  -DCMAKE_BUILD_TYPE=Sanitize -DCMAKE_CXX_FLAGS=-O1 >/dev/null
cmake --build build-asan -j"$(nproc)"
ASAN_OPTIONS=detect_leaks=1:halt_on_error=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-asan --output-on-failure -j"$(nproc)"
stage "gtest under ASan + UBSan (build and run)"

# The Python package's rooms import only downward and the studies never each other
# (the import-linter contracts in pyproject.toml; docs/architecture.md).
.venv/bin/lint-imports

export STRIDEMAP_QUICK=1 MPLBACKEND=Agg
.venv/bin/python -m pytest tests/python tests/reference tests/notebooks tests/stubs \
  -q -p no:cacheprovider --durations=15
stage "pytest"

# The site, warnings as errors; the notebooks run here (once), a failing cell fails it.
bash scripts/docs.sh
stage "docs (with the notebooks)"
.venv/bin/python -m pytest tests/docs -q -p no:cacheprovider
stage "site tests"

# The wheel that scripts/setup.sh built and installed, in a fresh venv of its own with the
# machine's SUNDIALS and NLopt hidden (tests/packaging/test_wheel.py; no second compile).
STRIDEMAP_WHEEL=$(ls dist/stridemap-*.whl) .venv/bin/python -m pytest tests/packaging -m wheel \
  -q -p no:cacheprovider -rA
stage "the wheel in a fresh venv"
trap - EXIT
echo "stage times:${stages} total ${SECONDS} s"
