"""The binary wheel (scripts/build_wheel.sh) installed into a fresh venv, with the machine's
own SUNDIALS and NLopt out of reach.

- `auditwheel show` of the wheel is written to the test log, and the wheel carries the tag
  auditwheel found its symbols allow (none forced).
- The wheel holds its copies of SUNDIALS (CVODES, ARKODE; NVECTOR serial and the fixed-point
  solver are built into both) and NLopt, no C++ runtime (linked statically), and the
  extension point: headers, core library, CMake package config.
- `ldd` on the installed extension module: no SUNDIALS or NLopt resolves outside the wheel,
  and no libstdc++ or libgcc_s is needed, although the Debian packages are installed.
- In a private mount namespace (`unshare --mount`, as root) where /dev/null covers every file
  of the Debian packages libsundials* and libnlopt* (libraries, headers, CMake package
  configs), the README's quick start runs as a user would (a script in an empty folder) and
  its printed claims are asserted (tests/notebooks/test_readme_snippets.py, block 0); then the
  tests marked `wheel_safe` run against the installed wheel, the test hopper
  (tests/python/test_extension_model.py) among them: with the system's package configs
  hidden, it configures and links only through the wheel's copies of SUNDIALS and NLopt.

Selection: the module is marked `wheel` (`pytest tests/packaging -m wheel`; `-m "not wheel"`
deselects it) and lies outside the default test paths. Set STRIDEMAP_WHEEL to a wheel to
test it instead of building one.

Cost: the wheel's build is a full compile of the core and the module, from the sdist (about
7 to 8.5 CPU-minutes, so some 4 minutes on two idle cores, in a fresh build tools venv); the
venv (the wheel, its dependencies, pytest, hypothesis and pybind11, from PyPI or pip's cache)
and the checks, the hopper's compile among them, add about 2 minutes more. STRIDEMAP_WHEEL
skips the compile.

CI: scripts/setup.sh builds the wheel and installs it into .venv (every Python test runs
against it), and scripts/test.sh runs this module with STRIDEMAP_WHEEL set to that wheel, so
CI compiles the core for Python once. Run it by hand (without STRIDEMAP_WHEEL) when the
build, the packaging or the bundled libraries change.
"""
import os
import re
import shlex
import shutil
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import pytest

pytestmark = pytest.mark.wheel

ROOT = Path(__file__).resolve().parents[2]
TOOLS = ROOT / "build" / "wheel-tools"
LOGS = ROOT / "build" / "wheel-logs"
#: The libraries the wheel must carry: those stridemap._core links (the linker keeps only
#: these; NVECTOR serial and the fixed-point solver are built into CVODES and ARKODE).
BUNDLED = ("libsundials_cvodes", "libsundials_arkode", "libnlopt")
#: The test paths whose `wheel_safe` tests run in the wheel's venv.
WHEEL_SAFE_PATHS = ("tests/python", "tests/reference", "tests/notebooks", "tests/stubs")
#: What the wheel-safe tests import beyond the wheel and its dependencies (of its `test` extra).
TEST_TOOLS = ("pytest>=7", "hypothesis>=6")


def _log(config, text):
    """Writes to the test log (the terminal), past pytest's capture."""
    with config.pluginmanager.getplugin("capturemanager").global_and_fixture_disabled():
        sys.stdout.write("\n" + text.rstrip() + "\n")
        sys.stdout.flush()


def _run(args, timeout, **kw):
    return subprocess.run(args, capture_output=True, text=True, timeout=timeout, **kw)


@pytest.fixture(scope="module")
def wheel(pytestconfig):
    given = os.environ.get("STRIDEMAP_WHEEL")
    if given:
        path = Path(given).resolve()
        assert path.is_file(), f"STRIDEMAP_WHEEL={given} is not a file"
        return path
    start = time.monotonic()
    run = _run(["bash", "scripts/build_wheel.sh"], timeout=3600, cwd=ROOT)
    assert run.returncode == 0, run.stdout[-8000:] + run.stderr[-8000:]
    wheels = sorted((ROOT / "dist").glob("stridemap-*.whl"))
    assert len(wheels) == 1, wheels
    _log(pytestconfig, f"scripts/build_wheel.sh: {time.monotonic() - start:.0f} s")
    return wheels[0]


@pytest.fixture(scope="module")
def auditwheel():
    """auditwheel from the build's tools venv (made here when the wheel was given)."""
    exe = TOOLS / "bin" / "auditwheel"
    if not exe.exists():
        subprocess.run([sys.executable, "-m", "venv", str(TOOLS)], check=True)
        subprocess.run([str(TOOLS / "bin" / "python"), "-m", "pip", "install", "-q", "auditwheel>=6",
                        "patchelf>=0.17"], check=True)
    return exe


PYBIND11_VERSION = "stridemap/lib/cmake/stridemap/pybind11-version"


def _pybind11_version(wheel):
    """The pybind11 that built the wheel's module, recorded in the wheel: a model built against
    the wheel must use the same one, to share pybind11's type registry with stridemap._core."""
    return zipfile.ZipFile(wheel).read(PYBIND11_VERSION).decode().strip()


@pytest.fixture(scope="module")
def venv(wheel, tmp_path_factory, pytestconfig):
    """A fresh venv holding the wheel (its dependencies from PyPI), the test tools and the
    pybind11 that built the wheel (for the hopper); nothing of the source tree."""
    where = tmp_path_factory.mktemp("wheel-venv") / "venv"
    start = time.monotonic()
    subprocess.run([sys.executable, "-m", "venv", str(where)], check=True)
    py = where / "bin" / "python"
    run = _run([str(py), "-m", "pip", "install", "-q", "--only-binary", "stridemap",
                str(wheel), *TEST_TOOLS, f"pybind11=={_pybind11_version(wheel)}"], timeout=1800)
    assert run.returncode == 0, run.stdout[-4000:] + run.stderr[-4000:]
    _log(pytestconfig, f"fresh venv with the wheel: {time.monotonic() - start:.0f} s")
    site = Path(_run([str(py), "-c", "import sysconfig; print(sysconfig.get_path('platlib'))"],
                     timeout=60).stdout.strip())
    assert (site / "stridemap" / "__init__.py").is_file()
    return py, site


def system_copies():
    """The system's SUNDIALS and NLopt: every file of the installed Debian packages libsundials*
    and libnlopt* (libraries, headers, CMake package configs), and every libsundials* and
    libnlopt* of the library directories and of the loader's cache, symlinks resolved."""
    dirs = [Path(d) for d in ("/lib", "/lib64", "/usr/lib", "/usr/lib64", "/usr/local/lib")]
    dirs += [sub for d in list(dirs) if d.is_dir() for sub in d.glob("*-linux-gnu")]
    names = [f for d in dirs if d.is_dir() for pattern in ("libsundials*", "libnlopt*")
             for f in d.glob(pattern)]
    cache = _run(["ldconfig", "-p"], timeout=60).stdout if shutil.which("ldconfig") else ""
    names += [Path(m) for m in re.findall(r"=> (\S*/lib(?:sundials|nlopt)\S*)", cache)]
    if shutil.which("dpkg-query"):
        packages = [p for p in _run(["dpkg-query", "-W", "-f", "${Package}\n"], timeout=60).stdout.split()
                    if p.startswith(("libsundials", "libnlopt"))]
        if packages:
            names += [Path(f) for f in _run(["dpkg", "-L", *packages], timeout=60).stdout.splitlines()]
    return sorted({f.resolve() for f in names if f.resolve().is_file()})


@pytest.fixture(scope="module")
def hidden():
    """Runs a command in a private mount namespace where /dev/null covers every file of the
    system's SUNDIALS and NLopt: a library reads as an empty file, which the loader refuses,
    and CMake finds no usable package config of either."""
    if os.geteuid() != 0 or shutil.which("unshare") is None:
        pytest.skip("hiding the system's SUNDIALS and NLopt needs root and unshare (a mount namespace)")
    files = system_copies()
    # The Debian packages (scripts/setup.sh) are installed: hiding them must mean something.
    assert any(f.name.startswith("libsundials_cvodes.so") for f in files), files
    assert any(f.name.startswith("libnlopt") for f in files), files
    assert any(f.name == "SUNDIALSConfig.cmake" for f in files), files
    mounts = "".join(f"mount --bind /dev/null {shlex.quote(str(f))}\n" for f in files)
    script = "set -e\n" + mounts + 'exec "$@"\n'

    def run(args, timeout, **kw):
        return _run(["unshare", "--mount", "--propagation", "private", "sh", "-c", script, "sh",
                     *map(str, args)], timeout=timeout, **kw)

    # The hiding works: outside, the system's CVODES loads; inside, it cannot be loaded.
    probe = "import ctypes; ctypes.CDLL('libsundials_cvodes.so.6'); ctypes.CDLL('libnlopt.so.0')"
    assert _run([sys.executable, "-c", probe], timeout=60).returncode == 0
    inside = run([sys.executable, "-c", probe], timeout=60)
    assert inside.returncode != 0 and "file too short" in inside.stderr, inside.stderr
    return run


def wheel_safe_files():
    """The test files that mark tests `wheel_safe` (only these are collected in the wheel's
    venv, which holds none of the other test files' optional imports)."""
    return sorted(str(f.relative_to(ROOT)) for d in WHEEL_SAFE_PATHS for f in (ROOT / d).rglob("test_*.py")
                  if "mark.wheel_safe" in f.read_text())


def _env(**extra):
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env.update(STRIDEMAP_QUICK="1", MPLBACKEND="Agg", **extra)
    return env


def test_auditwheel_show_and_the_tag(wheel, auditwheel, pytestconfig):
    run = _run([str(auditwheel), "show", str(wheel)], timeout=300)
    _log(pytestconfig, f"auditwheel show {wheel.name}:\n{run.stdout}{run.stderr}")
    assert run.returncode == 0
    text = " ".join(run.stdout.split())
    policy = re.search(r'consistent with the following platform tag: "(\S+)"', text)
    assert policy, text
    # The wheel is tagged with the policy its symbols allow, no other.
    platform_tags = wheel.name[:-len(".whl")].split("-")[-1].split(".")
    assert policy.group(1) in platform_tags, (policy.group(1), wheel.name)
    assert policy.group(1).startswith("manylinux_") and "linux_x86_64" not in platform_tags
    raw = LOGS / "auditwheel-show-raw.txt"
    if raw.is_file():   # the same policy auditwheel read off the wheel before the repair
        assert policy.group(1) in raw.read_text(), raw.read_text()


def test_wheel_contents(wheel):
    names = zipfile.ZipFile(wheel).namelist()
    grafted = sorted(n.split("/")[-1] for n in names if n.startswith("stridemap.libs/") and not n.endswith("/"))
    # exactly the libraries _core links, each copied once; no C++ runtime (linked statically)
    assert [re.sub(r"-[0-9a-f]{8}\.so.*$", "", n) for n in grafted] == sorted(BUNDLED), grafted
    for required in ("stridemap/__init__.py", "stridemap/include/stridemap/hybrid/hybrid_system.hpp",
                     "stridemap/lib/libstridemap_core.a", "stridemap/lib/cmake/stridemap/stridemapConfig.cmake",
                     "stridemap/lib/cmake/stridemap/stridemapTargets.cmake", PYBIND11_VERSION):
        assert required in names, required
    assert re.fullmatch(r"\d+\.\d+\.\d+\S*", _pybind11_version(wheel))
    assert any(re.fullmatch(r"stridemap/_core\.cpython-[^/]*\.so", n) for n in names)
    licences = {n.split("/")[-1] for n in names if "dist-info/licenses/bundled/" in n and not n.endswith("/")}
    assert licences == {"SUNDIALS-copyright", "NLopt-copyright"}, licences


def test_ldd_resolves_nothing_to_the_system_copies(venv):
    py, site = venv
    module = next((site / "stridemap").glob("_core.cpython-*.so"))
    out = _run(["ldd", str(module)], timeout=60).stdout
    resolved = dict(re.findall(r"^\s*(\S+) => (\S+)", out, flags=re.M))
    assert "not found" not in out, out
    numerics = {name: path for name, path in resolved.items() if name.startswith(("libsundials", "libnlopt"))}
    assert sorted(re.sub(r"-[0-9a-f]{8}\.so.*$", "", n) for n in numerics) == sorted(BUNDLED), out
    for name, path in numerics.items():
        assert Path(path).resolve().parent == (site / "stridemap.libs").resolve(), (name, path)
    assert not any(n.startswith(("libstdc++", "libgcc_s")) for n in resolved), out


QUICK_START_RUNNER = """
import importlib.util, runpy, sys
ns = runpy.run_path("quick_start.py", run_name="__main__")   # the README's block, as a script
sys.path.insert(0, {here!r})
import venv_origin
venv_origin.check_origin()      # stridemap, SUNDIALS and NLopt from the venv
# the claims the block prints, asserted by the README test (block 0)
spec = importlib.util.spec_from_file_location("readme_checks", {checks!r})
checks = importlib.util.module_from_spec(spec)
spec.loader.exec_module(checks)
checks.quick_start(ns)
print("the quick start's claims hold")
"""


def test_quick_start_with_the_system_libraries_hidden(venv, hidden, tmp_path, pytestconfig):
    py, site = venv
    readme = (ROOT / "README.md").read_text()
    quick_start = re.findall(r"```python\n(.*?)```", readme, flags=re.S)[0]
    assert "sm.find_gait(m, forward_speed=1.2" in quick_start
    (tmp_path / "quick_start.py").write_text(quick_start)
    (tmp_path / "run.py").write_text(QUICK_START_RUNNER.format(
        here=str(Path(__file__).parent), checks=str(ROOT / "tests" / "notebooks" / "test_readme_snippets.py")))
    # As a user would: the venv's python in an empty folder, nothing of the source tree imported
    # before stridemap.
    run = hidden([py, "run.py"], timeout=900, cwd=tmp_path, env=_env())
    _log(pytestconfig, "README quick start in the wheel's venv, the system's SUNDIALS/NLopt hidden:\n"
                       + run.stdout + run.stderr[-3000:])
    assert run.returncode == 0
    assert run.stdout.rstrip().endswith("the quick start's claims hold")


def test_wheel_safe_tests_with_the_system_libraries_hidden(venv, hidden, tmp_path, pytestconfig):
    py, site = venv
    # The hopper builds in a folder of its own, against the wheel's CMake package config.
    env = _env(PYTHONPATH=str(Path(__file__).parent), STRIDEMAP_HOPPER_BUILD=str(tmp_path / "hopper"))
    start = time.monotonic()
    files = wheel_safe_files()
    assert "tests/python/test_extension_model.py" in files, files
    run = hidden([py, "-m", "pytest", "-m", "wheel_safe", *files, "-q", "-p", "no:cacheprovider",
                  "-p", "venv_origin"], timeout=3600, cwd=ROOT, env=env)
    summary = run.stdout.strip().splitlines()[-1] if run.stdout.strip() else ""
    _log(pytestconfig, f"wheel-safe tests of {', '.join(files)} in the wheel's venv "
                       f"({time.monotonic() - start:.0f} s): {summary}")
    assert run.returncode == 0, run.stdout[-8000:] + run.stderr[-4000:]
    passed = re.search(r"(\d+) passed", summary)
    assert passed and int(passed.group(1)) >= 20, summary
    # the hopper was built here, against the wheel
    assert (tmp_path / "hopper" / "CMakeCache.txt").is_file()
    cache = (tmp_path / "hopper" / "CMakeCache.txt").read_text()
    assert str(site / "stridemap" / "lib" / "cmake" / "stridemap") in cache
