#!/usr/bin/env bash
# Regenerates the type stubs of the compiled module from the module itself
# (pybind11-stubgen); tests/stubs/test_stubs.py checks they are current.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-.venv/bin/python}
out=$(mktemp -d)
"$PY" -m pybind11_stubgen stridemap._core -o "$out" >/dev/null 2>&1
cp "$out/stridemap/_core.pyi" python/stridemap/_core.pyi
rm -rf "$out"
echo "wrote python/stridemap/_core.pyi"
