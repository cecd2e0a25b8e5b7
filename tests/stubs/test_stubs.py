"""The shipped type stubs are generated from the compiled module (scripts/gen_stubs.sh,
pybind11-stubgen), not written by hand. This checks they are current: every public
name and method of the module is declared in the stub, and the stub declares nothing
the module lacks (compared structurally, not as text, so a different stub-generator
version does not fail the check)."""
import ast
import pathlib
import types

import stridemap._core as core

PKG = pathlib.Path(__file__).resolve().parents[2] / "python" / "stridemap"
#: A single stub file, or a stub package when _core has submodules (e.g. _core.constrained).
STUB = PKG / "_core.pyi" if (PKG / "_core.pyi").exists() else PKG / "_core" / "__init__.pyi"


def _stub_names(stub=STUB):
    tree = ast.parse(stub.read_text())
    top, members = set(), {}
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            top.add(node.name)
            members[node.name] = {n.name for n in node.body if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))}
        elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            top.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            top.add(node.target.id)
        elif isinstance(node, ast.Assign):
            top.update(t.id for t in node.targets if isinstance(t, ast.Name))
        elif isinstance(node, ast.ImportFrom) and node.level == 1 and not node.module:
            top.update(a.asname or a.name for a in node.names)   # "from . import <submodule>"
    return top, members


def _modules():
    """_core and each of its submodules, with the stub file that declares it."""
    yield core, STUB
    for name in dir(core):
        sub = getattr(core, name)
        if isinstance(sub, types.ModuleType) and not name.startswith("_"):
            yield sub, STUB.parent / f"{name}.pyi"


def test_stub_declares_exactly_the_module():
    for module, stub in _modules():
        assert stub.exists(), f"{stub} missing: run scripts/gen_stubs.sh"
        _check(module, stub)


def _check(module, stub):
    top, members = _stub_names(stub)
    public = {n for n in dir(module) if not n.startswith("_")}
    assert public - top == set(), f"names missing from {stub.name}: run scripts/gen_stubs.sh"
    # private names (a leading underscore) are not the module's API; stubgen may list them
    assert {n for n in top if not n.startswith("_")} - public == set(), \
        f"stale names in {stub.name}: run scripts/gen_stubs.sh"
    for name, methods in members.items():
        cls = getattr(module, name)
        own = {n for n, v in vars(cls).items() if not n.startswith("__") and callable(v) and not isinstance(v, property)}
        assert own <= methods | {n for n in own if n.startswith("_")}, (name, own - methods)
