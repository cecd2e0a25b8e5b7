"""The package's rooms (docs/architecture.md), read from its source with ast: no
function imports a stridemap module (a cycle dodged inside a function hides a design
error; lazy imports are for optional third-party packages only), the package itself is
imported by its rooms for the C++ extension ``_core`` alone (import-linter, which checks
the layers, cannot see that import, pyproject.toml), no module is over 500 lines, and no
room outside ``studies`` names a study."""
import ast
import pathlib

import pytest

import stridemap

ROOT = pathlib.Path(stridemap.__file__).parent
FILES = sorted(p for p in ROOT.rglob("*.py"))


def _name(path):
    parts = list(path.relative_to(ROOT.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path):
    """(node, absolute module, names, inside a function) of every import in ``path``."""
    tree = ast.parse(path.read_text())
    inside = set()
    for fn in ast.walk(tree):
        if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
            inside.update(id(n) for n in ast.walk(fn) if isinstance(n, (ast.Import, ast.ImportFrom)))
    package = _name(path) if path.name == "__init__.py" else _name(path).rpartition(".")[0]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield node, a.name, (), id(node) in inside
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module
            yield node, module, tuple(a.name for a in node.names), id(node) in inside


def test_the_package_has_its_rooms():
    rooms = {p.name for p in ROOT.iterdir() if p.is_dir() and (p / "__init__.py").exists()}
    assert rooms == {"_util", "maps", "policies", "models", "symbolic", "gaits", "analysis", "control", "sweep",
                     "plotting",
                     "studies"}


@pytest.mark.parametrize("path", FILES, ids=_name)
def test_no_function_imports_a_stridemap_module(path):
    bad = [f"line {n.lineno}: {m}" for n, m, _, inside in _imports(path)
           if inside and (m == "stridemap" or m.startswith("stridemap."))]
    assert not bad, f"{_name(path)} imports stridemap modules inside functions: {bad}"


@pytest.mark.parametrize("path", FILES, ids=_name)
def test_the_package_is_imported_for_core_alone(path):
    if path == ROOT / "__init__.py":
        return
    bad = [f"line {n.lineno}: from {m} import {', '.join(names)}" for n, m, names, _ in _imports(path)
           if m == "stridemap" and set(names) != {"_core"}]
    assert not bad, f"{_name(path)} imports the package itself (an upward import): {bad}"


@pytest.mark.parametrize("path", FILES, ids=_name)
def test_no_module_over_500_lines(path):
    n = len(path.read_text().splitlines())
    assert n <= 500, f"{_name(path)} has {n} lines: split it along its concepts"


@pytest.mark.parametrize("path", [p for p in FILES if _name(p).split(".")[1:2] != ["studies"]
                                  and p != ROOT / "__init__.py"], ids=_name)
def test_generic_rooms_import_no_study(path):
    bad = [f"line {n.lineno}: {m}" for n, m, _, _ in _imports(path) if m.startswith("stridemap.studies")]
    assert not bad, f"{_name(path)} imports a study: {bad}"
