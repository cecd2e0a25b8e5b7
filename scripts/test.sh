#!/usr/bin/env bash
# Runs every test: the gtest suite through ctest (optimised, then again under
# AddressSanitizer and UBSan), the Python tests (pytest, hypothesis), the independent
# scipy reference and the examples, after the import-linter contracts of the Python
# package's rooms (lint-imports); beside pytest, the documentation build (scripts/docs.sh),
# which executes the notebooks in quick mode, with the tests of the built site (tests/docs),
# and the binary wheel in a fresh venv. Expects scripts/setup.sh to have run (it builds and
# installs the wheel that every Python test here runs against).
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
# Three jobs side by side, each mostly one process on one core: the site (warnings as
# errors; the notebooks run there, once, and a failing cell fails it) with the tests of the
# built site; the wheel that scripts/setup.sh built and installed, in a fresh venv of its own
# with the machine's SUNDIALS and NLopt hidden (tests/packaging/test_wheel.py; no second
# compile); and pytest. Each background job's log is printed when it ends.
mkdir -p build/logs
(
  start=$SECONDS
  rc=0
  bash scripts/docs.sh > build/logs/docs.log 2>&1 &&
    .venv/bin/python -m pytest tests/docs -q -p no:cacheprovider >> build/logs/docs.log 2>&1 || rc=$?
  echo "docs and site tests: $((SECONDS - start)) s, exit $rc" >> build/logs/docs.log
  exit $rc
) &
docs_job=$!
(
  start=$SECONDS
  rc=0
  STRIDEMAP_WHEEL=$(ls dist/stridemap-*.whl) .venv/bin/python -m pytest tests/packaging -m wheel \
    -q -p no:cacheprovider -rA > build/logs/wheel.log 2>&1 || rc=$?
  echo "the wheel in a fresh venv: $((SECONDS - start)) s, exit $rc" >> build/logs/wheel.log
  exit $rc
) &
wheel_job=$!
pytest_rc=0
.venv/bin/python -m pytest tests/python tests/reference tests/notebooks tests/stubs \
  -q -p no:cacheprovider --durations=15 || pytest_rc=$?
stage "pytest (the site and the wheel beside it)"
docs_rc=0
wait $docs_job || docs_rc=$?
echo "=== docs build and site tests (build/logs/docs.log)"
grep -v "IPKernelApp.*running over TCP" build/logs/docs.log
wheel_rc=0
wait $wheel_job || wheel_rc=$?
echo "=== the wheel in a fresh venv (build/logs/wheel.log)"
cat build/logs/wheel.log
stage "waiting for the site and the wheel"
if [ "$pytest_rc" -ne 0 ] || [ "$docs_rc" -ne 0 ] || [ "$wheel_rc" -ne 0 ]; then
  echo "failed: pytest exit $pytest_rc, docs and site tests exit $docs_rc, wheel exit $wheel_rc" >&2
  exit 1
fi
trap - EXIT
echo "stage times:${stages} total ${SECONDS} s"
