#!/usr/bin/env bash
# Builds the binary wheel and the sdist of stridemap into dist/. The wheel carries SUNDIALS
# (CVODES, ARKODE, NVECTOR serial, the fixed-point nonlinear solver), NLopt and the C++
# runtime: `pip install stridemap-*.whl` needs no compiler, no root and none of these
# libraries on the installing machine.
#
# Runs on Debian 12 after scripts/setup.sh (the Debian libraries and compiler). Its build
# tools (build, scikit-build-core, pybind11, ninja, auditwheel, patchelf, wheel) come from
# PyPI into a venv of its own, build/wheel-tools. Steps:
#   1. the sdist, then a wheel built from that sdist (so the sdist is known to build), with
#      the C++ runtime linked statically (STRIDEMAP_STATIC_CXX_RUNTIME) and NLopt's C
#      library (the core calls only its C API; the C++ one would need libstdc++);
#   2. the licences of SUNDIALS and NLopt added to the wheel's .dist-info/licenses;
#   3. `auditwheel repair`: SUNDIALS and NLopt copied into stridemap.libs/ under hashed
#      names, the module's RPATH pointed at them, and the wheel tagged with the manylinux
#      policy that its symbols allow (auditwheel's own choice, none forced).
# `auditwheel show` of the raw and of the repaired wheel is printed and kept in
# build/wheel-logs/. A full compile: about 3-4 minutes on two idle cores.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
TOOLS=$ROOT/build/wheel-tools
RAW=$ROOT/build/wheel-raw
LOGS=$ROOT/build/wheel-logs
DIST=$ROOT/dist

if [ ! -x "$TOOLS/bin/python" ]; then
  python3 -m venv "$TOOLS"
fi
"$TOOLS/bin/python" -m pip install -q --upgrade pip
"$TOOLS/bin/python" -m pip install -q "build>=1" "scikit-build-core>=0.8" "pybind11>=2.11" ninja \
  "auditwheel>=6" "patchelf>=0.17" "wheel>=0.42"
export PATH="$TOOLS/bin:$PATH"   # auditwheel runs patchelf from PATH

multiarch=$(gcc -print-multiarch)
nlopt_c_dir=/usr/lib/$multiarch/cmake/nlopt
if [ ! -f "$nlopt_c_dir/NLoptConfig.cmake" ]; then
  echo "build_wheel.sh: NLopt's C library config $nlopt_c_dir/NLoptConfig.cmake is missing" \
    "(Debian package libnlopt-dev; run scripts/setup.sh)" >&2
  exit 1
fi

rm -rf "$RAW" "$LOGS"
mkdir -p "$RAW" "$LOGS" "$DIST"
rm -f "$DIST"/stridemap-*.whl "$DIST"/stridemap-*.tar.gz

# 1. sdist, then the wheel from it. No isolation: the tools venv holds the build
# requirements, so that the pybind11 that built the module is known (a model built against
# the wheel must use the same one: step 2 records it in the wheel).
python -m build --no-isolation --outdir "$RAW" \
  -Ccmake.define.STRIDEMAP_STATIC_CXX_RUNTIME=ON \
  -Ccmake.define.NLopt_DIR="$nlopt_c_dir" \
  -Cbuild.verbose=false .
python -c "import pybind11; print(pybind11.__version__)" > "$LOGS/pybind11-version"
raw_wheel=$(ls "$RAW"/stridemap-*.whl)
sdist=$(ls "$RAW"/stridemap-*.tar.gz)

# 2. The licences of the libraries the wheel will carry (Debian's copyright files), and the
# version of pybind11 that built the module beside the CMake package config.
unpacked=$RAW/unpacked
python -m wheel unpack -d "$unpacked" "$raw_wheel" >/dev/null
dist_info=$(ls -d "$unpacked"/stridemap-*/stridemap-*.dist-info)
cp "$LOGS/pybind11-version" "$(dirname "$dist_info")/stridemap/lib/cmake/stridemap/pybind11-version"
mkdir -p "$dist_info/licenses/bundled"
cp /usr/share/doc/libsundials-cvodes6/copyright "$dist_info/licenses/bundled/SUNDIALS-copyright"
cp /usr/share/doc/libnlopt0/copyright "$dist_info/licenses/bundled/NLopt-copyright"
rm "$raw_wheel"
python -m wheel pack -d "$RAW" "$(dirname "$dist_info")" >/dev/null
raw_wheel=$(ls "$RAW"/stridemap-*.whl)

# 3. Repair: graft the shared libraries, tag with the policy the symbols allow.
{ echo "auditwheel show (before repair): $(basename "$raw_wheel")"; auditwheel show "$raw_wheel"; } \
  | tee "$LOGS/auditwheel-show-raw.txt"
auditwheel repair --wheel-dir "$DIST" "$raw_wheel" > "$LOGS/auditwheel-repair.txt" 2>&1 \
  || { cat "$LOGS/auditwheel-repair.txt" >&2; exit 1; }
cp "$sdist" "$DIST/"
wheel=$(ls "$DIST"/stridemap-*.whl)
{ echo "auditwheel show (repaired): $(basename "$wheel")"; auditwheel show "$wheel"; } \
  | tee "$LOGS/auditwheel-show.txt"

# What the wheel must hold: the copies of SUNDIALS and NLopt, and a module that needs
# no C++ runtime and no library outside the wheel but the C library's.
listing=$(python -m zipfile -l "$wheel")
# (SUNDIALS 6 builds NVECTOR serial and the fixed-point solver into CVODES and ARKODE too;
# the linker keeps only the libraries it needs.)
for lib in libsundials_cvodes libsundials_arkode libnlopt; do
  if ! grep -q "stridemap.libs/$lib-" <<<"$listing"; then
    echo "build_wheel.sh: $lib is not in $wheel" >&2
    exit 1
  fi
done
check=$RAW/check
python -m wheel unpack -d "$check" "$wheel" >/dev/null
needed=$(patchelf --print-needed "$check"/stridemap-*/stridemap/_core*.so)
if grep -E "libstdc\+\+|libgcc_s" <<<"$needed"; then
  echo "build_wheel.sh: stridemap._core still needs the C++ runtime" >&2
  exit 1
fi
rm -rf "$check" "$unpacked"

echo "wrote $wheel ($(du -h "$wheel" | cut -f1)) and $DIST/$(basename "$sdist")"
