#!/usr/bin/env bash
# Installs everything stridemap needs on a fresh Debian 12 machine (run as root):
# the system libraries from Debian's packages, then a virtual environment .venv
# with stridemap, its test dependencies and the documentation tools from PyPI
# (doxygen and chromium, for the site and its test, are Debian packages).
set -euo pipefail
cd "$(dirname "$0")/.."

if command -v apt-get >/dev/null 2>&1; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends \
    build-essential cmake git python3 python3-dev python3-venv python3-pip \
    libeigen3-dev libsundials-dev libnlopt-cxx-dev libgtest-dev doxygen chromium >/dev/null
fi

if [ ! -x .venv/bin/python ]; then
  python3 -m venv .venv
fi
.venv/bin/python -m pip install -q --upgrade pip
.venv/bin/python -m pip install -q ".[test,docs]"
echo "stridemap installed in .venv"
