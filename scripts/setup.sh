#!/usr/bin/env bash
# Installs everything stridemap needs on a fresh Debian 12 machine (run as root):
# the system libraries from Debian's packages (doxygen and chromium for the documentation
# site and its test, ffmpeg for MP4 animations); the binary wheel (scripts/build_wheel.sh:
# SUNDIALS, NLopt and the C++ runtime inside it, as `pip install stridemap-*.whl` gives
# users); then a virtual environment .venv with that wheel, the test dependencies and the
# documentation tools from PyPI. Every test and the demo run against the wheel a user
# installs, and the packaging test (tests/packaging) reuses it instead of compiling again.
set -euo pipefail
cd "$(dirname "$0")/.."

if command -v apt-get >/dev/null 2>&1; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends \
    build-essential cmake git python3 python3-dev python3-venv python3-pip \
    libeigen3-dev libsundials-dev libnlopt-cxx-dev libgtest-dev doxygen chromium ffmpeg >/dev/null
fi

if [ ! -x .venv/bin/python ]; then
  python3 -m venv .venv
fi
.venv/bin/python -m pip install -q --upgrade pip
bash scripts/build_wheel.sh
wheel=$(ls dist/stridemap-*.whl)
.venv/bin/python -m pip install -q --force-reinstall --no-deps "$wheel"
.venv/bin/python -m pip install -q "${wheel}[test,docs]"
echo "stridemap installed in .venv"
