"""Compiling generated models and caching them.

The cache (:func:`cache_dir`) holds, under ``symbolic/``, one directory per compiled
artifact: ``<key>/`` for a model (its generated sources, its shared library
``lib<name>_<hash>.so`` and its build log) and ``host-<key>/`` for the package's pybind11
module (``host.cpp``: ``GeneratedModel`` and the derivative probes), compiled once per
toolchain. A model's key hashes its generated sources, the compiler (its resolved path
and ``--version``), the flags, the stridemap and pybind11 versions, a digest of the
installed core (library and headers) and the Python ABI;
``index/<definition key>.json`` remembers the key of a definition (and the compiler it was
built by), so a later process loads the library without generating its sources. A
compiler's ``--version`` is remembered by its path, size and modification time
(``compilers.json``): a cached load starts no process.

A build takes each key's lock file (``fcntl.flock``), compiles the translation units of
everything missing in parallel (one compiler process each: a model and, the first time,
the host module), links in a private directory and renames it into place: concurrent
builds of one key compile it once, and a reader never sees a half-written directory. A
failed build is kept in ``failed/<key>/`` for its log and sources.
"""
import hashlib
import importlib.machinery
import importlib.util
import json
import os
import re
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import time
from pathlib import Path

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX
    fcntl = None

import pybind11

from .errors import CompileError, CompilerNotFoundError

__all__ = ["cache_dir", "compiler", "definition_key", "host", "load_or_build", "NO_COMPILE", "COMPILED"]

#: Set to "1", any compile raises CompileError (a process that must load from the cache).
NO_COMPILE = "STRIDEMAP_SYMBOLIC_NO_COMPILE"
_PACKAGE = Path(__file__).resolve().parent
_INSTALL = "install one with scripts/setup.sh, or `apt-get install g++ cmake` (Debian/Ubuntu)"


def cache_dir():
    """The user cache directory: ``$STRIDEMAP_CACHE_DIR``, else ``$XDG_CACHE_HOME/stridemap``,
    else ``~/.cache/stridemap``."""
    d = os.environ.get("STRIDEMAP_CACHE_DIR")
    if not d:
        base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
        d = os.path.join(base, "stridemap")
    return Path(d)


def compiler():
    """The C++ compiler: ``$CXX``, else ``c++``, ``g++`` or ``clang++`` on the PATH
    (resolved path); :class:`CompilerNotFoundError` saying what to install if none."""
    cxx = os.environ.get("CXX")
    names = [cxx] if cxx else ["c++", "g++", "clang++"]
    for n in names:
        path = shutil.which(n)
        if path:
            return os.path.realpath(path)
    looked = f"$CXX = {cxx!r}" if cxx else "c++, g++ and clang++ on the PATH"
    raise CompilerNotFoundError(f"no C++ compiler found (looked for {looked}); a symbolic model is compiled "
                                f"to native code: {_INSTALL}")


def _stamp(cxx):
    st = os.stat(cxx)
    return f"{cxx}:{st.st_size}:{st.st_mtime_ns}"


def _compiler_version(cxx, root):
    stamp = _stamp(cxx)
    memo = root / "compilers.json"
    try:
        known = json.loads(memo.read_text())
    except (OSError, ValueError):
        known = {}
    if stamp in known:
        return known[stamp]
    r = subprocess.run([cxx, "--version"], capture_output=True, text=True)
    version = r.stdout.strip()
    known[stamp] = version
    _atomic_write(memo, json.dumps(known, indent=1))
    return version


def _atomic_write(path, text):
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name + ".")
    with os.fdopen(fd, "w") as f:
        f.write(text)
    os.replace(tmp, path)


def _eigen_include():
    env = os.environ.get("EIGEN3_INCLUDE_DIR")
    cands = ([env] if env else []) + [os.path.join(sys.prefix, "include", "eigen3"),
                                      os.path.join(os.environ.get("CONDA_PREFIX", "/nonexistent"), "include", "eigen3"),
                                      "/usr/include/eigen3", "/usr/local/include/eigen3", "/opt/homebrew/include/eigen3"]
    for c in cands:
        if os.path.isfile(os.path.join(c, "Eigen", "Dense")):
            return c
    raise CompilerNotFoundError("the Eigen 3 headers were not found (set EIGEN3_INCLUDE_DIR): install them with "
                                "scripts/setup.sh, or `apt-get install libeigen3-dev`")


_CORE_DIGESTS = {}


def _core_digest(root):
    """A digest of the installed core (its static library and headers): a model library
    links the core and shares its classes' layout with stridemap._core, so a rebuilt core
    (even under the same version number) must not load a library built against another.
    Memoised per process by the files' sizes and modification times."""
    files = [root / "lib" / "libstridemap_core.a"] + sorted((root / "include").rglob("*.hpp"))
    files = [f for f in files if f.is_file()]
    stamp = tuple((str(f), f.stat().st_size, f.stat().st_mtime_ns) for f in files)
    if stamp not in _CORE_DIGESTS:
        h = hashlib.sha256()
        for f in files:
            h.update(str(f.relative_to(root)).encode())
            h.update(b"\0")
            h.update(f.read_bytes())
        _CORE_DIGESTS[stamp] = h.hexdigest()
    return _CORE_DIGESTS[stamp]


def _toolchain():
    """What the key hashes besides the sources, and the commands' pieces."""
    root = _PACKAGE.parent
    inc = [sysconfig.get_paths()["include"], pybind11.get_include(), str(root / "include")]
    # -O3: the core's own level (CMake's Release); at -O2 the inline sincos of the generated
    # kernels stays a call. -fno-math-errno: sqrt is then one instruction, and two of one argument
    # are one (the values are the same; nothing reads errno)
    flags = ["-std=c++17", "-O3", "-fno-math-errno", "-DNDEBUG", "-fPIC", "-fvisibility=hidden"]
    return dict(stridemap=getattr(sys.modules.get("stridemap"), "__version__", ""), pybind11=pybind11.__version__,
                abi=sysconfig.get_config_var("EXT_SUFFIX") or "", python=sys.implementation.cache_tag,
                core=_core_digest(root), flags=flags, include=inc, lib=str(root / "lib" / "libstridemap_core.a"))


def _identity(tc, cxx, root):
    return dict(compiler=cxx, version=_compiler_version(cxx, root), **{k: tc[k] for k in
                                                                       ("stridemap", "pybind11", "abi", "python",
                                                                        "core", "flags")})


def _hash(*parts):
    h = hashlib.sha256()
    for p in parts:
        h.update(p.encode() if isinstance(p, str) else p)
        h.update(b"\0")
    return h.hexdigest()


def definition_key(definition_text, generator_text):
    """The key of a definition: its text, the generator's source, the flags, the stridemap
    and pybind11 versions and the Python ABI (the compiler is checked at the lookup)."""
    tc = _toolchain()
    return _hash(definition_text, generator_text,
                 json.dumps({k: tc[k] for k in ("stridemap", "pybind11", "abi", "python", "core", "flags")},
                            sort_keys=True))


def _load(path, module):
    spec = importlib.util.spec_from_file_location(module, path, loader=importlib.machinery.ExtensionFileLoader(
        module, str(path)))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    sys.modules[module] = mod
    return mod


def _first_error(log):
    for line in log.splitlines():
        if re.search(r"\berror\b", line):
            return line.strip()
    lines = [x for x in log.splitlines() if x.strip()]
    return lines[0].strip() if lines else "(no output)"


class _Lock:
    def __init__(self, path):
        self.path = path

    def __enter__(self):
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.fd = os.open(self.path, os.O_CREAT | os.O_RDWR, 0o644)
        if fcntl is not None:
            fcntl.flock(self.fd, fcntl.LOCK_EX)
        return self

    def __exit__(self, *exc):
        if fcntl is not None:
            fcntl.flock(self.fd, fcntl.LOCK_UN)
        os.close(self.fd)


class _Artifact:
    """One compiled output: ``root/<key>/<output>`` from ``sources`` (``{file: text}``)."""

    def __init__(self, root, key, output, sources, what):
        self.root, self.key, self.output, self.sources, self.what = root, key, output, sources, what
        self.final = root / key
        self.path = self.final / output

    def ready(self):
        return self.path.is_file()


def _build(artifacts, cxx, tc, verbose):
    """Compiles the artifacts not yet built, their translation units in parallel, each under
    its key's lock, and renames each into place."""
    if os.environ.get(NO_COMPILE) == "1":
        names = ", ".join(a.what for a in artifacts)
        raise CompileError(f"{names}: compiling is disabled ({NO_COMPILE}=1) and the cache {cache_dir()} "
                           f"does not hold it", source=None)
    artifacts = sorted(artifacts, key=lambda a: a.key)
    locks = [_Lock(a.root / f"{a.key}.lock") for a in artifacts]
    for lk in locks:
        lk.__enter__()
    try:
        todo = [a for a in artifacts if not a.ready()]
        inc = [a for d in tc["include"] + [_eigen_include()] for a in ("-isystem", d)]
        t0 = time.perf_counter()
        jobs = []
        extra = os.environ.get("CXXFLAGS", "").split()
        for a in todo:
            a.tmp = Path(tempfile.mkdtemp(dir=a.root, prefix=f"tmp-{a.key}-"))
            for n, t in a.sources.items():
                (a.tmp / n).write_text(t)
            a.log = []
            for n in (n for n in a.sources if n.endswith(".cpp")):
                cmd = [cxx, *tc["flags"], *extra, *inc, "-I", str(a.tmp), "-c", str(a.tmp / n), "-o", str(a.tmp / (n + ".o"))]
                jobs.append((a, n, cmd, subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                                         text=True)))
        failed = None
        for a, n, cmd, p in jobs:
            out, _ = p.communicate()
            a.log.append("$ " + " ".join(cmd) + "\n" + out)
            if p.returncode != 0 and failed is None:
                failed = (a, a.tmp / n, out)
        for a in todo if failed is None else ():
            objs = [str(a.tmp / (n + ".o")) for n in a.sources if n.endswith(".cpp")]
            cmd = [cxx, "-shared", *objs, tc["lib"], "-o", str(a.tmp / a.output)]
            r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            a.log.append("$ " + " ".join(cmd) + "\n" + r.stdout)
            if r.returncode != 0 and failed is None:
                failed = (a, a.tmp / "build.log", r.stdout)
        for a in todo:
            (a.tmp / "build.log").write_text("\n".join(a.log))
        if failed is not None:
            a, where, out = failed
            dest = a.root / "failed" / a.key
            shutil.rmtree(dest, ignore_errors=True)
            dest.parent.mkdir(parents=True, exist_ok=True)
            os.rename(a.tmp, dest)
            where = dest / where.name
            first = _first_error(out).replace(str(a.tmp), str(dest))
            raise CompileError(f"{a.what}: the generated C++ does not compile: {first}\n  generated file: {where}\n"
                               f"  build log: {dest / 'build.log'}", source=str(where), first_error=first,
                               log="\n".join(a.log).replace(str(a.tmp), str(dest)))
        for a in todo:
            COMPILED.append(a.what)
            try:
                os.rename(a.tmp, a.final)
            except OSError:
                if not a.ready():
                    raise
        if verbose and todo:
            print(f"stridemap.symbolic: compiled {', '.join(a.what for a in todo)} in "
                  f"{time.perf_counter() - t0:.1f} s", file=sys.stderr)
    finally:
        for a in artifacts:
            if getattr(a, "tmp", None) is not None:
                shutil.rmtree(a.tmp, ignore_errors=True)
        for lk in reversed(locks):
            lk.__exit__()


#: What this process compiled, in order (the artifacts' descriptions): for tests and logs.
COMPILED = []

_HOST_FILES = ("host.cpp", "probe.hpp", "generated_model.hpp")
_HOST = "_symbolic_host"


def _host_artifact(root, tc, ident):
    sources = {f: (_PACKAGE / f).read_text() for f in _HOST_FILES}
    key = "host-" + _hash(*[f"{n}\n{t}" for n, t in sorted(sources.items())], ident)[:32]
    return _Artifact(root, key, _HOST + tc["abi"], sources, "the stridemap.symbolic module")


def host(verbose=False):
    """The package's pybind11 module (GeneratedModel, the probes): loaded, or compiled once
    for this toolchain."""
    mod = sys.modules.get(_HOST)
    if mod is not None:
        return mod
    root = cache_dir() / "symbolic"
    tc = _toolchain()
    cxx = compiler()
    a = _host_artifact(root, tc, json.dumps(_identity(tc, cxx, root), sort_keys=True))
    if not a.ready():
        _build([a], cxx, tc, verbose)
    return _load(a.path, _HOST)


def cached(defkey):
    """``(host module, library path)`` of a definition key from the cache, or None. The
    entry must have been compiled by the compiler found now (its path, size and time);
    with no compiler at all, the cached entry is used."""
    root = cache_dir() / "symbolic"
    try:
        info = json.loads((root / "index" / f"{defkey}.json").read_text())
    except (OSError, ValueError):
        return None
    try:
        if _stamp(compiler()) != info["stamp"]:
            return None
    except CompilerNotFoundError:
        pass
    lib = root / info["key"] / info["library"]
    hpath = root / info["host"] / (_HOST + info["abi"])
    if not lib.is_file() or not hpath.is_file():
        return None
    mod = sys.modules.get(_HOST) or _load(hpath, _HOST)
    return mod, lib


def load_or_build(defkey, what, generate_sources, verbose=False):
    """``(host module, library path)`` of a definition: from the cache, else generated
    (``generate_sources()`` gives ``{file: text}``) and compiled (with the host module if
    this toolchain has none yet)."""
    hit = cached(defkey)
    if hit is not None:
        return hit
    root = cache_dir() / "symbolic"
    root.mkdir(parents=True, exist_ok=True)
    tc = _toolchain()
    cxx = compiler()
    ident = json.dumps(_identity(tc, cxx, root), sort_keys=True)
    sources = generate_sources()
    key = _hash(*[f"{n}\n{t}" for n, t in sorted(sources.items())], ident)[:32]
    lib = _Artifact(root, key, f"lib{what}.so", sources, what)
    h = _host_artifact(root, tc, ident)
    pending = [a for a in (lib, h) if not a.ready()]
    if pending:
        _build(pending, cxx, tc, verbose)
    _atomic_write(root / "index" / f"{defkey}.json", json.dumps(dict(key=key, library=lib.output, host=h.key,
                                                                     abi=tc["abi"], stamp=_stamp(cxx))))
    return cached(defkey)
